"""Instructions per RASTC step on x86, counted by valgrind's callgrind (a count, not a time).

Counts everything executed inside tt_rastc_step (libm calls included) over N steps of the
bench_step program, double and float builds. Target (issue 4): at most 5,000 per step.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from pathlib import Path

N = 20000


def count(binary: Path) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                        "--toggle-collect=tt_rastc_step", str(binary), "count", str(N)],
                       check=True, capture_output=True)
        text = out.read_text()
    m = re.search(r"^summary:\s+(\d+)", text, re.M) or re.search(r"^totals:\s+(\d+)", text, re.M)
    return int(m.group(1)) / N


def main(folder: str) -> int:
    d = Path(folder)
    print(f"instructions per rastc step (callgrind, x86-64, {N} steps):")
    ok = True
    for name in ("bench_step", "bench_step_f32"):
        n = count(d / name)
        ok &= n <= 5000
        print(f"  {'double' if name == 'bench_step' else 'float':<7}{n:8.0f}   [target <= 5000]")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))

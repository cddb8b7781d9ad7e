"""Instructions per RASTC step on x86, counted by valgrind's callgrind (a count, not a time).

Counts everything executed inside tt_rastc_step (libm calls included) over N steps of the
bench_step program, double and float builds. A count of one run: it does not move with the
machine's speed or load, so one measurement is enough. Target: at most 5,000 per step in each
build. Exits 1 and prints MISSED when one is missed (2 when valgrind is missing).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from _verdict import verdict

N = 20000
TARGET = 5000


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
    if shutil.which("valgrind") is None:
        print("  not measured: valgrind is not installed (apt-get install valgrind)")
        return 2
    checks = []
    for name, prec in (("bench_step", "double"), ("bench_step_f32", "float")):
        n = count(d / name)
        print(f"  {prec:<7}{n:8.0f}   [target <= {TARGET}]")
        checks.append((n <= TARGET, f"{prec} {n:.0f} instructions per step > {TARGET}"))
    return verdict(checks)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))

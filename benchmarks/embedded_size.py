"""Section sizes of the Cortex-M7 controller objects (from `make embedded`), per controller.

A controller needs its own object and outer.o (the shared attitude loop). Targets (issue 4):
rastc at most 8 KiB of .text and no .data or .bss. Exits 1 when a target is missed.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def sizes(obj: Path) -> dict[str, int]:
    out = subprocess.run(["arm-none-eabi-size", "-A", str(obj)], capture_output=True, text=True, check=True).stdout
    total = {".text": 0, ".rodata": 0, ".data": 0, ".bss": 0}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[1].isdigit():
            for sec in total:
                if parts[0] == sec or parts[0].startswith(sec + "."):
                    total[sec] += int(parts[1])
    return total


def main(folder: str) -> int:
    d = Path(folder)
    per = {name: sizes(d / f"{name}.o") for name in ("outer", "rastc", "smc")}
    print("Cortex-M7 (float32, -O2) controller sizes [bytes]:")
    print(f"  {'controller':<22}{'.text':>8}{'.rodata':>9}{'.data':>7}{'.bss':>6}")
    ok = True
    for name, parts in (("rastc (+ rastc_nocuc)", ("rastc", "outer")), ("smc", ("smc", "outer"))):
        t = {sec: sum(per[p][sec] for p in parts) for sec in per["outer"]}
        print(f"  {name:<22}{t['.text']:>8}{t['.rodata']:>9}{t['.data']:>7}{t['.bss']:>6}")
        if name.startswith("rastc"):
            ok &= t[".text"] <= 8192 and t[".data"] == 0 and t[".bss"] == 0
    print(f"  targets: rastc .text <= 8192 and no .data/.bss: {'met' if ok else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))

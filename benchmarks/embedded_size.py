"""Section sizes of the Cortex-M7 controller objects (from `make embedded`), per controller.

A controller needs its own object and outer.o (the shared attitude loop). Sizes of one build:
deterministic, so one measurement is enough. Targets: rastc at most 8 KiB of .text and no
.data or .bss. Exits 1 and prints MISSED when a target is missed (2 when the objects or
arm-none-eabi-size are missing).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from _verdict import verdict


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


TEXT_MAX = 8192


def main(folder: str) -> int:
    d = Path(folder)
    missing = [f"{name}.o" for name in ("outer", "rastc", "smc") if not (d / f"{name}.o").exists()]
    if shutil.which("arm-none-eabi-size") is None or missing:
        print(f"Cortex-M7 controller sizes: not measured ({', '.join(missing) or 'arm-none-eabi-size'} missing;"
              " run `make embedded`)")
        return 2
    per = {name: sizes(d / f"{name}.o") for name in ("outer", "rastc", "smc")}
    print("Cortex-M7 (float32, -O2) controller sizes [bytes]:")
    print(f"  {'controller':<22}{'.text':>8}{'.rodata':>9}{'.data':>7}{'.bss':>6}")
    rastc = None
    for name, parts in (("rastc (+ rastc_nocuc)", ("rastc", "outer")), ("smc", ("smc", "outer"))):
        t = {sec: sum(per[p][sec] for p in parts) for sec in per["outer"]}
        print(f"  {name:<22}{t['.text']:>8}{t['.rodata']:>9}{t['.data']:>7}{t['.bss']:>6}")
        if name.startswith("rastc"):
            rastc = t
    print(f"  [target: rastc .text <= {TEXT_MAX}, .data = .bss = 0]")
    return verdict([(rastc[".text"] <= TEXT_MAX, f"rastc .text {rastc['.text']} bytes > {TEXT_MAX}"),
                    (not (rastc[".data"] or rastc[".bss"]),
                     f"rastc .data {rastc['.data']} + .bss {rastc['.bss']} bytes, want none")])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))

"""User laws at native speed: the paper's SMC written outside the core three times
(``examples/laws``: plain Python, a numba cfunc, C built here into a shared library), one 20 s
paper run each through ``tiltri.simulate``, pinned to one core. The core's own ``smc`` is timed
beside them for reference.

How: after a warm run of each, ROUNDS rounds of one plain-Python run and BATCH runs of each
native form and of the core law, timed by CPU time (process_time; wall beside); one ratio per
round: the Python run over the median of the round's runs of a native form; reported: the
median of the ROUNDS ratios with min and max, and each form's median time with min and max.

Targets: python / numba >= 20 and python / .so >= 20 (median ratios). Exits 1 and prints MISSED
when one is missed, 2 when it cannot measure (no numba, no C compiler, or a form that does not
fly the core's trajectory).
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import tiltri  # noqa: E402
from _verdict import verdict  # noqa: E402

ROUNDS = 7
BATCH = 5
TARGET_RATIO = 20.0
LAWS = ROOT / "examples" / "laws"


def _time(scenario, law) -> tuple[float, float, float]:
    c0, w0 = time.process_time(), time.perf_counter()
    res = tiltri.simulate(scenario, law)
    c1, w1 = time.process_time(), time.perf_counter()
    if res.status != "completed":
        raise SystemExit(f"{law}: the run did not complete ({res.diverged_message})")
    return c1 - c0, w1 - w0, res.metrics.ise_rad2s


def _build() -> Path:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        print("bench_userlaw: no C compiler (cc) to build examples/laws/smc.c")
        sys.exit(2)
    out = ROOT / "build" / "bench_userlaw"
    out.mkdir(parents=True, exist_ok=True)
    so = out / "smc_law.so"
    subprocess.run([cc, "-std=c99", "-O2", "-fPIC", "-shared", f"-I{ROOT / 'core' / 'include'}",
                    str(LAWS / "smc.c"), "-o", str(so), "-lm"], check=True)
    return so


def _spread(xs: list[float], scale: float = 1e3, unit: str = "ms") -> str:
    return f"{statistics.median(xs) * scale:8.2f} {unit} (min {min(xs) * scale:.2f}, max {max(xs) * scale:.2f})"


def main() -> int:
    try:
        import numba  # noqa: F401
    except ImportError:
        print("bench_userlaw: numba is not installed (pip install '.[test]')")
        return 2
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    so = _build()
    scenario = tiltri.load_scenario(ROOT / "scenarios" / "paper.toml")
    t0 = time.perf_counter()
    numba_law = tiltri.load_controller(f"{LAWS / 'smc_numba.py'}:make_smc", scenario)  # compiles the cfunc
    compile_s = time.perf_counter() - t0
    forms = {"python": tiltri.load_controller(f"{LAWS / 'smc.py'}:make_smc", scenario), "numba": numba_law,
             ".so": tiltri.load_controller(f"{so}:smc_step", scenario), "core smc": "smc"}
    core_ise = _time(scenario, "smc")[2]
    for name, law in forms.items():  # warm, and the same law: every form flies the core's trajectory
        ise = _time(scenario, law)[2]
        if abs(ise - core_ise) > 1e-9 * core_ise:
            print(f"bench_userlaw: {name} gives ISE {ise!r}, the core's smc {core_ise!r}: not the same law")
            return 2
    cpu: dict[str, list[float]] = {n: [] for n in forms}
    wall: dict[str, list[float]] = {n: [] for n in forms}
    ratios: dict[str, list[float]] = {"numba": [], ".so": []}
    for _ in range(ROUNDS):
        c, w, _ = _time(scenario, forms["python"])
        cpu["python"].append(c)
        wall["python"].append(w)
        round_cpu = {}
        for name in ("numba", ".so", "core smc"):
            mine = []
            for _ in range(BATCH):
                c2, w2, _ = _time(scenario, forms[name])
                mine.append(c2)
                wall[name].append(w2)
            cpu[name] += mine
            round_cpu[name] = statistics.median(mine)
        for name in ratios:
            ratios[name].append(c / round_cpu[name])
    print(f"the paper's SMC as a user law, 20 s paper run (20001 samples), {ROUNDS} rounds of 1 Python run and "
          f"{BATCH} runs of each native form; CPU time per run, median (min, max); numba compile "
          f"{compile_s:.2f} s at import, not timed")
    for name in forms:
        print(f"  {name:<9} {_spread(cpu[name])}   wall {statistics.median(wall[name]) * 1e3:8.2f} ms")
    checks = []
    for name, rs in ratios.items():
        r = statistics.median(rs)
        print(f"  python / {name:<6} {r:7.1f}x (min {min(rs):.1f}, max {max(rs):.1f})   [target >= {TARGET_RATIO:g}x]")
        checks.append((r >= TARGET_RATIO, f"python / {name} {r:.1f}x < {TARGET_RATIO:g}x"))
    core = statistics.median(cpu["core smc"])
    print(f"  for reference: numba / core smc {statistics.median(cpu['numba']) / core:.2f}x, "
          f".so / core smc {statistics.median(cpu['.so']) / core:.2f}x (the same law compiled into the core)")
    return verdict(checks)


if __name__ == "__main__":
    sys.exit(main())

"""Cost of CSV trajectories: one 20 s paper run (rastc) commanded by the shipped 41-row file
(scenarios/trajectory.toml) and by a 100 000-row file, against the same run with the paper's raw
step, all through ``tiltri.simulate``, pinned to one core; and the time to read, check and fit
the long file when its scenario loads.

The core keeps the spline's interval from one sample to the next (tt_command_eval_at), so a
sample costs the same whatever the number of rows; what grows with the rows is the check of
every knot and coefficient before the run (tt_command_check) and reading the 96 bytes of
coefficients of each row once along it. The long file is therefore measured per row.

How: ROUNDS rounds of one run with each command, timed by CPU time (process_time); one ratio
(short / step) and one cost per row ((long - step) / rows) per round; reported: their medians
with min and max. The load is timed LOADS times; reported: the median (min, max).

Targets: short / step <= 1.1 (median); extra cost of the long file <= 50 ns per row (median);
load of the long file <= 1 s (median). Exits 1 and prints MISSED when one is missed.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

import tiltri  # noqa: E402
from _verdict import verdict  # noqa: E402

ROUNDS = 15
LOADS = 5
ROWS = 100_000
TARGET_RATIO = 1.1
TARGET_NS_PER_ROW = 50.0
TARGET_LOAD_S = 1.0


def _time(scenario) -> float:
    c0 = time.process_time()
    res = tiltri.simulate(scenario, "rastc")
    c1 = time.process_time()
    if res.status != "completed":
        raise SystemExit(f"{scenario.name}: rastc did not complete ({res.diverged_message})")
    return c1 - c0


def _spread(xs: list[float], scale: float, fmt: str) -> str:
    return f"{statistics.median(xs) * scale:{fmt}} (min {min(xs) * scale:{fmt}}, max {max(xs) * scale:{fmt}})"


def main() -> int:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    step = tiltri.load_scenario(ROOT / "scenarios" / "paper.toml")
    short = tiltri.load_scenario(ROOT / "scenarios" / "trajectory.toml")
    with tempfile.TemporaryDirectory() as tmp:
        t = np.arange(ROWS) * (20.0 / ROWS)
        deg = np.stack([3 * np.sin(0.5 * t), 2 * np.sin(0.7 * t), 4 * np.sin(0.3 * t)], axis=1)
        rows = "\n".join(f"{a:.9g},{b:.9g},{c:.9g},{d:.9g}" for a, (b, c, d) in zip(t, deg, strict=True))
        (Path(tmp) / "long.csv").write_text("t_s,phi_deg,theta_deg,psi_deg\n" + rows + "\n")
        path = Path(tmp) / "long.toml"
        path.write_text(f'extends = "{ROOT / "scenarios" / "paper.toml"}"\n[command]\nstep_times_s = []\n'
                        'values_deg = []\ncsv = "long.csv"\n')
        loads = []
        for _ in range(LOADS):
            c0 = time.process_time()
            long = tiltri.load_scenario(path)
            loads.append(time.process_time() - c0)
    print(f"CSV trajectories against the raw step, 20 s paper run, rastc, {ROUNDS} rounds, CPU time")
    for s in (step, short, long):
        _time(s)  # warm
    base, t_short, t_long, ratios, per_row = [], [], [], [], []
    for _ in range(ROUNDS):
        b, s, g = _time(step), _time(short), _time(long)
        base.append(b)
        t_short.append(s)
        t_long.append(g)
        ratios.append(s / b)
        per_row.append((g - b) / ROWS)
    r, ns = statistics.median(ratios), statistics.median(per_row) * 1e9
    load = statistics.median(loads)
    print(f"  step {_spread(base, 1e3, '.2f')} ms; {len(short.trajectory.t)} rows {_spread(t_short, 1e3, '.2f')} ms; "
          f"{ROWS:,} rows {_spread(t_long, 1e3, '.2f')} ms")
    print(f"  {len(short.trajectory.t)} rows / step: {_spread(ratios, 1, '.3f')}x   [target <= {TARGET_RATIO:g}x]")
    print(f"  {ROWS:,} rows: extra {_spread(per_row, 1e9, '.1f')} ns per row   [target <= {TARGET_NS_PER_ROW:g} ns]")
    print(f"  load (read, check, fit {ROWS:,} rows): {_spread(loads, 1e3, '.0f')} ms   [target <= {TARGET_LOAD_S:g} s]")
    return verdict([(r <= TARGET_RATIO, f"short trajectory / step {r:.3f}x > {TARGET_RATIO:g}x"),
                    (ns <= TARGET_NS_PER_ROW, f"long trajectory {ns:.1f} ns per row > {TARGET_NS_PER_ROW:g} ns"),
                    (load <= TARGET_LOAD_S, f"load {load:.3f} s > {TARGET_LOAD_S:g} s")])


if __name__ == "__main__":
    sys.exit(main())

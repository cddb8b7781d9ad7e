"""Cost of the rotor-level vehicle: one 20 s run of the paper's commands, disturbance and
uncertainty on each airframe (healthy actuators), against the same run on the paper's
torque-level plant, both through ``tiltri.simulate`` with the same law, pinned to one core.

How: ROUNDS rounds; in each, one torque-level run, then one run per airframe, timed by CPU
time (process_time; wall time beside). The ratio of a round is vehicle / torque-level time
within that round, so a change of machine speed weighs on both; reported: the median of the
ROUNDS ratios with min and max, per airframe. The law is rastc_nocuc, which completes the 20 s
on every airframe (rastc and smc diverge on some: a shorter run would flatter the ratio).

Target: median ratio <= 2 for every airframe. Exits 1 and prints MISSED when one is missed.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import tiltri  # noqa: E402
from tiltri.scenario import read_toml  # noqa: E402
from _verdict import verdict  # noqa: E402

ROUNDS = 15
LAW = "rastc_nocuc"
AIRFRAMES = ("tricopter_tail", "tilt_front", "tilt_all")
TARGET_RATIO = 2.0


def _scenarios():
    base = read_toml(ROOT / "scenarios" / "paper.toml")
    base["actuator_fault"] = {"effectiveness": [1.0, 1.0, 1.0], "bias_torque_n_m": [0.0, 0.0, 0.0]}
    torque = tiltri.parse_scenario(base, "paper, healthy actuators")
    vehicles = {}
    for name in AIRFRAMES:
        d = read_toml(ROOT / "scenarios" / "paper.toml")
        d["actuator_fault"] = base["actuator_fault"]
        d["vehicle"]["airframe"] = name
        vehicles[name] = tiltri.parse_scenario(d, name)
    return torque, vehicles


def _time(scenario) -> tuple[float, float]:
    c0, w0 = time.process_time(), time.perf_counter()
    res = tiltri.simulate(scenario, LAW)
    c1, w1 = time.process_time(), time.perf_counter()
    if res.status != "completed":
        raise SystemExit(f"{scenario.name}: {LAW} did not complete ({res.diverged_message})")
    return c1 - c0, w1 - w0


def main() -> int:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    torque, vehicles = _scenarios()
    for s in (torque, *vehicles.values()):
        _time(s)  # load the library, warm the caches
    cpu = {k: [] for k in ("torque", *AIRFRAMES)}
    wall = {k: [] for k in cpu}
    for _ in range(ROUNDS):
        for key, s in (("torque", torque), *vehicles.items()):
            c, w = _time(s)
            cpu[key].append(c)
            wall[key].append(w)
    print(f"vehicle against torque-level plant, 20 s paper run, {LAW}, {ROUNDS} rounds, CPU time (min, max)")
    print(f"  torque-level   {statistics.median(cpu['torque']) * 1e3:7.2f} ms ({min(cpu['torque']) * 1e3:.2f}, "
          f"{max(cpu['torque']) * 1e3:.2f}); wall {statistics.median(wall['torque']) * 1e3:.2f} ms")
    checks = []
    for name in AIRFRAMES:
        ratios = [v / t for v, t in zip(cpu[name], cpu["torque"], strict=True)]
        r = statistics.median(ratios)
        print(f"  {name:<14} {statistics.median(cpu[name]) * 1e3:7.2f} ms ({min(cpu[name]) * 1e3:.2f}, "
              f"{max(cpu[name]) * 1e3:.2f}); wall {statistics.median(wall[name]) * 1e3:.2f} ms; "
              f"ratio {r:.2f}x (min {min(ratios):.2f}, max {max(ratios):.2f})   [target <= {TARGET_RATIO:g}x]")
        checks.append((r <= TARGET_RATIO, f"{name}: vehicle / torque-level {r:.2f}x > {TARGET_RATIO:g}x"))
    return verdict(checks)


if __name__ == "__main__":
    sys.exit(main())

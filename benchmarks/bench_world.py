"""Cost of the world around the vehicle: a 20 s run of scenarios/vehicle_real.toml (drag, wind with
moderate Dryden turbulence, rotor inertia, battery and ground all on) against the same scenario
with every term off (its [world] removed), through ``tiltri.simulate``, pinned to one core.

How: ROUNDS rounds; in each, one run with the terms off, then one with them on, timed by CPU time
(process_time). The ratio of a round is on / off within that round; reported: the median of the
ROUNDS ratios with min and max. The law is rastc_nocuc, which completes both runs.

Target: median ratio <= 1.5. Exits 1 and prints MISSED when it is missed.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import tiltri  # noqa: E402
from _verdict import verdict  # noqa: E402

ROUNDS = 15
LAW = "rastc_nocuc"
TARGET_RATIO = 1.5


def _scenarios():
    on = tiltri.load_scenario(ROOT / "scenarios" / "vehicle_real.toml")
    d = on.model_dump(exclude_none=True)
    d.pop("world")
    return on, tiltri.parse_scenario(d, "vehicle_real without [world]")


def _time(scenario) -> float:
    c0 = time.process_time()
    res = tiltri.simulate(scenario, LAW)
    c1 = time.process_time()
    if res.status != "completed":
        raise SystemExit(f"{scenario.name}: {LAW} did not complete ({res.diverged_message})")
    return c1 - c0


def main() -> int:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    on, off = _scenarios()
    _time(on), _time(off)  # load the library, warm the caches
    t_on, t_off = [], []
    for _ in range(ROUNDS):
        t_off.append(_time(off))
        t_on.append(_time(on))
    ratios = [a / b for a, b in zip(t_on, t_off, strict=True)]
    r = statistics.median(ratios)
    print(f"vehicle_real, 20 s, {LAW}, {ROUNDS} rounds, CPU time (min, max)")
    print(f"  world off  {statistics.median(t_off) * 1e3:7.2f} ms ({min(t_off) * 1e3:.2f}, {max(t_off) * 1e3:.2f})")
    print(f"  world on   {statistics.median(t_on) * 1e3:7.2f} ms ({min(t_on) * 1e3:.2f}, {max(t_on) * 1e3:.2f}); "
          f"ratio {r:.2f}x (min {min(ratios):.2f}, max {max(ratios):.2f})   [target <= {TARGET_RATIO:g}x]")
    return verdict([(r <= TARGET_RATIO, f"world on / off {r:.2f}x > {TARGET_RATIO:g}x")])


if __name__ == "__main__":
    sys.exit(main())

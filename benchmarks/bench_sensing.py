"""Cost of sensing and estimation: one 20 s paper run with the MPU-6000 class IMU, the gyro
low-pass (80 Hz) and the Mahony estimator, against the same run with perfect sensing, both
through ``tiltri.simulate`` with the same law, pinned to one core.

How: ROUNDS rounds of one run without and one with sensing, timed by CPU time (process_time;
wall beside); one ratio per round; reported: the median of the ROUNDS ratios with min and max,
for each law.

Target: median ratio <= 1.5 for every law. Exits 1 and prints MISSED when one is missed.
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
TARGET_RATIO = 1.5


def _time(scenario, law) -> tuple[float, float]:
    c0, w0 = time.process_time(), time.perf_counter()
    res = tiltri.simulate(scenario, law)
    c1, w1 = time.process_time(), time.perf_counter()
    if res.status != "completed":
        raise SystemExit(f"{scenario.name}: {law} did not complete ({res.diverged_message})")
    return c1 - c0, w1 - w0


def main() -> int:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    plain = tiltri.load_scenario(ROOT / "scenarios" / "paper.toml")
    d = read_toml(ROOT / "scenarios" / "paper.toml")
    d["sensors"] = {"preset": "mpu6000", "seed": 1, "gyro_cutoff_hz": 80.0}
    d["estimator"] = {}
    sensed = tiltri.parse_scenario(d, "paper + mpu6000 + estimator")
    print(f"sensing and estimation against perfect sensing, 20 s paper run, {ROUNDS} rounds, CPU time (min, max)")
    checks = []
    for law in tiltri.PAPER_CONTROLLERS:
        _time(plain, law), _time(sensed, law)  # warm
        base, with_s, ratios = [], [], []
        for _ in range(ROUNDS):
            b, s = _time(plain, law)[0], _time(sensed, law)[0]
            base.append(b)
            with_s.append(s)
            ratios.append(s / b)
        r = statistics.median(ratios)
        print(f"  {law:<12} perfect {statistics.median(base) * 1e3:6.2f} ms, sensing {statistics.median(with_s) * 1e3:6.2f} ms;"
              f" ratio {r:.2f}x (min {min(ratios):.2f}, max {max(ratios):.2f})   [target <= {TARGET_RATIO:g}x]")
        checks.append((r <= TARGET_RATIO, f"{law}: sensing / perfect {r:.2f}x > {TARGET_RATIO:g}x"))
    return verdict(checks)


if __name__ == "__main__":
    sys.exit(main())

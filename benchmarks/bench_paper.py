"""Speed of one 20 s paper run of RASTC at 1 kHz through the Python API, against the
plain-numpy transcription of the same closed loop (tests/reference/numpy_loop.py),
both measured in this run on one core.

Read the ratio, not the absolute times: both scale with the machine.
Targets (issue 2): median <= 10 ms for the core, ratio >= 500.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import tiltri  # noqa: E402
from helpers import reference_cfg  # noqa: E402
from reference.numpy_loop import simulate_reference  # noqa: E402


def _median_time(fn, repeats: int) -> tuple[float, list[float]]:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def main() -> int:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    scenario = tiltri.load_scenario(ROOT / "scenarios" / "paper.toml")
    tiltri.simulate(scenario, "rastc")  # load the library, warm the caches
    print("paper scenario, 20 s at 1 kHz, one core")
    cfg = reference_cfg(scenario)
    # interleave: a batch of core runs of every law around each numpy run, so that a change
    # of machine load during the benchmark weighs on both sides of the ratio alike
    core: dict[str, list[float]] = {name: [] for name in tiltri.CORE_CONTROLLERS}
    ref: list[float] = []
    for _ in range(3):
        for name in tiltri.CORE_CONTROLLERS:
            core[name] += _median_time(lambda law=name: tiltri.simulate(scenario, law), 17)[1]
        ref += _median_time(lambda: simulate_reference(cfg, "rastc"), 1)[1]
    med = {name: statistics.median(ts) for name, ts in core.items()}
    for name in tiltri.CORE_CONTROLLERS:
        print(f"  core {name:<12} median {med[name] * 1e3:8.3f} ms   (min {min(core[name]) * 1e3:.3f})")
    print(f"  numpy rastc        median {statistics.median(ref) * 1e3:8.1f} ms   (min {min(ref) * 1e3:.1f})")
    ratio = statistics.median(ref) / med["rastc"]
    best = min(ref) / min(core["rastc"])
    print(f"  ratio numpy / core (rastc): {ratio:.0f}x of medians, {best:.0f}x of minima"
          "   [target >= 500x; core target <= 10 ms]")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Speed of one 20 s paper run at 1 kHz through the Python API (``tiltri.simulate``), each law,
against the plain-numpy transcription of the same closed loop (tests/reference/numpy_loop.py),
both measured in this run, pinned to one core.

How: ROUNDS numpy runs, each between two batches of BATCH core runs of every law (the batch
after one numpy run is the batch before the next), so a change of machine speed or load during
the benchmark weighs on both sides of the ratio alike. Each numpy run gives one ratio against
the median rastc time of the two batches around it; the ratio reported is the median of those
ROUNDS ratios, with their min and max.

Each run is timed twice: CPU time of this process (process_time) and wall time (perf_counter).
The targets are checked on CPU time: a 2.6 s numpy run is far more likely to be preempted by
another process than a 5 ms core run, so on a shared machine wall time inflates the ratio; the
wall figures are printed beside, and CPU / wall well under 100 % says other processes held
the core.

Targets: median core CPU time <= 10 ms for every law; median ratio numpy / core (rastc) >= 500.
Exits 1 and prints MISSED when one is missed.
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
from _verdict import verdict  # noqa: E402

ROUNDS = 7  # numpy runs, one ratio each
BATCH = 9  # core runs of each law per batch; ROUNDS + 1 batches
TARGET_CORE_MS = 10.0
TARGET_RATIO = 500.0


def _timed(fn) -> tuple[float, float]:
    """Wall and CPU seconds of one call."""
    c0, t0 = time.process_time(), time.perf_counter()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0


def _spread(xs: list[float], f: str, scale: float = 1.0, unit: str = "") -> str:
    m, lo, hi = (v * scale for v in (statistics.median(xs), min(xs), max(xs)))
    return f"{m:{f}}{unit} (min {lo:{f}}{unit}, max {hi:{f}}{unit})"


def main() -> int:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    scenario = tiltri.load_scenario(ROOT / "scenarios" / "paper.toml")
    laws = tuple(tiltri.PAPER_CONTROLLERS)
    for name in laws:
        tiltri.simulate(scenario, name)  # load the library, warm the caches
    cfg = reference_cfg(scenario)

    def batch() -> dict[str, list[tuple[float, float]]]:
        return {name: [_timed(lambda law=name: tiltri.simulate(scenario, law)) for _ in range(BATCH)]
                for name in laws}

    cpu0, wall0 = time.process_time(), time.perf_counter()
    batches = [batch()]
    ref: list[tuple[float, float]] = []
    for _ in range(ROUNDS):
        ref.append(_timed(lambda: simulate_reference(cfg, "rastc")))
        batches.append(batch())
    cpu_share = (time.process_time() - cpu0) / (time.perf_counter() - wall0)

    def core(name: str, k: int) -> list[float]:  # k = 0: wall, 1: CPU
        return [t[k] for b in batches for t in b[name]]

    def ratios(k: int) -> list[float]:  # one per numpy run, against the rastc runs just before and after it
        return [ref[r][k] / statistics.median([t[k] for t in batches[r]["rastc"] + batches[r + 1]["rastc"]])
                for r in range(ROUNDS)]

    med = {name: statistics.median(core(name, 1)) for name in laws}
    ratio = statistics.median(ratios(1))
    print(f"paper scenario, 20 s at 1 kHz, one core (CPU {sorted(os.sched_getaffinity(0))[0]}); "
          f"process CPU / wall over the benchmark {cpu_share:.0%}")
    print(f"  core, median of {len(core(laws[0], 1))} runs per law, CPU time (min, max); wall median"
          f"   [target <= {TARGET_CORE_MS:.0f} ms]")
    for name in laws:
        print(f"    {name:<12} {_spread(core(name, 1), '6.3f', 1e3, ' ms')}; wall "
              f"{statistics.median(core(name, 0)) * 1e3:.3f} ms")
    print(f"  numpy rastc, median of {ROUNDS} runs, CPU time: {_spread([t[1] for t in ref], '.1f', 1e3, ' ms')};"
          f" wall {statistics.median([t[0] for t in ref]) * 1e3:.1f} ms")
    print(f"  ratio numpy / core (rastc), median of {ROUNDS} ratios of CPU times: {_spread(ratios(1), '.0f', 1, 'x')}"
          f"   [target >= {TARGET_RATIO:.0f}x]")
    print(f"    of wall times: {_spread(ratios(0), '.0f', 1, 'x')}; of the medians above: "
          f"{statistics.median([t[1] for t in ref]) * 1e3:.1f} ms / {med['rastc'] * 1e3:.3f} ms = "
          f"{statistics.median([t[1] for t in ref]) / med['rastc']:.0f}x")

    checks = [(med[name] * 1e3 <= TARGET_CORE_MS,
               f"core {name} {med[name] * 1e3:.3f} ms CPU > {TARGET_CORE_MS:.0f} ms") for name in laws]
    checks.append((ratio >= TARGET_RATIO, f"ratio numpy / core {ratio:.0f}x < {TARGET_RATIO:.0f}x"))
    return verdict(checks)


if __name__ == "__main__":
    sys.exit(main())

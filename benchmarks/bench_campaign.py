"""Campaign throughput: runs per second of the 20 s paper scenario (the shipped envelope,
all three laws) with 1 and 2 local worker processes, and the parallel efficiency
rate(2) / (2 rate(1)). Wall time from the start of the run phase to its last chunk
written, pool start-up included; the summary and plots that follow are not runs and
are left out. Targets (issue 3): >= 150 runs/s with 2 workers, >= 80 % efficiency.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from tiltri.campaign import load_campaign, run_campaign  # noqa: E402

SAMPLES = 400


def rate(workers: int) -> float:
    plan = load_campaign(ROOT / "scenarios" / "campaign_envelope.toml", samples=SAMPLES)
    runs = SAMPLES * len(plan.campaign.controllers)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_campaign(plan, Path(tmp) / "out", workers=workers, progress=False, report=False)
        return runs / (time.perf_counter() - t0)


def main() -> int:
    rate(2)  # warm the file cache and the imports of the workers
    r1, r2 = rate(1), rate(2)
    print(f"campaign, paper scenario 20 s, {SAMPLES} samples x 3 laws")
    print(f"  1 worker : {r1:7.1f} runs/s")
    print(f"  2 workers: {r2:7.1f} runs/s   [target >= 150 runs/s]")
    print(f"  parallel efficiency 1 -> 2 workers: {r2 / (2 * r1):.0%}   [target >= 80 %]")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Memory of the batch engine: the bytes a world takes, and the peak resident memory of a campaign of
1e5 worlds run through it (chunked: a worker holds one chunk's worlds at a time).

How: the C structs a world of the batch engine is set up with (tiltri._core world_bytes: the world,
its result, loop settings, plant, law params and state, sensing, for the paper's RASTC with perfect
sensing and with the contest's IMU); then the shipped envelope (scenarios/campaign_envelope.toml)
with BENCH_MEMORY_SAMPLES samples (default 100000) of SMC, each run cut to 0.05 s so that the
campaign takes minutes, not hours (the memory a world takes does not depend on its duration: the
engine keeps no time series), chunks of 500 samples, 2 workers, results and summary written; the
peak resident set (ru_maxrss) of this process and of the largest worker, and the size of the results.

Target: the campaign's peak resident memory, this process plus its largest worker counted twice
(two workers), under 2 GiB. Exits 1 and prints MISSED when it is not.
"""

from __future__ import annotations

import os
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

import tiltri  # noqa: E402
from _verdict import verdict  # noqa: E402
from tiltri._core._batch import SLICE, world_bytes  # noqa: E402
from tiltri.campaign import load_campaign, read_results, run_campaign  # noqa: E402

SAMPLES = int(os.environ.get("BENCH_MEMORY_SAMPLES", "100000"))
LIMIT_GIB = 2.0


def main() -> int:
    paper = tiltri.load_scenario(ROOT / "scenarios" / "paper.toml")
    sensed = tiltri.load_scenario(ROOT / "scenarios" / "contest" / "paper_base.toml")
    print("bytes of a world's C structs in the batch engine (float64):")
    for name, s in (("paper", paper), ("paper + IMU, low-pass (contest base)", sensed)):
        print(f"  {name}: " + ", ".join(f"{law} {world_bytes(s, law)}" for law in ("rastc", "smc", "pid")))
    print(f"  run_metrics_batch sets up at most {SLICE} worlds at once: under "
          f"{SLICE * world_bytes(sensed, 'rastc') / 2**20:.0f} MiB of structs whatever the batch")

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "short.toml").write_text(f'extends = "{ROOT / "scenarios" / "paper.toml"}"\n'
                                        "[simulation]\nduration_s = 0.05\n")
        text = (ROOT / "scenarios" / "campaign_envelope.toml").read_text()
        text = text.replace('base = "paper.toml"', 'base = "short.toml"')
        text = text.replace('controllers = ["rastc", "rastc_nocuc", "smc"]', 'controllers = ["smc"]')
        text = text.replace("samples = 500", f"samples = {SAMPLES}").replace("chunk_size = 25", "chunk_size = 500")
        (tmp / "memory.toml").write_text(text)
        plan = load_campaign(tmp / "memory.toml")
        t0 = time.perf_counter()
        out = run_campaign(plan, tmp / "out", workers=2, progress=False)
        wall = time.perf_counter() - t0
        rows = read_results(out).num_rows
        parquet = sum(p.stat().st_size for p in (out / "results").glob("*.parquet"))
    kib_self = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    kib_child = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    total_gib = (kib_self + 2 * kib_child) / 2**20
    print(f"campaign of {SAMPLES} worlds (smc, 0.05 s each, chunks of 500, 2 workers): {rows} rows in {wall:.1f} s, "
          f"results {parquet / 2**20:.1f} MiB")
    print(f"  peak resident: this process {kib_self / 2**10:.0f} MiB, largest worker {kib_child / 2**10:.0f} MiB; "
          f"this + 2 x worker = {total_gib:.2f} GiB (target < {LIMIT_GIB:g} GiB)")
    return verdict([(rows == SAMPLES and total_gib < LIMIT_GIB,
                     f"peak memory {total_gib:.2f} GiB of a {SAMPLES}-world campaign (target < {LIMIT_GIB:g} GiB)")])


if __name__ == "__main__":
    sys.exit(main())

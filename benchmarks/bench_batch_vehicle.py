"""A vehicle campaign with every world term on, through the batch engine of the rotor-level vehicle
(tt_batch_vehicle.h): runs per second with 2 workers, beside the same runs one world at a time.

How: scenarios/vehicle_real.toml (drag, 5 m/s wind with moderate turbulence, rotor inertia, battery,
ground) with vehicle_base.toml's tail rotor and tail servo faults, sampled over
scenarios/campaign_vehicle.toml's envelope (the rotor's effectiveness and onset, the servo's bias),
SAMPLES samples x its 3 laws (rastc, rastc_nocuc, smc), 20 s runs at 1 kHz, chunks of 16. ROUNDS
rounds, each: the campaign's run phase (run_campaign, report=False) with 2 workers, then its first
16 samples run one world at a time (tiltri.run_metrics, CPU time, one core) and through one
engine chunk (run_chunk, CPU time, one core), their ratio. Median (min, max) over the rounds.

Then, without a target, the position flight stack: scenarios/flight.toml (its IMU and Mahony, the
position cascade, the waypoint) and flight_nav.toml (on the navigation filter), each with FLIGHT
wind seeds, under rastc: the runs through one tiltri.run_metrics_batch call and one world at a
time (tiltri.run_metrics), CPU time on one core, their ratio.

Target: the vehicle campaign at >= 400 runs/s on 2 cores (median). Exits 1 and prints MISSED when it
is missed; the engine's bit-identity with tt_sim_run is tested (test_batch_vehicle.c), not here.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

import tiltri  # noqa: E402
from _verdict import verdict  # noqa: E402
from tiltri.campaign import load_campaign, run_campaign  # noqa: E402
from tiltri.campaign.runner import run_chunk  # noqa: E402

ROUNDS = int(os.environ.get("BENCH_BATCH_VEHICLE_ROUNDS", "3"))
SAMPLES = 64
FLIGHT = 16  # wind seeds of each flight-stack scenario
TARGET = 400.0  # runs/s on 2 cores

BASE = """extends = "{real}"
name = "vehicle_real_faults"
[[vehicle.faults]]
time_s = 8.0
rotor = 2
effectiveness = 0.6
[[vehicle.faults]]
time_s = 8.0
servo = 2
bias_deg = 5.0
"""


def _fmt(xs: list[float], spec: str = ".0f") -> str:
    return f"{statistics.median(xs):{spec}} ({min(xs):{spec}} - {max(xs):{spec}})"


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "base.toml").write_text(BASE.format(real=ROOT / "scenarios" / "vehicle_real.toml"))
        text = (ROOT / "scenarios" / "campaign_vehicle.toml").read_text()
        text = text.replace('base = "vehicle_base.toml"', 'base = "base.toml"')
        text = text.replace("samples = 100", f"samples = {SAMPLES}").replace("chunk_size = 25", "chunk_size = 16")
        (tmp / "c.toml").write_text(text)
        plan = load_campaign(tmp / "c.toml")
        runs = SAMPLES * len(plan.campaign.controllers)
        run_chunk(plan, range(0, 2))  # warm: the library loaded, the airframe files read
        rates, speedups, one_rates, eng_rates = [], [], [], []
        for r in range(ROUNDS):
            t0 = time.perf_counter()
            run_campaign(plan, tmp / f"out{r}", workers=2, progress=False, report=False)
            rates.append(runs / (time.perf_counter() - t0))
            c0 = time.process_time()
            for i in range(16):
                s = plan.sample(i)[1]
                for law in plan.campaign.controllers:
                    tiltri.run_metrics(s, law)
            one = time.process_time() - c0
            c0 = time.process_time()
            run_chunk(plan, range(0, 16))
            eng = time.process_time() - c0
            n = 16 * len(plan.campaign.controllers)
            one_rates.append(n / one)
            eng_rates.append(n / eng)
            speedups.append(one / eng)
            print(f"  round {r + 1}: campaign {rates[-1]:.0f} runs/s on 2 workers; one core: engine "
                  f"{eng_rates[-1]:.0f} runs/s, one world at a time {one_rates[-1]:.0f} runs/s, "
                  f"{speedups[-1]:.2f}x", flush=True)
    print(f"vehicle campaign, every world term on, {runs} runs of 20 s, median (min - max) of {ROUNDS} rounds:")
    print(f"  2 workers: {_fmt(rates)} runs/s   [target >= {TARGET:.0f} runs/s]")
    print(f"  one core: engine {_fmt(eng_rates)} runs/s, one world at a time {_fmt(one_rates)} runs/s, "
          f"engine / one world {_fmt(speedups, '.2f')}x")
    for name in ("flight", "flight_nav"):
        base = tiltri.load_scenario(ROOT / "scenarios" / f"{name}.toml")
        worlds = [base.model_copy(update={"world": base.world.model_copy(update={
            "wind": base.world.wind.model_copy(update={"seed": 100 + i})})}) for i in range(FLIGHT)]
        tiltri.run_metrics_batch(worlds[:1], "rastc")  # warm
        c0 = time.process_time()
        tiltri.run_metrics_batch(worlds, "rastc")
        eng = time.process_time() - c0
        c0 = time.process_time()
        for w in worlds:
            tiltri.run_metrics(w, "rastc")
        one = time.process_time() - c0
        print(f"  {name} (position flight stack{', navigation filter' if name == 'flight_nav' else ''}), "
              f"{FLIGHT} runs of 20 s under rastc, one core: engine {FLIGHT / eng:.1f} runs/s, one world at a time "
              f"{FLIGHT / one:.1f} runs/s, {one / eng:.2f}x")
    m = statistics.median(rates)
    return verdict([(m >= TARGET, f"vehicle campaign {m:.0f} runs/s on 2 workers (target >= {TARGET:.0f})")])


if __name__ == "__main__":
    sys.exit(main())

"""tiltri's side of benchmarks/peers: the engines that advance W worlds of the rotor-level vehicle.

Runs in the project's environment (``import tiltri``). Every world is a 20 s run at 1 kHz (plant
step and controller period 1 ms, 20000 world-steps) of the tricopter_tail vehicle under
rastc_nocuc, the law that completes these runs (benchmarks/bench_vehicle.py, bench_world.py):

  * ``vehicle_real``: scenarios/vehicle_real.toml, every world term on (rotor and body drag, a
    5 m/s wind with moderate Dryden turbulence, rotor inertia, the battery, the ground); world k
    takes turbulence seed k (``world.wind.seed``), so no two worlds fly the same air;
  * ``vehicle_paper``: scenarios/vehicle_paper.toml, the paper's commands, d_tau, Lambda and zeta
    on the vehicle in still air, no battery: the run bench_vehicle.py times; it has nothing random,
    so its W worlds are W copies of one run.

W worlds are W runs, one after the other, on one core, either by a plain loop of
``tiltri.simulate`` or by a campaign (``run_campaign`` with one worker, which runs its chunks in
this process: each sample's scenario drawn and checked, the run, its metrics, a Parquet file per
chunk); or, ``tiltri vehicle batch``, all W in one call of the vehicle's batch engine
(``tiltri._core.run_vehicle_batch``, tt_batch_vehicle.h: the worlds side by side in SIMD lanes,
the plant's RK4 vectorised across them, the law and the allocator per world, the indices
accumulated in C, no time series kept), on one core.

A batch engine is one more row of ENGINES: an ``Engine(name, model, how, make)`` whose
``make(W)`` builds W worlds (and warms up, untimed) and returns ``run``, which advances all W
through their 20 s and returns the world-steps taken (_harness.py). ``run.py`` times every row
at every W the same way.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
from _harness import Engine  # noqa: E402

import tiltri  # noqa: E402

LAW = "rastc_nocuc"
SCENARIOS = {
    "vehicle_real": "tricopter_tail, every world term on (drag, Dryden wind, rotor inertia, battery, ground), rastc_nocuc",
    "vehicle_paper": "tricopter_tail, paper's commands and uncertainty, still air, rastc_nocuc",
}


def scenarios(name: str, worlds: int) -> list:
    """W scenarios of ``name``: vehicle_real with turbulence seed k for world k, else W copies."""
    base = tiltri.load_scenario(ROOT / "scenarios" / f"{name}.toml")
    if base.world is None or base.world.wind is None:
        return [base] * worlds
    d = base.model_dump(exclude_none=True)
    out = []
    for k in range(worlds):
        d["world"]["wind"]["seed"] = k
        out.append(tiltri.parse_scenario(d, f"{name} seed {k}"))
    return out


def _steps(res, scenario) -> int:
    """World-steps a run took: its plant steps to the time it stopped (20000 when completed)."""
    return round(float(res.t[-1]) / scenario.simulation.plant_step_s)


def _simulate_loop(name: str):
    def make(worlds: int):
        worlds_ = scenarios(name, worlds)
        tiltri.simulate(worlds_[0], LAW)  # the library loaded, the caches warm
        info = {"statuses": {}}

        def run() -> int:
            n, statuses = 0, {}
            for s in worlds_:
                res = tiltri.simulate(s, LAW)
                n += _steps(res, s)
                statuses[res.status] = statuses.get(res.status, 0) + 1
            info["statuses"] = statuses
            return n

        run.info = info
        return run

    return make


def _vehicle_batch(name: str):
    def make(worlds: int):
        from tiltri import _core

        worlds_ = scenarios(name, worlds)
        dt = float(worlds_[0].simulation.plant_step_s)
        _core.run_vehicle_batch(worlds_[:1], LAW)  # the library loaded, the caches warm
        info = {"statuses": {}}

        def run() -> int:
            n, statuses = 0, {}
            for r, _ in _core.run_vehicle_batch(worlds_, LAW):
                n += round(r.t_stop / dt)
                key = "completed" if r.status == _core.Status.OK else _core.STATUS.get(r.status, str(r.status))
                statuses[key] = statuses.get(key, 0) + 1
            info["statuses"] = statuses
            return n

        run.info = info
        return run

    return make


def _campaign_file(folder: Path, worlds: int) -> Path:
    """A campaign of W samples of vehicle_real, each drawing its turbulence seed from 0 .. W-1."""
    folder.mkdir(parents=True, exist_ok=True)
    f = folder / "peers.toml"
    base = (ROOT / "scenarios" / "vehicle_real.toml").as_posix()
    f.write_text(f'name = "peers"\nbase = "{base}"\ncontrollers = ["{LAW}"]\nsamples = {worlds}\nseed = 1\n'
                 f'chunk_size = 25\n\n[[parameter]]\npath = "world.wind.seed"\ndistribution = "choice"\n'
                 f'values = [{", ".join(str(k) for k in range(worlds))}]\n')
    return f


def _campaign(worlds: int):
    from tiltri.campaign import load_campaign, read_results, run_campaign

    tmp = tempfile.TemporaryDirectory(prefix="tiltri-peers-")
    folder = Path(tmp.name)
    plan = load_campaign(_campaign_file(folder / "w", worlds))
    sim = plan.sample(0)[1].simulation
    dt, per_world = float(sim.plant_step_s), round(sim.duration_s / sim.plant_step_s)
    run_campaign(load_campaign(_campaign_file(folder / "warm", 1)), folder / "warm" / "out", workers=1,
                 progress=False, report=False)  # the library loaded, pyarrow imported, the caches warm
    info = {"statuses": {}, "seeds": "each sample draws its seed from 0 .. W-1 (with replacement)"}
    count = [0]

    def run() -> int:
        out = folder / f"out{count[0]}"  # a fresh folder: a campaign skips the chunks already on disk
        count[0] += 1
        run_campaign(plan, out, workers=1, progress=False, report=False)
        return worlds * per_world  # verify() counts what the runs took

    def verify(_n: int) -> int:
        table = read_results(folder / f"out{count[0] - 1}").to_pydict()
        statuses = {}
        for s in table["status"]:
            statuses[s] = statuses.get(s, 0) + 1
        info["statuses"] = statuses
        return sum(round(t / dt) for t in table["t_stop"])

    run.info = info
    run.verify = verify
    run.folder = tmp  # the temporary folder lives as long as the run
    return run


ENGINES = [
    Engine("tiltri simulate loop", f"vehicle_real: {SCENARIOS['vehicle_real']}",
           "W tiltri.simulate runs in a loop, one core", _simulate_loop("vehicle_real")),
    Engine("tiltri campaign", f"vehicle_real: {SCENARIOS['vehicle_real']}",
           "run_campaign, 1 worker (in-process), W samples, chunks of 25", _campaign),
    Engine("tiltri vehicle batch", f"vehicle_real: {SCENARIOS['vehicle_real']}",
           "tiltri._core.run_vehicle_batch: W worlds in one call of tt_batch_vehicle_run, one core",
           _vehicle_batch("vehicle_real")),
    Engine("tiltri simulate loop (paper)", f"vehicle_paper: {SCENARIOS['vehicle_paper']}",
           "W tiltri.simulate runs in a loop, one core", _simulate_loop("vehicle_paper")),
]

"""crazyflow's side of benchmarks/peers: world-steps per second of crazyflow 0.4.0's Sim on one core.

Runs in its own virtual environment (build/peers-venv: crazyflow and JAX), never in the project's;
``run.py`` starts it pinned with ``taskset -c CORE`` and with XLA held to one thread
(XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1", OMP/MKL/OPENBLAS
threads 1); JAX_ENABLE_X64=1 gives the float64 rows, otherwise JAX's default float32.

The world (README.md says what crazyflow integrates): one Crazyflie 2.1 Brushless (``cf21B_500``,
crazyflow's default drone) per world, ``dynamics="first_principles"`` (rigid body, four rotors with
their own speed dynamics), ``control="attitude"`` (crazyflow's port of the firmware's Mellinger
attitude controller, then the mixer to rotor speeds), ``integrator="rk4"``, ``freq=1000`` with
``attitude_freq`` and ``force_torque_freq`` 1000: the controller and an RK4 step every 1 ms. Each
world starts hovering 10 m up (rotors at their hover speed) and is commanded a roll and pitch of
up to 3 deg (its own, drawn per world), then at half time a second one, with the collective
thrust that holds its weight at that tilt.

Engines (rows):
  * scan: ``Sim.step(1000)`` per call (crazyflow's ``jax.lax.scan`` over 1000 steps, 1 s
    simulated a call); a run is 20 s simulated at 1 world, 2 s at more.
  * step(1): ``attitude_control`` and ``Sim.step(1)`` per 1 ms, from Python, as crazyflow's own
    benchmark loop (benchmark/main.py) does at freq // control_freq = 1; a run is 2 s at 1
    world, 0.2 s at more.
Warm-up: every run starts from the same initial data; make() runs the whole run twice before the
timing, which compiles every signature it meets (the first call on fresh data and the following
ones on a step's output compile separately); the jit caches are counted before and after the
timing, and a compile inside it is reported (``compiled_while_timed``). Results are blocked on
(``jax.block_until_ready``) before the clock stops.

``--check`` instead runs a short 1024-world scan as started (run.py starts it unpinned, with the
XLA flags and without) and reports its CPU / wall time and how many of its threads took at
least 5 % of its CPU time: on 2 CPUs, CPU / wall near 1 with two threads at half each says that
they take turns (one core's worth at a time); XLA computing on both cores at once reads near 2.

Usage: crazyflow_side.py --out FILE.json [--worlds 1,1024] [--repeats-one 7] [--repeats-many 5] [--check]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _harness import Engine, measure, schedstat, threads_between, write_json  # noqa: E402

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

FREQ = 1000  #: Hz, dynamics, attitude and force-torque controllers alike
CHUNK = 1000  #: steps per Sim.step call of the scan engine (1 s simulated)
TILT_DEG = 3.0  #: the largest commanded roll or pitch
START_Z = 10.0  #: m, start altitude (crazyflow's z is up)
SEED = 7
MODEL = "Crazyflie 2.1 Brushless, first_principles, Mellinger attitude, RK4, 1 kHz"


def _sim(worlds: int):
    from crazyflow.control import Control
    from crazyflow.drones import Drone
    from crazyflow.dynamics import Dynamics
    from crazyflow.sim import Sim
    from crazyflow.sim.integration import Integrator

    return Sim(n_worlds=worlds, n_drones=1, drone=Drone.cf21B_500, dynamics=Dynamics.first_principles,
               control=Control.attitude, integrator=Integrator.rk4, freq=FREQ, attitude_freq=FREQ,
               force_torque_freq=FREQ, device="cpu")


class _World:
    """A Sim of W worlds, its initial data (hover at START_Z) and the two commands of a run."""

    def __init__(self, worlds: int):
        self.sim = sim = _sim(worlds)
        p = sim.data.params
        mass = float(np.asarray(p.mass).ravel()[0])
        g = -float(np.asarray(p.gravity_vec)[2])
        k0, k1, k2 = (float(x) for x in np.asarray(p.rpm2thrust).reshape(-1, 3)[0])
        rpm = (-k1 + math.sqrt(k1 * k1 - 4.0 * k2 * (k0 - mass * g / 4.0))) / (2.0 * k2)  # hover speed
        st = sim.data.states
        dtype = st.pos.dtype
        self.init = sim.data.replace(states=st.replace(pos=st.pos.at[..., 2].set(START_Z),
                                                       rotor_vel=jnp.full_like(st.rotor_vel, rpm)))
        rng = np.random.default_rng(SEED)
        self.cmds = []
        for _ in range(2):
            rp = np.radians(rng.uniform(-TILT_DEG, TILT_DEG, size=(worlds, 1, 2)))
            thrust = mass * g / (np.cos(rp[..., 0]) * np.cos(rp[..., 1]))
            cmd = np.concatenate([rp, np.zeros((worlds, 1, 1)), thrust[..., None]], axis=-1)
            self.cmds.append(jnp.asarray(cmd, dtype=dtype))
        self.dtype = str(dtype)
        self.hover_rpm = rpm

    def caches(self) -> int:
        """Compiled signatures of the step function (attitude_control is not jitted)."""
        size = getattr(self.sim._step, "_cache_size", None)
        return size() if callable(size) else -1

    def check(self) -> dict:
        """Finite state; attitude error against the second command (world max), altitude range."""
        from scipy.spatial.transform import Rotation

        st = self.sim.data.states
        leaves = [np.asarray(x) for x in (st.pos, st.quat, st.vel, st.ang_vel, st.rotor_vel)]
        rpy = Rotation.from_quat(np.asarray(st.quat).reshape(-1, 4)).as_euler("xyz")
        want = np.asarray(self.cmds[1]).reshape(-1, 4)[:, :2]
        z = np.asarray(st.pos)[..., 2]
        return {"finite": bool(all(np.isfinite(x).all() for x in leaves)),
                "max_tilt_error_deg": float(np.degrees(np.abs(rpy[:, :2] - want).max())),
                "z_min_m": float(z.min()), "z_max_m": float(z.max())}


def _scan_engine(worlds: int):
    w = _World(worlds)
    calls = 20 if worlds == 1 else 2  # 20 s simulated at 1 world, 2 s at more

    def run() -> int:
        w.sim.data = w.init
        for k in range(calls):
            if k in (0, calls // 2):
                w.sim.attitude_control(w.cmds[0 if k == 0 else 1])
            w.sim.step(CHUNK)
        jax.block_until_ready(w.sim.data)
        return worlds * CHUNK * calls

    return w, run


def _step1_engine(worlds: int):
    w = _World(worlds)
    steps = 2000 if worlds == 1 else 200

    def run() -> int:
        w.sim.data = w.init
        for k in range(steps):
            w.sim.attitude_control(w.cmds[0 if k < steps // 2 else 1])
            w.sim.step(1)
        jax.block_until_ready(w.sim.data)
        return worlds * steps

    return w, run


def _engine(name: str, how: str, build) -> Engine:
    def make(worlds: int):
        w, inner = build(worlds)
        t0 = time.perf_counter()
        inner()  # compiles the first call on fresh data and the calls on a step's output
        compile_s = time.perf_counter() - t0
        inner()
        before = w.caches()
        info = {"dtype": w.dtype, "hover_rpm": w.hover_rpm, "first_run_s": compile_s}

        def run() -> int:
            return inner()

        def verify(n: int) -> int:
            info["compiled_while_timed"] = w.caches() - before
            info.update(w.check())
            return n

        run.info = info
        run.verify = verify
        return run

    return Engine(name, MODEL, how, make)


def engines(precision: str) -> list[Engine]:
    return [
        _engine(f"crazyflow {precision} scan", "one Sim of W worlds, Sim.step(1000) per call (lax.scan)", _scan_engine),
        _engine(f"crazyflow {precision} step(1)", "one Sim of W worlds, attitude_control + Sim.step(1) per 1 ms "
                "from Python (its benchmark loop)", _step1_engine),
    ]


def _threads() -> int:
    with open("/proc/self/status") as fh:
        return int(next(line for line in fh if line.startswith("Threads:")).split()[1])


def check(worlds: int = 1024, seconds: float = 3.0) -> dict:
    """A short 1024-world scan as started (run.py starts it unpinned): CPU / wall, and what its
    threads did (_harness.threads_between). CPU / wall reads below 1 when other processes hold
    the cores, whatever the process asks for: read it beside the run-queue wait."""
    w, _ = _scan_engine(worlds)
    w.sim.data = w.init
    w.sim.attitude_control(w.cmds[0])
    for _ in range(3):
        w.sim.step(100)
    jax.block_until_ready(w.sim.data)
    s0 = schedstat()
    c0, t0, n = time.process_time(), time.perf_counter(), 0
    while time.perf_counter() - t0 < seconds:
        w.sim.step(100)
        jax.block_until_ready(w.sim.data)
        n += 1
    c, t = time.process_time() - c0, time.perf_counter() - t0
    return {"worlds": worlds, "world_steps": worlds * 100 * n, "cpu_s": c, "wall_s": t, "cpu_over_wall": c / t,
            "rate_cpu": worlds * 100 * n / c, "affinity": sorted(os.sched_getaffinity(0)), "threads": _threads(),
            **threads_between(s0, schedstat())}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--worlds", default="1,1024")
    ap.add_argument("--repeats-one", type=int, default=7)
    ap.add_argument("--repeats-many", type=int, default=5)
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    import crazyflow
    from importlib.metadata import version

    precision = "f64" if jax.config.jax_enable_x64 else "f32"
    head = {"crazyflow": version("crazyflow"), "jax": jax.__version__, "jaxlib": version("jaxlib"),
            "precision": precision, "python": sys.version.split()[0], "xla_flags": os.environ.get("XLA_FLAGS", ""),
            "affinity": sorted(os.sched_getaffinity(0)), "crazyflow_path": str(Path(crazyflow.__file__).parent)}
    if a.check:
        write_json(a.out, {**head, "check": check()})
        return 0
    rows = []
    for engine in engines(precision):
        for worlds in (int(x) for x in a.worlds.split(",")):
            r = measure(engine, worlds, a.repeats_one if worlds == 1 else a.repeats_many)
            r["info"]["thread_count"] = _threads()
            rows.append(r)
            print(f"  {r['engine']:<24} W={worlds:<5} {r['rate_cpu']['median']:.3e} world-steps/s (CPU), "
                  f"CPU/wall {r['cpu_over_wall']['median']:.2f}", file=sys.stderr, flush=True)
    write_json(a.out, {**head, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())

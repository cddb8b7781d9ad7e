"""Throughput of the Gymnasium environment ``tiltri/Attitude-v0`` (paper scenario, torque action,
random actions): world-steps per second of one world (``AttitudeEnv``, one ``step`` per sample)
and of 256 worlds stepped in one C call (``AttitudeVectorEnv``), with 1 and with 2 threads.

How: REPS repetitions, the configurations interleaved within each: one world for STEPS_1 steps,
then 256 worlds for STEPS_N vector steps with 1 thread and with 2 threads. Actions are uniform in
[-1, 1], drawn before the timing (a pool of batches cycled through), so the figures are the
environment's: action scaling, the C step, observation, reward and episode end, and the resets
of the worlds whose episode ended (random torques tip a world past the 45 deg error bound after
a few hundred samples; each reset rebuilds that world). Wall time (perf_counter), CPU time of
the process beside it; reported: the median of the REPS repetitions with min and max.

Target: 256 worlds >= 5e5 world-steps/s on 2 cores (median), in the better of the two thread
counts (``threads`` is the user's choice: on a loaded machine 2 threads contend with the other
load and 1 can be faster). The ratio of 256 worlds (that thread count) to one world, from the same
repetitions, is printed beside.

Then the lanes: the vector environment steps its worlds by ``tt_env_step_lanes`` (the plants' RK4
across the batch engines' SIMD lanes, tt_env.h); the same environment with ``worlds.lanes =
False`` calls the world-by-world ``tt_env_step`` (the same results bit for bit). 64 and 256 worlds
of the paper's scenario and of vehicle_real (the rotor-level vehicle with every world term),
random torques, 1 thread, LANE_STEPS vector steps each; both ways interleaved within each of the
REPS repetitions, world-steps/s and the ratio lanes / world by world per repetition, median (min,
max). Target: the lanes not slower, ratio >= 1 (median) at 256 worlds of each plant.
Exits 1 and prints MISSED when a target is missed.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from tiltri.gym import AttitudeEnv, AttitudeVectorEnv  # noqa: E402
from _verdict import verdict  # noqa: E402

REPS = 5
N_WORLDS = 256
STEPS_1 = 20000   # steps of the single world per repetition
STEPS_N = 2000    # vector steps per repetition (512 000 world-steps)
POOL = 64         # pre-drawn action batches
TARGET = 5e5      # world-steps/s, 256 worlds
LANE_WORLDS = (64, 256)
LANE_PLANTS = {"paper": ("scenarios/paper.toml", 1000), "vehicle_real": ("scenarios/vehicle_real.toml", 400)}
LANE_TARGET = 1.0  # lanes / world by world, 256 worlds, each plant


def _single(env: AttitudeEnv, actions: np.ndarray) -> tuple[float, float, int]:
    env.reset(seed=0)
    resets = 0
    c0, t0 = time.process_time(), time.perf_counter()
    for k in range(STEPS_1):
        _, _, terminated, truncated, _ = env.step(actions[k % POOL])
        if terminated or truncated:
            env.reset()
            resets += 1
    return time.perf_counter() - t0, time.process_time() - c0, resets


def _vector(env: AttitudeVectorEnv, actions: np.ndarray) -> tuple[float, float, int]:
    env.reset(seed=0)
    ends = 0
    c0, t0 = time.process_time(), time.perf_counter()
    for k in range(STEPS_N):
        _, _, terminated, truncated, _ = env.step(actions[k % POOL])
        ends += int(terminated.sum() + truncated.sum())
    return time.perf_counter() - t0, time.process_time() - c0, ends


def _vector_steps(env: AttitudeVectorEnv, actions: np.ndarray, steps: int) -> float:
    """World-steps/s of steps vector steps from a reset (resets of ended episodes included)."""
    env.reset(seed=0)
    t0 = time.perf_counter()
    for k in range(steps):
        env.step(actions[k % POOL])
    return env.num_envs * steps / (time.perf_counter() - t0)


def _lanes(rng: np.random.Generator) -> list[tuple[bool, str]]:
    """The lanes against the world-by-world step, each plant and size, interleaved; prints, and
    returns the targets' checks."""
    envs = {(plant, n): AttitudeVectorEnv(n, scenario=ROOT / path)
            for plant, (path, _) in LANE_PLANTS.items() for n in LANE_WORLDS}
    actions = {key: rng.uniform(-1, 1, (POOL, key[1], 3)).astype(np.float32) for key in envs}
    rate: dict[tuple[str, int, bool], list[float]] = {}
    for (plant, n), env in envs.items():  # warm-up
        for lanes in (False, True):
            env.worlds.lanes = lanes
            _vector_steps(env, actions[plant, n], 50)
    for _ in range(REPS):
        for (plant, n), env in envs.items():
            for lanes in (False, True):
                env.worlds.lanes = lanes
                rate.setdefault((plant, n, lanes), []).append(
                    _vector_steps(env, actions[plant, n], LANE_PLANTS[plant][1]))
    for env in envs.values():
        env.close()
    print(f"  the lanes (tt_env_step_lanes) against world by world (tt_env_step), 1 thread, random torques, "
          f"world-steps/s:")
    checks = []
    for plant, n in envs:
        one, lanes = rate[plant, n, False], rate[plant, n, True]
        ratios = [a / b for a, b in zip(lanes, one, strict=True)]
        print(f"    {plant:12s} {n:3d} worlds: lanes {_spread(lanes, '.4g')}, world by world {_spread(one, '.4g')}, "
              f"lanes / world by world {_spread(ratios, '.2f')}x  ({LANE_PLANTS[plant][1]} vector steps)")
        if n == max(LANE_WORLDS):
            checks.append((statistics.median(ratios) >= LANE_TARGET,
                           f"{plant}, {n} worlds: lanes / world by world {statistics.median(ratios):.2f}x "
                           f"< {LANE_TARGET:.2f}x"))
    print(f"  target: lanes / world by world >= {LANE_TARGET:.2f}x (median) at {max(LANE_WORLDS)} worlds of each plant")
    return checks


def _spread(xs: list[float], f: str) -> str:
    return f"{statistics.median(xs):{f}} (min {min(xs):{f}}, max {max(xs):{f}})"


def main() -> int:
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    rng = np.random.default_rng(2024)
    a1 = rng.uniform(-1, 1, (POOL, 3)).astype(np.float32)
    an = rng.uniform(-1, 1, (POOL, N_WORLDS, 3)).astype(np.float32)
    single = AttitudeEnv()
    vectors = {t: AttitudeVectorEnv(N_WORLDS, threads=t) for t in (1, 2)}
    _single(single, a1)  # warm-up: library, caches, thread pool
    for v in vectors.values():
        _vector(v, an)
    rate1: list[float] = []
    raten: dict[int, list[float]] = {1: [], 2: []}
    cpu_share: dict[str, list[float]] = {"1 world": [], "256 worlds, 1 thread": [], "256 worlds, 2 threads": []}
    resets1, endsn = 0, 0
    for _ in range(REPS):
        wall, cpu, r = _single(single, a1)
        rate1.append(STEPS_1 / wall)
        cpu_share["1 world"].append(cpu / wall)
        resets1 += r
        for t, v in vectors.items():
            wall, cpu, e = _vector(v, an)
            raten[t].append(N_WORLDS * STEPS_N / wall)
            cpu_share[f"256 worlds, {t} thread{'s' * (t > 1)}"].append(cpu / wall)
            endsn += e
    for v in vectors.values():
        v.close()
    best = max((1, 2), key=lambda t: statistics.median(raten[t]))
    ratios = [n / s for n, s in zip(raten[best], rate1, strict=True)]

    print(f"bench_gym: tiltri/Attitude-v0, paper scenario, random torque actions; {REPS} repetitions, "
          f"{cores} cores available")
    print(f"  1 world:                 {_spread(rate1, '.4g')} world-steps/s  ({STEPS_1} steps a repetition, "
          f"{resets1} episode ends in all)")
    for t in (1, 2):
        print(f"  {N_WORLDS} worlds, {t} thread{'s' * (t > 1)}:  {_spread(raten[t], '.4g')} world-steps/s  "
              f"({STEPS_N} vector steps a repetition)")
    print(f"  episode ends in the {N_WORLDS}-world runs: {endsn} (each world reset at its next step)")
    print(f"  {N_WORLDS} worlds ({best} thread{'s' * (best > 1)}) / 1 world: {_spread(ratios, '.1f')}x")
    print("  CPU / wall: " + ", ".join(f"{k} {statistics.median(v):.0%}" for k, v in cpu_share.items()))
    print(f"  target: {N_WORLDS} worlds >= {TARGET:.0e} world-steps/s (median, the better thread count: {best})")
    lane_checks = _lanes(rng)
    return verdict([(statistics.median(raten[best]) >= TARGET,
                     f"{N_WORLDS} worlds, {best} thread{'s' * (best > 1)}: {statistics.median(raten[best]):.4g} "
                     f"world-steps/s < {TARGET:.0e}")] + lane_checks)


if __name__ == "__main__":
    sys.exit(main())

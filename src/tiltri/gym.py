"""Gymnasium environments over the core's digital loop: ``tiltri/Attitude-v0``.

An episode is one run of a scenario with the law replaced by the agent: each step is one
controller sample of ``tt_sim_run``'s loop (the core's ``tt_env_step`` calls the same sample
body; ``tt_env_step_lanes``, which the environments call, gives its results bit for bit with the
plants' RK4 across the batch engines' SIMD lanes), so stepping an environment with the torques a
law commanded reproduces that law's run. :class:`AttitudeVectorEnv` steps N worlds in one C call.
See docs/gym.md for the observation, the action, the reward and the episode end, with their units.

``import tiltri.gym`` registers ``tiltri/Attitude-v0`` (``gymnasium.make`` and
``gymnasium.make_vec``); the id ``"tiltri.gym:tiltri/Attitude-v0"`` imports it on the way.
"""

from __future__ import annotations

import ctypes as C
import math
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Sequence

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core
from .campaign import Plan, load_envelope
from .scenario import Scenario, ScenarioError, load_scenario

__all__ = ["ENV_ID", "AttitudeEnv", "AttitudeVectorEnv", "register_envs", "OBS_ATTITUDE"]

ENV_ID = "tiltri/Attitude-v0"
#: names and units of the observation's first values, every plant (tt_env.h)
OBS_ATTITUDE: tuple[tuple[str, str], ...] = tuple(
    (f"{name}_{axis}", unit) for name, unit in (("e", "rad"), ("Omega", "rad/s"), ("y_d", "rad"),
                                                ("y_d_dot", "rad/s"), ("y_d_ddot", "rad/s^2"))
    for axis in ("roll", "pitch", "yaw"))
#: the observation's bound (+-) for each block of three of OBS_ATTITUDE; observations are clipped to it
OBS_BOUNDS: tuple[tuple[str, float], ...] = (("e", math.pi), ("Omega", 100.0), ("y_d", math.pi),
                                             ("y_d_dot", 100.0), ("y_d_ddot", 1e4))
#: the vehicle's further observed states (tt_vehicle.h x[7..19]) and their bounds (+-)
VEHICLE_BOUNDS: tuple[tuple[str, float], ...] = tuple(
    (name, bound) for names, bound in ((("north", "east", "down"), 1e4), (("v_north", "v_east", "v_down"), 1e3),
                                       (("rotor_speed_0", "rotor_speed_1", "rotor_speed_2"), 1e4),
                                       (("tilt_0", "tilt_1", "tilt_2"), math.pi), (("soc",), 1.0)) for name in names)
ACTIONS = ("torque", "actuators")
_OK = int(_core.Status.OK)
_dp = C.POINTER(C.c_double)


def _bad(name: str, value: Any, allowed: str) -> ValueError:
    return ValueError(f"tiltri/Attitude-v0: {name} = {value!r}: {allowed}")


def _positive(name: str, value: Any, allow_zero: bool = False) -> float:
    ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool) \
        and math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        raise _bad(name, value, f"must be a finite number {'>= 0' if allow_zero else '> 0'}")
    return float(value)


def _scenario(scenario: Scenario | str | os.PathLike | None) -> Scenario:
    if scenario is None:
        from .studies import bundled_scenario

        return load_scenario(bundled_scenario("paper"))
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, (str, os.PathLike)):
        return load_scenario(scenario)
    raise _bad("scenario", scenario, "must be a tiltri.Scenario or the path of a scenario file")


class _Config:
    """The validated options shared by every world of an environment."""

    def __init__(self, scenario, envelope, action, torque_scale_n_m, w_track, w_effort, max_error_deg,
                 observe_time):
        self.scenario = _scenario(scenario)
        s = self.scenario
        if s.sensors is not None or s.estimator is not None:
            raise ScenarioError(s.source, "sensors" if s.sensors is not None else "estimator", None,
                                "the environment observes the true state: remove [sensors] and [estimator] "
                                "(simulated sensors run through tiltri.simulate)")
        if s.flight_stack:
            raise ScenarioError(s.source, "mission" if s.mission is not None else "position_control", None,
                                "the agent is the attitude law of attitude flight: remove [mission] and "
                                "[position_control] (the position flight stack runs through tiltri.simulate)")
        if envelope is None or isinstance(envelope, Plan):
            self.envelope = envelope
        elif isinstance(envelope, (str, os.PathLike)):
            self.envelope = load_envelope(Path(envelope), base=self.scenario)
        else:
            raise _bad("envelope", envelope, "must be None, the path of a campaign file or a tiltri.campaign.Plan")
        if action not in ACTIONS:
            raise _bad("action", action, f"must be one of {', '.join(map(repr, ACTIONS))}")
        if action == "actuators" and s.plant != "vehicle":
            raise _bad("action", action, f"needs the rotor-level vehicle (a scenario with vehicle.airframe); "
                       f"{s.source} is the torque-level plant: use action='torque'")
        self.action = action
        scale = np.broadcast_to(np.asarray(torque_scale_n_m, dtype=float), (3,)) \
            if np.ndim(torque_scale_n_m) in (0, 1) and np.size(torque_scale_n_m) in (1, 3) else None
        if scale is None or not (np.all(np.isfinite(scale)) and np.all(scale > 0)):
            raise _bad("torque_scale_n_m", torque_scale_n_m, "must be one finite number > 0 or three of them [N m]")
        self.torque_scale = scale.copy()
        self.w_track = _positive("w_track", w_track, allow_zero=True)
        self.w_effort = _positive("w_effort", w_effort, allow_zero=True)
        self.max_error = math.radians(_positive("max_error_deg", max_error_deg))
        if self.max_error > math.pi:
            raise _bad("max_error_deg", max_error_deg, "must be in (0, 180] [deg]")
        if not isinstance(observe_time, bool):
            raise _bad("observe_time", observe_time, "must be True or False")
        self.observe_time = observe_time
        self.dt = s.simulation.controller_period_s
        self.n_samples = s.simulation.n_samples
        model = _core.load("float64").plants[s.plant]
        self.nx, self.nu = model.nx, model.nu
        self.n_obs_core = len(OBS_ATTITUDE) + self.nx - _core.PLANT_NX
        self.n_act = self.nu if action == "actuators" else 3
        if action == "actuators":  # [-1, 1] onto the actuators' command ranges
            a = s.vehicle.airframe
            lo = [a.rotor_speed_min_rad_s] * 3 + [math.radians(r.tilt_min_deg) for r in a.rotors]
            hi = [a.rotor_speed_max_rad_s] * 3 + [math.radians(r.tilt_max_deg) for r in a.rotors]
            lo += [0.0] * (self.nu - len(lo))
            hi += [0.0] * (self.nu - len(hi))
            self.act_mid, self.act_half = (np.array(hi) + np.array(lo)) / 2, (np.array(hi) - np.array(lo)) / 2
        high = np.concatenate([np.repeat([b for _, b in OBS_BOUNDS], 3),
                               [b for _, b in VEHICLE_BOUNDS][: self.nx - _core.PLANT_NX]]
                              + ([[1.0]] if observe_time else []))
        low = -high
        if observe_time:
            low[-1] = 0.0
        self.obs_low, self.obs_high = low[: self.n_obs_core], high[: self.n_obs_core]
        self.observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.n_act,), dtype=np.float32)


class _Worlds:
    """N worlds of the core (tt_env_params and tt_env_state arrays), stepped in one C call."""

    def __init__(self, cfg: _Config, n: int, threads: int):
        self.cfg, self.n = cfg, n
        self.core = _core.load("float64")
        self.params = (_core.EnvParams * n)()
        self.states = (_core.EnvState * n)()
        E = _core.EnvState
        self.view = np.frombuffer(self.states, dtype=np.dtype({  # k, status, x of every world, in place
            "names": ["k", "status", "x"], "formats": [f"i{C.sizeof(C.c_long)}", "i4", ("f8", _core.SIM_NX_MAX)],
            "offsets": [E.k.offset, E.status.offset, E.x.offset], "itemsize": C.sizeof(E)}))
        self.obs = np.zeros((n, cfg.n_obs_core))
        self.status = np.zeros(n, dtype=np.intc)
        self.keep: list[Any] = [None] * n
        self.drawn: list[dict[str, float]] = [{} for _ in range(n)]
        self.threads = threads
        self.pool = ThreadPoolExecutor(threads) if threads > 1 else None
        cuts = np.linspace(0, n, threads + 1).astype(int) if threads > 1 else [0, n]
        self.slices = [(int(a), int(b)) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
        # tt_env_step_lanes' work area, one per slice (the slices step at once), allocated once;
        # lanes False: the world-by-world tt_env_step (the same results; benchmarks/bench_gym.py)
        self.work_size = int(self.core.lib.tt_env_work_size())
        self.works = [(C.c_char * self.work_size)() for _ in self.slices]
        self.lanes = True

    def reset(self, w: int, rng: np.random.Generator) -> None:
        """World w from the scenario, or a scenario drawn from the envelope with rng."""
        cfg = self.cfg
        if cfg.envelope is not None:
            self.drawn[w], s = cfg.envelope.draw(rng, name=f"{cfg.scenario.name}#world{w}")
        else:
            s = cfg.scenario
        core = self.core
        model = core.plants[s.plant]
        sp = _core.sim_params(s)
        pp = _core.vehicle_params(s) if s.plant == "vehicle" else _core.plant_params(s)
        work = (C.c_double * ((model.work_size + 7) // 8))()
        act = core.setup_actuation(s) if cfg.action == "torque" else None  # None on the paper's plant
        p = self.params[w]
        p.sim = C.addressof(sp)  # kept alive by self.keep
        p.plant = _core.SimPlant(C.addressof(model), C.addressof(pp), C.addressof(work))
        p.act = None if act is None else C.addressof(act)
        p.action = _core.ENV_INPUT if cfg.action == "actuators" else _core.ENV_TORQUE
        if cfg.action == "actuators":  # the airframe's own check, as with the flight software
            field = C.c_char_p()
            if core.lib.tt_vehicle_check(C.byref(pp), C.byref(field)) != _OK:
                raise ScenarioError(s.source, "vehicle.airframe", s.vehicle.airframe.name or None,
                                    f"refused by the vehicle's check ({(field.value or b'?').decode()})")
        self.keep[w] = (sp, pp, work, act)
        x0 = np.ascontiguousarray(s.initial_state, dtype=float)
        row = self.obs[w]
        st = core.lib.tt_env_reset(C.byref(p), C.byref(self.states[w]), x0.ctypes.data_as(_dp),
                                   row.ctypes.data_as(_dp))
        if st != _OK:
            raise ScenarioError(s.source, "<scenario>", None,
                                f"rejected by the core's plant or loop check ({_core.STATUS.get(st, st)})")

    def step(self, u: np.ndarray) -> None:
        """One sample of every world with plant-side actions u (n, n_act), float64 C-ordered."""
        lib, n_act, n_obs = self.core.lib, u.shape[1], self.obs.shape[1]
        pe, se = C.sizeof(_core.EnvParams), C.sizeof(_core.EnvState)
        p0, s0 = C.addressof(self.params), C.addressof(self.states)
        a0, o0, st0 = u.ctypes.data, self.obs.ctypes.data, self.status.ctypes.data

        def run(j: int) -> int:
            a, b = self.slices[j]
            if not self.lanes:
                return lib.tt_env_step(b - a, p0 + a * pe, s0 + a * se, a0 + 8 * a * n_act, n_act,
                                       o0 + 8 * a * n_obs, n_obs, st0 + self.status.itemsize * a)
            return lib.tt_env_step_lanes(b - a, p0 + a * pe, s0 + a * se, a0 + 8 * a * n_act, n_act,
                                         o0 + 8 * a * n_obs, n_obs, st0 + self.status.itemsize * a,
                                         C.addressof(self.works[j]), self.work_size)

        if self.pool is None or len(self.slices) < 2:
            rc = [run(0)]
        else:
            rc = list(self.pool.map(run, range(len(self.slices))))
        if any(r != _OK for r in rc):
            raise RuntimeError(f"the core's env step refused its arguments: {[_core.STATUS.get(r, r) for r in rc]}")

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown()
            self.pool = None


class _Batch:
    """What the single and the vector environment share: spaces, scaling, reward, episode end."""

    def _setup(self, n: int, scenario, envelope, action, torque_scale_n_m, w_track, w_effort, max_error_deg,
               observe_time, threads) -> None:
        if isinstance(threads, bool) or not isinstance(threads, int) or not 1 <= threads <= max(1, n):
            raise _bad("threads", threads, f"must be a whole number from 1 to the number of worlds ({n})")
        self.cfg = _Config(scenario, envelope, action, torque_scale_n_m, w_track, w_effort, max_error_deg,
                           observe_time)
        self.worlds = _Worlds(self.cfg, n, threads)

    def _physical(self, actions, n: int) -> np.ndarray:
        """The plant-side commands of normalised actions (n, n_act), clipped to [-1, 1]."""
        cfg = self.cfg
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (n, cfg.n_act) and not (n == 1 and a.shape == (cfg.n_act,)):
            raise ValueError(f"tiltri/Attitude-v0: an action has shape {np.shape(actions)}; expected "
                             f"{(cfg.n_act,) if n == 1 else (n, cfg.n_act)}")
        a = a.reshape(n, cfg.n_act)
        if not np.all(np.isfinite(a)):
            raise ValueError("tiltri/Attitude-v0: an action holds NaN or Inf; actions must be finite")
        a = np.clip(a, -1.0, 1.0)
        self._last_action = a
        if cfg.action == "torque":
            return np.ascontiguousarray(a * cfg.torque_scale)
        return np.ascontiguousarray(cfg.act_mid + a * cfg.act_half)

    def _observation(self) -> np.ndarray:
        cfg, w = self.cfg, self.worlds
        if not cfg.observe_time:
            return np.clip(w.obs, cfg.obs_low, cfg.obs_high).astype(np.float32)
        out = np.empty((w.n, cfg.n_obs_core + 1), dtype=np.float32)
        out[:, :-1] = np.clip(w.obs, cfg.obs_low, cfg.obs_high)
        out[:, -1] = w.view["k"] / cfg.n_samples
        return out

    def _advance(self, actions, n: int):
        """Step every world once: (reward, terminated, truncated) as arrays over the worlds."""
        cfg, w = self.cfg, self.worlds
        u = self._physical(actions, n)
        w.step(u)
        e = w.obs[:, 0:3]
        effort = u if cfg.action == "torque" else self._last_action
        reward = -(cfg.w_track * np.einsum("ij,ij->i", e, e)
                   + cfg.w_effort * np.einsum("ij,ij->i", effort, effort)) * cfg.dt
        terminated = (w.status != _OK) | (np.abs(e).max(axis=1) > cfg.max_error)
        truncated = (w.view["k"] >= cfg.n_samples) & ~terminated
        return reward, terminated, truncated

    @property
    def state(self) -> np.ndarray:
        """The plant state of every world now, (n, nx), float64, in the order of the core's
        ``tiltri._core.PLANTS`` names (a copy)."""
        return self.worlds.view["x"][:, : self.cfg.nx].copy()


_DOC_KWARGS = """
    Parameters
    ----------
    scenario : Scenario or path, optional
        Any tiltri scenario (default: the paper's, ``scenarios/paper.toml``). The episode lasts its
        ``simulation.duration_s``; one step is one ``simulation.controller_period_s``.
    envelope : path or tiltri.campaign.Plan, optional
        A campaign file whose ``[[parameter]]`` entries are drawn at every reset (faults,
        disturbances, initial attitude, ...) over ``scenario``, from the environment's
        ``np_random``; None: every episode is ``scenario`` itself.
    action : "torque" or "actuators"
        ``"torque"``: the body torque command, ``action * torque_scale_n_m`` [N m] (on the vehicle
        through its thrust command and allocator, as a law's). ``"actuators"`` (vehicle only):
        rotor speed and tilt commands, [-1, 1] mapped onto each actuator's command range.
    torque_scale_n_m : float or 3 floats
        Torque of action 1 on each axis [N m] (default 2).
    w_track, w_effort : float
        Reward weights: reward = -(w_track |e|^2 + w_effort |u|^2) dt, e the attitude error [rad]
        after the step, u the torque command [N m] (with ``"actuators"``: the clipped action).
    max_error_deg : float
        An episode terminates when an axis' attitude error exceeds this [deg] (default 45), or
        the plant state becomes non-finite.
    observe_time : bool
        Append t / duration, in [0, 1], to the observation.
"""


class AttitudeEnv(_Batch, gymnasium.Env):
    __doc__ = "Attitude control of a tiltri scenario, one world (``tiltri/Attitude-v0``).\n" + _DOC_KWARGS

    metadata = {"render_modes": []}

    def __init__(self, scenario: Scenario | str | os.PathLike | None = None, *,
                 envelope: str | os.PathLike | Plan | None = None, action: str = "torque",
                 torque_scale_n_m: float | Sequence[float] = 2.0, w_track: float = 1.0, w_effort: float = 0.01,
                 max_error_deg: float = 45.0, observe_time: bool = False, render_mode: str | None = None):
        if render_mode is not None:
            raise _bad("render_mode", render_mode, "must be None (the environment does not render)")
        self._setup(1, scenario, envelope, action, torque_scale_n_m, w_track, w_effort, max_error_deg,
                    observe_time, 1)
        self.observation_space = self.cfg.observation_space
        self.action_space = self.cfg.action_space
        self.render_mode = None
        self._needs_reset = True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.worlds.reset(0, self.np_random)
        self._needs_reset = False
        return self._observation()[0], self._info()

    def step(self, action):
        if self._needs_reset:
            raise RuntimeError("tiltri/Attitude-v0: call reset() before step() (and after an episode ends)")
        reward, terminated, truncated = self._advance(action, 1)
        self._needs_reset = bool(terminated[0] or truncated[0])
        return self._observation()[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), self._info()

    def _info(self) -> dict:
        v = self.worlds.view[0]
        return {"t": float(v["k"]) * self.cfg.dt, "status": _core.Status(int(v["status"])).name,
                "drawn": dict(self.worlds.drawn[0])}

    def close(self):
        self.worlds.close()
        super().close()


class AttitudeVectorEnv(_Batch, VectorEnv):
    __doc__ = ("N worlds of ``tiltri/Attitude-v0`` stepped in one C call (``gymnasium.make_vec``). World i "
               "reset with seed s + i draws what a single environment reset with seed s + i draws. A world "
               "whose episode ended is reset at the next step (``AutoresetMode.NEXT_STEP``: that step ignores "
               "its action and returns its first observation, reward 0).\n" + _DOC_KWARGS +
               """    num_envs : int
        Worlds (>= 1).
    threads : int
        Threads that step the batch, each a slice of the worlds (the C call releases the GIL).
""")

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, scenario: Scenario | str | os.PathLike | None = None, *,
                 envelope: str | os.PathLike | Plan | None = None, action: str = "torque",
                 torque_scale_n_m: float | Sequence[float] = 2.0, w_track: float = 1.0, w_effort: float = 0.01,
                 max_error_deg: float = 45.0, observe_time: bool = False, threads: int = 1,
                 render_mode: str | None = None, max_episode_steps: int | None = None):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise _bad("num_envs", num_envs, "must be a whole number >= 1")
        if render_mode is not None:
            raise _bad("render_mode", render_mode, "must be None (the environment does not render)")
        if max_episode_steps is not None:
            raise _bad("max_episode_steps", max_episode_steps,
                       "must be None: an episode lasts the scenario's simulation.duration_s")
        self._setup(num_envs, scenario, envelope, action, torque_scale_n_m, w_track, w_effort, max_error_deg,
                    observe_time, threads)
        self.num_envs = num_envs
        self.single_observation_space = self.cfg.observation_space
        self.single_action_space = self.cfg.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = None
        self._rngs: list[np.random.Generator] | None = None
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._started = False

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise _bad("seed", seed, f"must be None, one integer or {n} of them (one per world)")
        if self._rngs is None or seed is not None:
            self._rngs = [seeding.np_random(s)[0] if s is not None or self._rngs is None else self._rngs[i]
                          for i, s in enumerate(seeds)]
        for i in range(n):
            self.worlds.reset(i, self._rngs[i])
        self._autoreset[:] = False
        self._started = True
        return self._observation(), {}

    def step(self, actions):
        if not self._started:
            raise RuntimeError("tiltri/Attitude-v0: call reset() before step()")
        reward, terminated, truncated = self._advance(actions, self.num_envs)
        done = self._autoreset
        if done.any():  # NEXT_STEP: these worlds were not stepped; they start their next episode
            for i in np.flatnonzero(done):
                self.worlds.reset(int(i), self._rngs[i])
            reward[done], terminated[done], truncated[done] = 0.0, False, False
        self._autoreset = terminated | truncated
        return self._observation(), reward, terminated, truncated, {}

    def close_extras(self, **kwargs):
        self.worlds.close()


def register_envs() -> None:
    """Register ``tiltri/Attitude-v0`` with Gymnasium (the entry point of Gymnasium's
    ``gymnasium.envs`` plugin group; ``import tiltri.gym`` calls it). Registering again replaces
    nothing that is already there."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="tiltri.gym:AttitudeEnv",
                           vector_entry_point="tiltri.gym:AttitudeVectorEnv", disable_env_checker=False)


register_envs()

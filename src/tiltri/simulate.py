"""The simulation API: scenario in, :class:`Result` out."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import _core
from .controllers import (CORE_CONTROLLERS, Controller, NativeLaw, core_controller, load_controller, native_controller,
                          python_controller)
from .metrics import (RECOVERY_BAND_DEG, RECOVERY_ENVELOPE_S, SETTLING_BAND, Metrics, VehicleMetrics, compute_metrics,
                      response_indices, response_windows, vehicle_metrics)
from .scenario import Scenario, ScenarioError, check_precision, load_scenario

__all__ = ["Result", "simulate", "run_metrics", "run_metrics_batch", "STATE_NAMES"]

#: Names of the plant states in messages and ``Result.nonfinite``, from the core's registry:
#: phi, theta, psi [rad], roll_rate, pitch_rate, yaw_rate [rad/s], zeta [-].
STATE_NAMES: tuple[str, ...] = _core.PLANT_STATES


@dataclass(eq=False)
class Result:
    """One closed-loop run. Arrays have one row per controller sample (n rows); they are views
    into one row-major table written by the core (use ``np.ascontiguousarray`` where a packed
    copy is needed).

    Attributes
    ----------
    t : (n,) [s]; Z, Omega : (n, 3) [rad], [rad/s]; zeta : (n,) unmodeled dynamics;
    y_d : (n, 3) command [rad]; u : (n, 3) commanded torque [N m];
    e1 : (n, 3) [rad]; e2 : (n, 3) [rad/s]; v : (n, 3) robust term [rad/s^2];
    th1_hat, th2_hat : (n,) super-twisting gains; r : (n,) dynamic signal;
    theta_norm : (n,) Frobenius norm of the NN weights [N m] (0 without a network);
    Theta_hat : (n, nodes, 3) NN weights when recorded (``record_weights=True``), else None.
    status : "completed", "diverged", or, a vehicle on the ground of its [world], "landed" or
        "crashed"; reason : what stopped a run that did not complete;
    t_stop : [s] time of the last finite state; x_stop : (7,) that plant state, in the order of
    :data:`STATE_NAMES`; nonfinite : names (from :data:`STATE_NAMES`) of the plant states that
    became NaN/Inf in the next step (if any).
    """

    scenario: str
    controller: str
    t: np.ndarray
    Z: np.ndarray
    Omega: np.ndarray
    zeta: np.ndarray
    y_d: np.ndarray
    u: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    v: np.ndarray
    th1_hat: np.ndarray
    th2_hat: np.ndarray
    r: np.ndarray
    theta_norm: np.ndarray
    Theta_hat: np.ndarray | None
    status: str = "completed"
    reason: str = ""
    t_stop: float = 0.0
    x_stop: np.ndarray = field(default_factory=lambda: np.zeros(7))
    nonfinite: tuple[str, ...] = ()
    plant: str = "attitude"
    # the rotor-level vehicle (a scenario with vehicle.airframe); None on the paper's plant
    position: np.ndarray | None = None      #: (n, 3) NED position [m]
    velocity: np.ndarray | None = None      #: (n, 3) NED velocity [m/s]
    rotor_speed: np.ndarray | None = None   #: (n, 3) [rad/s]
    tilt: np.ndarray | None = None          #: (n, 3) tilt angles [rad], 0 where a rotor has no servo
    thrust: np.ndarray | None = None        #: (n, 3) rotor thrusts [N]
    wrench_cmd: np.ndarray | None = None    #: (n, 4) demanded [T; tau] [N, N m]
    wrench: np.ndarray | None = None        #: (n, 4) produced [T; tau] [N, N m]
    alloc_error: np.ndarray | None = None   #: (n, 4) the allocator's achieved - demanded [N, N m]
    saturated: np.ndarray | None = None     #: (n,) 1 where an actuator limit was active
    wind: np.ndarray | None = None          #: (n, 3) the wind at the vehicle, NED [m/s] (a [world] section)
    airspeed: np.ndarray | None = None      #: (n,) |v - wind| [m/s] (a [world] section)
    battery_voltage: np.ndarray | None = None  #: (n,) the pack's voltage [V] (a [world] section)
    battery_current: np.ndarray | None = None  #: (n,) the pack's current [A] (a [world] section)
    battery_soc: np.ndarray | None = None      #: (n,) its state of charge [-] (a [world] section)
    motor_current: np.ndarray | None = None    #: (n, 3) each motor's current [A] (a [world] section)
    battery_on: bool = False                   #: the scenario's world.battery
    # the position flight stack (a [mission] or [position_control] section); None without
    position_sp: np.ndarray | None = None   #: (n, 3) the mission's NED position set-point [m] (NaN: axis free)
    eta_hat: np.ndarray | None = None       #: (n, 3) the detector's estimate of each rotor's effectiveness [-]
    fault_flags: np.ndarray | None = None   #: (n,) faults declared: bits 0-2 rotors, 3-5 servos
    lost: np.ndarray | None = None          #: (n,) axes the allocator reported lost (1 T, 2 roll, 4 pitch, 8 yaw, ...)
    hover_thrust: np.ndarray | None = None  #: (n,) the position loop's hover-thrust estimate [N]
    # the navigation filter (navigation.filter = "eskf"); None without
    nav_position: np.ndarray | None = None  #: (n, 3) the filter's NED position, the stack's nav [m]
    nav_velocity: np.ndarray | None = None  #: (n, 3) its NED velocity [m/s]
    nav_attitude: np.ndarray | None = None  #: (n, 3) the attitude the law read from it [rad]
    nav_std: np.ndarray | None = None       #: (n, 9) its std: attitude [rad], velocity [m/s], position [m]
    nav_bias: np.ndarray | None = None      #: (n, 4) its sensor biases: GNSS position N, E, D and baro [m]
    nav_bias_std: np.ndarray | None = None  #: (n, 4) their std [m]
    nav_gnss_ratio: np.ndarray | None = None  #: (n,) the largest test ratio of its last GNSS fusion [-]
    #: (n, 8) the last innovation y = z - h(x) of each scalar it fuses: GNSS position N, E, D [m],
    #: velocity N, E, D [m/s], baro height [m], magnetometer heading [rad] (held between fusions)
    nav_innov: np.ndarray | None = None
    nav_ratio: np.ndarray | None = None     #: (n, 8) their test ratios y^2 / (gate^2 S) [-] (rejected above 1)
    nav_status: np.ndarray | None = None    #: (n,) its status word (tt_eskf.h: 1 tilt unaligned, 2 GNSS rejected, ...)
    gyro: np.ndarray | None = None               #: (n, 3) the gyro as measured [rad/s] (Omega when perfect)
    attitude_estimate: np.ndarray | None = None  #: (n, 3) the attitude the law received [rad] (Z when perfect)
    #: the command's set-point changes, (times (m,) [s], values (m + 1, 3) [rad]); None for a
    #: trajectory (Scenario.setpoints)
    setpoints: tuple[np.ndarray, np.ndarray] | None = None
    fault_onsets: tuple[float, ...] = ()  #: when faults start or change [s] (Scenario.fault_onsets)

    def __post_init__(self):
        if self.gyro is None:  # perfect sensing: the law read the plant's attitude block
            self.gyro, self.attitude_estimate = self.Omega, self.Z

    @cached_property
    def vehicle_metrics(self) -> VehicleMetrics | None:
        """Saturation, allocation error, altitude lost and crash of a vehicle run (None on the
        paper's plant); over the rows logged, so a diverged run is a crash."""
        if self.plant != "vehicle":
            return None
        return vehicle_metrics(self.Z, self.position, self.alloc_error, self.saturated,
                               completed=self.status == "completed", landed=self.status == "landed", t=self.t,
                               battery_voltage=self.battery_voltage if self.battery_on else None,
                               battery_current=self.battery_current)

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the plant's states (x_stop, nonfinite), from the core's registry."""
        return _core.PLANTS[self.plant][0]

    @cached_property
    def metrics(self) -> Metrics:
        """Indices over the whole run; all NaN for a diverged run (its rows stop early). The
        step-response indices come from y_d + e1 and the set-points, the recovery times from e1
        and the fault onsets (docs/metrics.md)."""
        if self.status != "completed":
            return compute_metrics(self.t[:0], self.e1[:0], self.u[:0])
        return compute_metrics(self.t, self.e1, self.u, y_d=self.y_d, setpoints=self.setpoints,
                               fault_onsets=self.fault_onsets)

    def to_pandas(self):
        """Every logged signal as a pandas DataFrame (``tiltri.export``): one column per component,
        units and run metadata in ``df.attrs``."""
        from .export import to_pandas

        return to_pandas(self)

    def save(self, path, compact: bool = False) -> None:
        """Write every logged signal to ``.parquet``, ``.csv``, ``.mat`` or ``.mcap`` (``tiltri.export``;
        ``compact``: smaller Parquet, see :func:`tiltri.export.save_result`)."""
        from .export import save_result

        save_result(self, path, compact=compact)

    @property
    def diverged_message(self) -> str:
        """Why and when a diverged run stopped, with the plant state then."""
        state = ", ".join(f"{n}={v:.6g}" for n, v in zip(self.state_names, self.x_stop, strict=True))
        if self.nonfinite:
            return (f"{self.reason} ({', '.join(self.nonfinite)} became non-finite) after t = {self.t_stop:.6g} s "
                    f"(last finite state: {state})")
        if self.status in ("landed", "crashed"):
            return f"{self.reason}, at t = {self.t_stop:.6g} s (state at contact: {state})"
        if self.reason.startswith("attitude left its envelope"):
            return f"{self.reason} in the step from t = {self.t_stop:.6g} s (the last state inside it: {state})"
        return f"{self.reason} at t = {self.t_stop:.6g} s (state: {state})"


def _scenario(scenario) -> Scenario:
    """A Scenario, or a path to load one from."""
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, (str, os.PathLike)):
        return load_scenario(scenario)
    raise TypeError(f"scenario must be a tiltri.Scenario (from tiltri.load_scenario) or the path of a scenario "
                    f"file, not {type(scenario).__name__}")


def _resolve(scenario: Scenario, controller: str | Controller | NativeLaw):
    """(factory for _core.run, display name, error box of a Python controller or None)."""
    if isinstance(controller, str):
        if controller in CORE_CONTROLLERS:
            return core_controller(controller, scenario), controller, None
        make, _, box = _resolve(scenario, load_controller(controller, scenario))  # a user law, named by its spec
        return make, controller, box
    if isinstance(controller, NativeLaw):
        return native_controller(controller, scenario), controller.name, None
    if isinstance(controller, Controller) and not isinstance(controller, type):
        make, box = python_controller(controller)
        return make, type(controller).__name__, box
    raise TypeError("controller must be a name, a user-law spec, a tiltri.controllers.NativeLaw or an object with "
                    "init() and step(state, meas, ref, dt)")


def _run(scenario, controller, precision, record_weights=False, fields=None):
    scenario = _scenario(scenario)
    if isinstance(controller, str):
        check_precision(scenario, precision)
    make, name, box = _resolve(scenario, controller)
    arrays, rep = _core.run(scenario, make, precision, record_weights, fields)
    if box is not None and box["error"] is not None:  # a Python law's exception, with where it stopped
        exc = box["error"]
        if isinstance(exc, Exception):
            exc.add_note(f"raised in the step of {name} at t = {rep.t_stop:g} s")
        raise exc
    user_law = not (isinstance(controller, str) and controller in CORE_CONTROLLERS)
    if rep.status == _core.Status.ERR_PARAM and not (user_law and rep.rows > 0):  # rows: the law's own refusal
        raise ScenarioError(scenario.source, "<scenario>", None, "rejected by the core's plant or loop check"
                            + (f" (or {name} returned TT_ERR_PARAM at its first sample)" if user_law else ""))
    status, reason = _outcome(scenario, name, precision, rep)
    return scenario, name, arrays, rep, status, reason


def _outcome(scenario: Scenario, name: str, precision: str, rep) -> tuple[str, str]:
    """("completed", "diverged", "landed" or "crashed", why) of a run that ended with report rep
    (not refused)."""
    if rep.status in _core.GROUNDED:  # the ground ended the run: its speed and tilt at contact
        names = _core.PLANTS[scenario.plant][0]
        x = dict(zip(names, rep.x_stop))
        speed = math.sqrt(sum(x[k] ** 2 for k in ("v_north", "v_east", "v_down")))
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, math.cos(x["phi"]) * math.cos(x["theta"])))))
        w = scenario.world
        reason = (f"{_core.STATUS[rep.status]} at {speed:.3g} m/s and {tilt:.3g} deg of tilt (a landing: at most "
                  f"{w.landing_speed_m_s:g} m/s and {w.landing_tilt_deg:g} deg)")
        return _core.GROUNDED[rep.status], reason
    if rep.status not in _core.DIVERGED and rep.status != _core.Status.OK:
        raise RuntimeError(f"simulation stopped at t = {rep.t_stop:g} s: {name} returned "
                           f"{_core.STATUS.get(rep.status, f'status {rep.status}')}")
    status = "completed" if rep.status == _core.Status.OK else "diverged"
    reason = "" if status == "completed" else _core.STATUS[rep.status]
    if rep.status == _core.Status.ERR_ENVELOPE:
        reason += f" (|pitch| reached simulation.max_pitch_deg = {scenario.simulation.max_pitch_deg:g} deg)"
    if rep.status == _core.Status.ERR_INPUT_NONFINITE:
        reason += f" (the plant state left the range of {name}'s {precision} arithmetic)"
    return status, reason


def simulate(scenario: Scenario | str | os.PathLike, controller: str | Controller = "rastc", *, precision: str = "float64",
             record_weights: bool = False) -> Result:
    """Run the digital closed loop of a scenario.

    Parameters
    ----------
    scenario : Scenario or path
        From :func:`tiltri.load_scenario`, or the path of a scenario file (loaded here).
    controller : str, Controller or NativeLaw
        A law of the C core by name (:data:`tiltri.CORE_CONTROLLERS`: ``"rastc"``,
        ``"rastc_nocuc"``, ``"smc"``, ...); a user law's spec (``"module:attribute"``,
        ``"path/to/file.py:attribute"``, ``"path/to/law.so:symbol"``: see
        :func:`tiltri.controllers.load_controller`; the result is named by the spec); an object
        following the :class:`~tiltri.controllers.Controller` protocol (runs in the same C loop,
        slower); or a :class:`~tiltri.controllers.NativeLaw` (native speed, float64 only).
    precision : str
        ``"float64"`` or ``"float32"``: the arithmetic of the C laws (the plant is always double).
    record_weights : bool
        Also log every NN weight at every sample (``Result.Theta_hat``); off by default because
        it is the largest output (nodes x 3 columns) and few analyses need more than its norm.

    Returns
    -------
    Result
        ``status`` is ``"diverged"`` when a state became non-finite; the rows stop there.

    Raises
    ------
    ScenarioError
        A scenario file that cannot be used, or a setting the chosen precision or the core's
        parameter check refuses (names the field); a :class:`~tiltri.controllers.ControllerError`
        for a controller spec that does not resolve.
    TypeError
        ``scenario`` is neither a Scenario nor a path.
    Exception
        Whatever a Python controller raised, unchanged.
    """
    scenario, name, arrays, rep, status, reason = _run(scenario, controller, precision, record_weights)
    weights = arrays.pop("weights", None)
    theta = None if weights is None else weights.reshape(len(weights), -1, 3)
    names = _core.PLANTS[scenario.plant][0]
    bad = tuple(n for q, n in enumerate(names) if rep.nonfinite >> q & 1)
    return Result(scenario=scenario.name, controller=name, Theta_hat=theta, status=status, reason=reason,
                  t_stop=rep.t_stop, x_stop=np.array(rep.x_stop[:len(names)]), nonfinite=bad, plant=scenario.plant,
                  setpoints=scenario.setpoints, fault_onsets=scenario.fault_onsets,
                  battery_on=bool(scenario.world is not None and scenario.world.battery), **arrays)


def run_metrics(scenario: Scenario | str | os.PathLike, controller: str | Controller = "rastc", *,
                precision: str = "float64") -> tuple[Metrics, str, float, str]:
    """Metrics of one run without keeping its time series (the core logs only t, e1, u, y_d).

    Returns
    -------
    metrics : Metrics
        All NaN for a run that diverged.
    status : str
        ``"completed"`` or ``"diverged"``.
    t_stop : float
        When the run ended [s].
    reason : str
        Why a diverged run stopped ("" otherwise).
    """
    scenario, _, arrays, rep, status, reason = _run(scenario, controller, precision, fields=("t", "e1", "u", "y_d"))
    if status != "completed":
        arrays = {k: v[:0] for k, v in arrays.items()}  # no indices for a run that stopped early
    return (compute_metrics(arrays["t"], arrays["e1"], arrays["u"], y_d=arrays["y_d"], setpoints=scenario.setpoints,
                            fault_onsets=scenario.fault_onsets), status, rep.t_stop, reason)


def _batch_grid(s: Scenario) -> tuple:
    """What the worlds of one batch share: the time grid and the shape of RASTC's network."""
    sim = s.simulation
    return sim.plant_step_s, sim.substeps, sim.n_samples, len(s.control.rbf.centers)


def batchable(s: Scenario) -> bool:
    """A scenario a batch engine takes: the torque-level plant (tt_batch.h) and the rotor-level
    vehicle (tt_batch_vehicle.h), each with any sensing, the vehicle under any flight software."""
    return s.plant in ("attitude", "vehicle")


def run_metrics_many(scenarios, controller: str | Controller | NativeLaw = "rastc", *,
                     precision: str = "float64") -> list[tuple[Metrics, str, float, str]]:
    """:func:`run_metrics` of each scenario: those a batch engine takes (:func:`batchable`, under a
    law of the core or a native law) in one :func:`run_metrics_batch` call per plant and time grid,
    the others (a law in Python) one by one. Results in
    the scenarios' order, each as :func:`run_metrics_batch` says it equals run_metrics'."""
    scenarios = [_scenario(s) for s in scenarios]
    c_law = isinstance(controller, NativeLaw) or (isinstance(controller, str) and controller in CORE_CONTROLLERS)
    out: list = [None] * len(scenarios)
    groups: dict[tuple, list[int]] = {}
    for i, s in enumerate(scenarios):
        if c_law and batchable(s):
            groups.setdefault((s.plant, *_batch_grid(s)), []).append(i)
        else:
            out[i] = run_metrics(s, controller, precision=precision)
    for members in groups.values():
        runs = run_metrics_batch([scenarios[i] for i in members], controller, precision=precision)
        for i, run in zip(members, runs, strict=True):
            out[i] = run
    return out


def _batch_windows(s: Scenario):
    """The response windows of scenario s for the batch engine, as compute_metrics forms them."""
    sim = s.simulation
    t_last = float(sim.n_samples * sim.substeps) * sim.plant_step_s  # the last row's t, as the core forms it
    return (response_windows(s.setpoints, s.fault_onsets, 0.0, t_last), SETTLING_BAND, RECOVERY_BAND_DEG,
            RECOVERY_ENVELOPE_S)


def run_metrics_batch(scenarios, controller: str | NativeLaw = "rastc", *,
                      precision: str = "float64") -> list[tuple[Metrics, str, float, str]]:
    """:func:`run_metrics` of many runs in one call of the core's batch engine (docs/batch.md): the
    scenarios (or paths) on one plant and one time grid, under ``controller`` (a law of the core by
    name, or a :class:`~tiltri.controllers.NativeLaw`), side by side in SIMD lanes. On the paper's
    torque-level plant (tt_batch.h) each with its own sensing stage or perfect sensing, rastc,
    rastc_nocuc and smc in vector passes and any other law stepped lane by lane; on the rotor-level
    vehicle (tt_batch_vehicle.h), in attitude flight or the position flight stack, on the true state
    or the navigation filter, with perfect sensing or its own sensing stage, the plant's RK4 across
    the lanes, the flight software world by world.

    Per scenario, (metrics, status, t_stop, reason) as :func:`run_metrics` returns them: status,
    t_stop, reason and the step-response and recovery indices exactly; the trapezoid indices
    (``ise_rad2s``, ``iae``, ``itae``, ``energy``, ``chattering``, per-axis ISE) to rounding, under
    1e-12 relative (the engine sums in time order, numpy pairwise)."""
    scenarios = [_scenario(s) for s in scenarios]
    make, name = None, controller
    if isinstance(controller, str) and controller not in CORE_CONTROLLERS:
        controller = load_controller(controller, scenarios[0]) if scenarios else controller
    if isinstance(controller, NativeLaw):
        law, name = controller, controller.name

        def make(core, s):
            return native_controller(law, s)(core)
    elif not (isinstance(controller, str) and controller in CORE_CONTROLLERS):
        raise ValueError(f"the batch engine runs the core's laws ({', '.join(CORE_CONTROLLERS)}) and native "
                         f"laws, not {name!r}")
    for s in scenarios:
        if isinstance(controller, str):
            check_precision(s, precision)
    deg2 = (180.0 / math.pi) ** 2
    out = []
    plants = {s.plant for s in scenarios}
    if len(plants) > 1:
        raise ValueError(f"a batch runs one plant, not {sorted(plants)}: use run_metrics_many")
    engine = _core.run_vehicle_batch if plants == {"vehicle"} else _core.run_batch
    specs = [_batch_windows(s) for s in scenarios]  # formed once: the engine follows them, the indices read them
    by_id = {id(s): spec for s, spec in zip(scenarios, specs)}
    runs = engine(scenarios, controller if make is None else name, precision, windows=lambda s: by_id[id(s)],
                  make=make)
    for s, spec, (r, wres) in zip(scenarios, specs, runs, strict=True):
        if r.status == _core.Status.ERR_PARAM:
            raise ScenarioError(s.source, "<scenario>", None, "rejected by the core's plant or loop check")
        status, reason = _outcome(s, name, precision, _core.report_of(r))
        if status != "completed":
            m = compute_metrics(np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)))
        else:
            windows = spec[0]
            values = [(None if v.n == 0 else (100.0 * max(0.0, v.peak) / abs(w.b - w.a), v.value))
                      if w.kind == "step" else v.value for w, v in zip(windows, wres, strict=True)]
            m = Metrics(ise_rad2s=r.ise, ise_deg2s=r.ise * deg2, iae=r.iae, itae=r.itae, energy=r.energy,
                        chattering=r.chattering, ise_roll_deg2s=r.ise_axis[0] * deg2,
                        ise_pitch_deg2s=r.ise_axis[1] * deg2, ise_yaw_deg2s=r.ise_axis[2] * deg2,
                        **response_indices(windows, values, s.setpoints is not None))
        out.append((m, status, r.t_stop, reason))
    return out

"""The checks of a scenario that span its sections: sizes, timing, command, vehicle, precision."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _core
from ..errors import ScenarioError, _warn
from ._model import Scenario


@dataclass(frozen=True)
class RunLimits:
    """The largest run a scenario may ask for, so that a typo in a duration or a step size is an
    error at load, not an allocation of petabytes or a run of days.

    Each limit is raised by the environment variable of the same name (a positive integer).
    """

    log_rows: int = 50_000_000          #: TILTRI_MAX_LOG_ROWS: controller samples logged, t = 0 included
    log_bytes: int = 8 * 2**30          #: TILTRI_MAX_LOG_BYTES: the full log (every signal and NN weight)
    plant_steps: int = 2_000_000_000    #: TILTRI_MAX_PLANT_STEPS: RK4 steps of one run

    ENV = {"log_rows": "TILTRI_MAX_LOG_ROWS", "log_bytes": "TILTRI_MAX_LOG_BYTES",
           "plant_steps": "TILTRI_MAX_PLANT_STEPS"}


def run_limits() -> RunLimits:
    """The limits in force: the defaults of :class:`RunLimits`, or the environment's values."""
    values = {}
    for key, var in RunLimits.ENV.items():
        text = os.environ.get(var)
        if text is None:
            continue
        try:
            values[key] = int(text)
        except ValueError:
            values[key] = 0
        if values[key] < 1:
            raise ScenarioError("environment", var, text, "must be a positive integer")
    return RunLimits(**values)


_INT_MAX = 2**31 - 1  # substeps is a C int


def _size_checks(s: Scenario, source: str) -> None:
    sim, lim = s.simulation, run_limits()
    if sim.substeps > _INT_MAX:
        raise ScenarioError(source, "simulation.plant_step_s", sim.plant_step_s,
                            f"gives {sim.substeps:.4g} plant steps per controller period of "
                            f"{sim.controller_period_s:g} s; at most {_INT_MAX}")
    rows = sim.n_samples + 1
    n_bytes = rows * _core.log_columns(3 * len(s.control.rbf.centers)) * _core.LOG_ITEM_BYTES
    if rows > lim.log_rows or n_bytes > lim.log_bytes:
        raise ScenarioError(source, "simulation.duration_s", sim.duration_s,
                            f"with simulation.controller_period_s = {sim.controller_period_s:g} s the log would "
                            f"have {rows:,} rows and {n_bytes / 2**30:.4g} GiB; the limits are "
                            f"{lim.log_rows:,} rows and {lim.log_bytes / 2**30:.4g} GiB (raise them with "
                            f"{RunLimits.ENV['log_rows']} and {RunLimits.ENV['log_bytes']})")
    steps = sim.n_samples * sim.substeps
    if steps > lim.plant_steps:
        raise ScenarioError(source, "simulation.plant_step_s", sim.plant_step_s,
                            f"with simulation.duration_s = {sim.duration_s:g} s the run takes {steps:,} RK4 "
                            f"steps; the limit is {lim.plant_steps:,} (raise it with "
                            f"{RunLimits.ENV['plant_steps']})")


def _cross_checks(s: Scenario, source: str) -> None:
    sim = s.simulation
    ratio = sim.controller_period_s / sim.plant_step_s
    if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
        raise ScenarioError(source, "simulation.controller_period_s", sim.controller_period_s,
                            f"must be a whole number (>= 1) of plant steps of {sim.plant_step_s:g} s")
    samples = sim.duration_s / sim.controller_period_s
    if abs(samples - round(samples)) > 1e-9 * samples or round(samples) < 1:
        raise ScenarioError(source, "simulation.duration_s", sim.duration_s,
                            f"must be a whole number (>= 1) of controller periods of {sim.controller_period_s:g} s")
    _size_checks(s, source)
    n_fault_times = len({ev.time_s for ev in s.actuator_fault.events})
    cap = _core.LIMITS["TT_FAULT_MAX_EVENTS"]
    if n_fault_times > cap.value:
        raise ScenarioError(source, "actuator_fault.events", f"<{len(s.actuator_fault.events)} events>",
                            f"have {n_fault_times} distinct onset times; the core holds at most {cap.value} "
                            f"({cap.what}: {cap.name}, docs/scenarios.md)")
    _command_checks(s, source)
    # accepted, but probably not meant: a warning on stderr, not an error
    gamma0 = s.control.dynamic_signal.decay_1_s
    if not gamma0 < 1.0:
        _warn(source, "control.dynamic_signal.decay_1_s", gamma0,
              "outside the range (0, 1) the paper states for the decay rate gamma0 of the dynamic signal (16)")
    for k, ev in enumerate(s.actuator_fault.events):
        if ev.time_s >= sim.duration_s:
            _warn(source, f"actuator_fault.events[{k}].time_s", ev.time_s,
                  f"at or after the end of the run ({sim.duration_s:g} s): the fault never acts")


def _command_checks(s: Scenario, source: str) -> None:
    c = s.command
    times = c.step_times_s
    if c.csv is not None:
        if times or c.values_deg:
            raise ScenarioError(source, "command.csv", c.csv, "a trajectory file replaces the set-points: "
                                "give either command.csv or command.step_times_s and command.values_deg")
        if c.transition != "step" or c.transition_s is not None:
            raise ScenarioError(source, "command.transition", c.transition, "transitions join set-points; "
                                "a command.csv trajectory is already smooth (leave transition and transition_s out)")
        return
    if not c.values_deg:
        raise ScenarioError(source, "command.values_deg", None,
                            "required: at least one row, the attitude before the first step (or give a trajectory "
                            "file, command.csv)")
    if c.transition == "min_jerk" and c.transition_s is None:
        raise ScenarioError(source, "command.transition_s", None,
                            "required with transition = \"min_jerk\": the duration of each transition [s]")
    if c.transition == "step" and c.transition_s is not None:
        raise ScenarioError(source, "command.transition_s", c.transition_s,
                            "only with transition = \"min_jerk\" (raw steps take no time)")
    if len(s.command.values_deg) != len(times) + 1:
        raise ScenarioError(source, "command.values_deg", None,
                            f"expected {len(times) + 1} rows (one more than the {len(times)} entries of "
                            f"command.step_times_s), got {len(s.command.values_deg)}")
    for i in range(1, len(times)):
        if not times[i] > times[i - 1]:
            raise ScenarioError(source, f"command.step_times_s[{i}]", times[i], "must be strictly increasing")
    T = s.transition_time
    for i in range(1, len(times)):
        if not times[i] >= times[i - 1] + T:  # the same test as tt_command_check
            raise ScenarioError(source, "command.transition_s", T,
                                f"must not exceed the {times[i] - times[i - 1]:g} s between command.step_times_s"
                                f"[{i - 1}] and [{i}]: a transition ends before the next one starts")


def check_precision(s: Scenario, precision: str) -> None:
    """Refuse a scenario whose controller settings do not fit the laws' arithmetic.

    Every number the C laws receive (the ``control`` section and the model inertia) must be
    representable in ``precision``: for ``"float32"`` a finite value beyond 3.4e38 would become
    infinite and one below 1.2e-38 (other than 0) would lose its precision or become 0.
    Raises :class:`ScenarioError` naming the field; a no-op for ``"float64"``.
    """
    if precision == "float64":
        return
    if precision != "float32":
        raise ValueError(f"precision must be 'float64' or 'float32', not {precision!r}")
    info = np.finfo(np.float32)
    fields = {"control": s.control.model_dump()}
    if s.control.model_inertia_kg_m2 is None:
        fields["vehicle.inertia_kg_m2"] = s.vehicle.inertia_kg_m2

    def walk(path: str, v: Any) -> None:
        if isinstance(v, dict):
            for k, x in v.items():
                walk(f"{path}.{k}", x)
        elif isinstance(v, (list, tuple)):
            for i, x in enumerate(v):
                walk(f"{path}[{i}]", x)
        elif isinstance(v, float) and v != 0.0 and not (float(info.tiny) <= abs(v) <= float(info.max)):
            raise ScenarioError(s.source, path, v, f"is outside the float32 range of the laws (--precision float32): "
                                f"|x| must be 0 or in [{float(info.tiny):.7g}, {float(info.max):.7g}]")

    for path, v in fields.items():
        walk(path, v)


def _vehicle_checks(s: Scenario, source: str) -> None:
    if s.vehicle.airframe is None:
        if s.vehicle.faults:
            raise ScenarioError(source, "vehicle.faults", None, "rotor and servo faults need a rotor-level vehicle "
                                "(vehicle.airframe); the paper's plant takes actuator_fault")
        if s.world is not None:
            raise ScenarioError(source, "world", None, "the air and the rotors' inertia act on the rotor-level "
                                "vehicle (vehicle.airframe); the paper's plant has neither")
        for name in ("mission", "position_control"):
            if getattr(s, name) is not None:
                raise ScenarioError(source, name, None, "the position flight stack flies the rotor-level vehicle "
                                    "(vehicle.airframe); the paper's plant has attitude only")
        if s.navigation is not None:
            raise ScenarioError(source, "navigation", None, "the navigation filter flies the rotor-level vehicle "
                                "(vehicle.airframe): its GNSS and barometer see a position the paper's plant has not")
        return
    if s.flight_stack:
        _flight_checks(s, source)
    if s.nav_filter:
        _navigation_checks(s, source)
    w = s.world
    if w is not None and not w.drag and (any(w.wind.mean_ned_m_s) or w.wind.turbulence_w20_m_s > 0 or w.wind.gusts):
        _warn(source, "world.wind", None, "the wind acts through the drag, and world.drag is off: it has no effect")
    rotors = s.vehicle.airframe.rotors
    for k, f in enumerate(s.vehicle.faults):
        index = f.rotor if f.rotor is not None else f.servo
        kind = "rotor" if f.rotor is not None else "servo"
        if index >= len(rotors):
            raise ScenarioError(source, f"vehicle.faults[{k}].{kind}", index,
                                f"the airframe has rotors 0 to {len(rotors) - 1}")
        if kind == "servo" and not any(rotors[index].hinge):
            raise ScenarioError(source, f"vehicle.faults[{k}].servo", index, "that rotor has no tilt servo")
        if f.time_s >= s.simulation.duration_s:
            _warn(source, f"vehicle.faults[{k}].time_s", f.time_s,
                  f"at or after the end of the run ({s.simulation.duration_s:g} s): the fault never acts")
    cap = _core.LIMITS["TT_VEHICLE_MAX_FAULTS"]
    n_times = len({f.time_s for f in s.vehicle.faults})
    if n_times > cap.value:
        raise ScenarioError(source, "vehicle.faults", f"<{len(s.vehicle.faults)} faults>",
                            f"have {n_times} distinct onset times; the core holds at most {cap.value} "
                            f"({cap.what}: {cap.name}, docs/scenarios.md)")
    f = s.actuator_fault
    if f.effectiveness != (1.0, 1.0, 1.0) or f.bias_torque_n_m != (0.0, 0.0, 0.0) or f.events:
        raise ScenarioError(source, "actuator_fault", None,
                            "the torque-level faults K_u and tau_f belong to the paper's plant; on a rotor-level "
                            "vehicle (vehicle.airframe) faults act on rotors and servos")
    _core.load().setup_actuation(s, source)  # the flight software's check of the airframe, at load


def _navigation_checks(s: Scenario, source: str) -> None:
    """navigation.filter = "eskf": the rotor-level vehicle flies on it (the law's attitude and rate, and
    the position flight stack's position and velocity when one runs), and it reads the IMU of [sensors]."""
    if s.sensors is None:
        raise ScenarioError(source, "navigation.filter", s.navigation.filter,
                            "the navigation filter reads the IMU: it needs a [sensors] section")


def _flight_checks(s: Scenario, source: str) -> None:
    """The flight stack's settings that need the airframe or the run: a leg after the end, a horizontal-force
    mode on an airframe that cannot make one."""
    for k, leg in enumerate(s.mission.legs if s.mission is not None else ()):
        if leg.start_s >= s.simulation.duration_s:
            _warn(source, f"mission.legs[{k}].start_s", leg.start_s,
                  f"at or after the end of the run ({s.simulation.duration_s:g} s): the leg never starts")
    pc = s.position_control
    if pc is not None and pc.horizontal == "tilt_rotors" and not _core.load().force_axes(s):
        raise ScenarioError(source, "position_control.horizontal", pc.horizontal,
                            f"the airframe {s.vehicle.airframe.name or ''!s} cannot make a horizontal body force with "
                            "its rotor tilts independently of its torques; use \"tilt_body\"")

"""Scenario files: one TOML loader that turns a file into frozen, validated objects.

Angles in a file may be given in degrees where the key says so (``_deg``,
``_deg_s``); everything the simulation sees is SI (rad, rad/s, N m, s).
Unknown keys, wrong types and out-of-range values are errors that name the
file, the field, the value and the allowed range (:class:`ScenarioError`).

The layout is documented field by field in ``scenarios/paper.toml`` and in
``docs/model.md``.
"""

from __future__ import annotations

import hashlib
import keyword
import math
import os
import tomllib
import warnings
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Iterator, Literal

import numpy as np
from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, PrivateAttr, ValidationError,
                      create_model, model_validator)

from . import _core

__all__ = ["Scenario", "ScenarioError", "ScenarioWarning", "RunLimits", "run_limits", "check_precision",
           "load_scenario", "parse_scenario", "recording_reads"]


def _show(value: Any) -> str:
    """A value for a message: in full when short, summarised when long (never a 29 kB array)."""
    if isinstance(value, (list, tuple)) and len(value) > 6:
        return f"<{len(value)} entries: {value[0]!r}, {value[1]!r}, ..., {value[-1]!r}>"
    text = repr(value)
    return text if len(text) <= 120 else text[:100] + f"... ({len(text)} characters)"


class ScenarioError(ValueError):
    """A scenario (or campaign) file that cannot be used.

    Attributes
    ----------
    source : str
        The file, or ``"<string>"``.
    field : str
        Dotted path of the offending entry, e.g. ``actuator_fault.effectiveness[0]``.
    value : Any
        The value found there (``None`` when the key is missing).
    allowed : str
        What would have been accepted.
    """

    def __init__(self, source: str, field: str, value: Any, allowed: str):
        self.source, self.field, self.value, self.allowed = source, field, value, allowed
        shown = "" if value is None else f" = {_show(value)}"
        super().__init__(f"{source}: {field}{shown}: {allowed}")

    def __reduce__(self):  # travels whole between processes (a campaign's workers and its driver)
        return type(self), (self.source, self.field, self.value, self.allowed)


class ScenarioWarning(UserWarning):
    """A setting that is accepted but probably not meant (outside the paper's stated range, or
    without effect); same attributes as :class:`ScenarioError`."""

    def __init__(self, source: str, field: str, value: Any, note: str):
        self.source, self.field, self.value, self.note = source, field, value, note
        super().__init__(f"{source}: {field} = {_show(value)}: {note}")


def _warn(source: str, field: str, value: Any, note: str) -> None:
    warnings.warn(ScenarioWarning(source, field, value, note), stacklevel=4)


def _capacity(limit: str, noun: str):
    """A length check against one of the core's capacity limits, with the limit in the message."""
    cap = _core.LIMITS[limit]

    def check(v: tuple) -> tuple:
        if len(v) > cap.value:
            raise ValueError(f"has {len(v)} {noun}; the core holds at most {cap.value} ({cap.what}: {cap.name}, "
                             "docs/scenarios.md)")
        return v

    return AfterValidator(check)


class _Interval:
    """A real interval such as (0, 1]; used as a field constraint with its own message."""

    def __init__(self, lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False, hi_open: bool = False):
        self.lo, self.hi, self.lo_open, self.hi_open = lo, hi, lo_open, hi_open

    def __str__(self) -> str:
        lo = "-inf" if self.lo == -math.inf else f"{self.lo:g}"
        hi = "inf" if self.hi == math.inf else f"{self.hi:g}"
        return f"{'(' if self.lo_open or self.lo == -math.inf else '['}{lo}, {hi}{')' if self.hi_open or self.hi == math.inf else ']'}"

    def __call__(self, x: float) -> float:
        ok = math.isfinite(x)
        ok = ok and (x > self.lo if self.lo_open else x >= self.lo)
        ok = ok and (x < self.hi if self.hi_open else x <= self.hi)
        if not ok:
            raise ValueError(f"must be a finite number in {self}")
        return float(x)


def _real(lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False, hi_open: bool = False):
    return Annotated[float, AfterValidator(_Interval(lo, hi, lo_open, hi_open))]


def _as_tuple(v: Any) -> Any:
    return tuple(v) if isinstance(v, list) else v


Real = _real()
Positive = _real(0.0, lo_open=True)
NonNegative = _real(0.0)
Effectiveness = _real(0.0, 1.0, lo_open=True)


def _vec3(item: Any) -> Any:
    return Annotated[tuple[item, item, item], BeforeValidator(_as_tuple)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


def _attitude_deg(v: tuple[float, float, float]) -> tuple[float, float, float]:
    if not abs(v[1]) < 90.0:  # R(Z) of (2) is singular at |theta| = 90 deg
        raise ValueError("pitch (element [1]) must be in (-90, 90) deg")
    return v


Attitude = Annotated[_vec3(Real), AfterValidator(_attitude_deg)]


class Simulation(_Model):
    duration_s: Positive
    plant_step_s: Positive = 1e-3
    controller_period_s: Positive = 1e-3
    computation_delay: bool = False  #: the torque computed at a sample acts from the next one

    @property
    def substeps(self) -> int:
        return int(round(self.controller_period_s / self.plant_step_s))

    @property
    def n_samples(self) -> int:
        return int(round(self.duration_s / self.controller_period_s))


def _unit(v: tuple[float, float, float]) -> tuple[float, float, float]:
    n = math.sqrt(sum(x * x for x in v))
    if not n > 0:
        raise ValueError("must be a non-zero direction")
    return tuple(x / n for x in v)


def _direction_or_zero(v: tuple[float, float, float]) -> tuple[float, float, float]:
    return v if not any(v) else _unit(v)


class Rotor(_Model):
    """One rotor of an airframe: where it is, which way it pushes, its spin and its tilt servo."""

    position_m: _vec3(Real)                      #: hub position about the CG, body FRD [m]
    axis: Annotated[_vec3(Real), AfterValidator(_unit)] = (0.0, 0.0, -1.0)  #: thrust direction at tilt 0
    spin: Literal[1, -1]                         #: +1: turns positively about its axis
    hinge: Annotated[_vec3(Real), AfterValidator(_direction_or_zero)] = (0.0, 0.0, 0.0)  #: servo hinge; 0: none
    tilt_min_deg: Real = 0.0
    tilt_max_deg: Real = 0.0

    @model_validator(mode="after")
    def _consistent(self):
        if any(self.hinge) and abs(sum(a * b for a, b in zip(self.hinge, self.axis, strict=True))) > 1e-9:
            raise ValueError("hinge must be perpendicular to axis")
        if not self.tilt_min_deg <= self.tilt_max_deg:
            raise ValueError("tilt_min_deg must not exceed tilt_max_deg")
        return self


class Airframe(_Model):
    """A rotor-level airframe (presets in scenarios/airframes/, any value overridable)."""

    preset: str = ""
    name: str = ""
    description: str = ""
    k_f_n_s2: Positive                     #: thrust coefficient, T = k_f w |w|
    k_m_n_m_s2: NonNegative                #: reaction torque coefficient
    rotor_speed_min_rad_s: NonNegative
    rotor_speed_max_rad_s: Positive
    motor_time_constant_up_s: Positive
    motor_time_constant_down_s: Positive
    servo_time_constant_s: Positive
    servo_rate_limit_deg_s: Positive
    rotors: Annotated[tuple[Rotor, ...], BeforeValidator(_as_tuple), Field(min_length=1, max_length=3)]

    @model_validator(mode="after")
    def _speeds(self):
        if not self.rotor_speed_min_rad_s < self.rotor_speed_max_rad_s:
            raise ValueError("rotor_speed_min_rad_s must be below rotor_speed_max_rad_s")
        return self


class VehicleFault(_Model):
    """From ``time_s`` on: a rotor loses effectiveness, or a tilt servo sticks, drifts or slows.

    A rotor fault sets ``effectiveness`` (eta in [0, 1] on thrust and reaction torque; 0: lost).
    A servo fault sets exactly one of ``stuck = true`` (at its angle at onset), ``stuck_at_deg``,
    ``bias_deg`` (it tracks the command plus the bias) or ``rate_deg_s`` (a lower rate limit).
    """

    time_s: NonNegative
    rotor: Annotated[int, Field(ge=0)] | None = None
    servo: Annotated[int, Field(ge=0)] | None = None
    effectiveness: _real(0.0, 1.0) | None = None
    stuck: bool = False
    stuck_at_deg: Real | None = None
    bias_deg: Real | None = None
    rate_deg_s: Positive | None = None

    @model_validator(mode="after")
    def _one_kind(self):
        servo_kinds = [self.stuck, self.stuck_at_deg is not None, self.bias_deg is not None,
                       self.rate_deg_s is not None]
        if (self.rotor is None) == (self.servo is None):
            raise ValueError("a vehicle fault names either a rotor or a servo (by index)")
        if self.rotor is not None and (self.effectiveness is None or any(servo_kinds)):
            raise ValueError("a rotor fault sets effectiveness (and nothing else)")
        if self.servo is not None and (self.effectiveness is not None or sum(servo_kinds) != 1):
            raise ValueError("a servo fault sets exactly one of stuck, stuck_at_deg, bias_deg, rate_deg_s")
        return self

    @property
    def servo_mode(self) -> tuple[int, float]:
        """(tt_servo_fault code, value in SI) of a servo fault."""
        if self.stuck:
            return 1, 0.0
        if self.stuck_at_deg is not None:
            return 2, math.radians(self.stuck_at_deg)
        if self.bias_deg is not None:
            return 3, math.radians(self.bias_deg)
        return 4, math.radians(self.rate_deg_s)


_DELAY = Annotated[int, Field(ge=0, le=_core.LIMITS["TT_SENSOR_MAX_DELAY"].value)]
_PERIOD = Annotated[int, Field(ge=1, le=1000)]


class GyroSensor(_Model):
    """The gyro: y = (1 + scale_error) Omega + b + N sqrt(f_s) n, b walking by K sqrt(T_s) w."""

    noise_density_deg_s_sqrthz: NonNegative = 0.0   #: N, as datasheets give it
    bias_deg_s: _vec3(Real) = (0.0, 0.0, 0.0)       #: constant bias b_0
    bias_walk_deg_s2_sqrthz: NonNegative = 0.0      #: K of the bias random walk
    scale_error: _vec3(_real(-1.0, lo_open=True)) = (0.0, 0.0, 0.0)
    period_samples: _PERIOD = 1                     #: sample period, in controller samples
    delay_samples: _DELAY = 0                       #: transport delay, in controller samples


class AccelSensor(_Model):
    """The accelerometer (specific force, body FRD), the same model in m/s^2."""

    noise_density_m_s2_sqrthz: NonNegative = 0.0
    bias_m_s2: _vec3(Real) = (0.0, 0.0, 0.0)
    bias_walk_m_s3_sqrthz: NonNegative = 0.0
    scale_error: _vec3(_real(-1.0, lo_open=True)) = (0.0, 0.0, 0.0)
    period_samples: _PERIOD = 1
    delay_samples: _DELAY = 0


class HeadingSensor(_Model):
    """The heading (yaw) sensor, the same model in degrees, without scale."""

    noise_density_deg_sqrthz: NonNegative = 0.0
    bias_deg: Real = 0.0
    bias_walk_deg_s_sqrthz: NonNegative = 0.0
    period_samples: _PERIOD = 1
    delay_samples: _DELAY = 0


class Sensors(_Model):
    """What the laws measure (docs/sensing.md). Absent: perfect sensing."""

    preset: str = ""              #: an IMU class of scenarios/sensors/ (its gyro and accel noise)
    name: str = ""
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 0
    gyro: GyroSensor = GyroSensor()
    accel: AccelSensor = AccelSensor()
    heading: HeadingSensor = HeadingSensor()
    gyro_cutoff_hz: NonNegative = 0.0  #: second-order Butterworth low-pass of the gyro; 0: none


def _key_scale(m: _core.Member) -> float:
    """The factor from a key's unit to its member's: pi/180 for a key in degrees of a member in
    radians (``phase_deg`` of ``dist_phase`` [rad]), else 1."""
    last = m.key.rsplit(".", 1)[-1]
    return math.pi / 180.0 if "_deg" in last and m.unit.startswith("rad") else 1.0


def _table_field(m: _core.Member) -> tuple[Any, Any]:
    """(annotation, default) of a scenario key from its member's table row: the range, the count
    and the default are the core's (tt_params.h), in the key's unit; no default: required."""
    k = _key_scale(m)
    item = _real(m.lo / k, m.hi / k, m.ends in (_core.LO_OPEN, _core.OPEN), m.ends in (_core.HI_OPEN, _core.OPEN))
    if m.type == "int":  # a count or a switch: an integer in the range
        item = Annotated[int, Field(ge=int(m.lo) if math.isfinite(m.lo) else None,
                                    le=int(m.hi) if math.isfinite(m.hi) else None)]
    required = any(math.isnan(x) for x in m.default)
    if not m.dims:
        return item, (... if required else int(m.default[0]) if m.type == "int" else float(m.default[0]) / k)
    if m.dims != (3,):
        raise ImportError(f"a scenario key is a number or 3 of them, not {m.dims} ({m.key})")
    d = m.default * 3 if len(m.default) == 1 else m.default
    return _vec3(item), (... if required else tuple(float(x) / k for x in d))


def table_fields(section: str) -> dict[str, tuple[Any, Any]]:
    """The keys of a scenario section that the core's tables set (``"disturbance"``: every
    parameter keyed ``disturbance.KEY``), in table order, as create_model fields."""
    fields: dict[str, tuple[Any, Any]] = {}
    for t in _core.TABLES.values():
        for m in t.members:
            if m.param and m.key.rsplit(".", 1)[0] == section and m.key.rsplit(".", 1)[1] not in fields:
                fields[m.key.rsplit(".", 1)[1]] = _table_field(m)
    return fields


def table_model(name: str, section: str, doc: str, base: type[BaseModel] | None = None,
                **extra: Any) -> type[BaseModel]:
    """A section of the scenario built from the core's tables: its keys (table_fields), then the
    ``extra`` fields a table does not hold; ``base`` adds validators and properties."""
    model = create_model(name, __base__=base or _Model, __module__=__name__, __doc__=doc,
                         **table_fields(section), **extra)
    return model


class _EstimatorChecks(_Model):
    @model_validator(mode="after")
    def _gains(self):
        if self.k_i_1_s2 > 0 and not self.k_p_1_s > 0:
            raise ValueError("k_p_1_s must be positive when k_i_1_s2 is")
        return self


#: [estimator]: the Mahony explicit complementary filter on gyro, accelerometer and heading (tt_mahony.h)
Estimator = table_model("Estimator", "estimator", "The Mahony explicit complementary filter (tt_mahony_params).",
                        _EstimatorChecks)


class Actuators(_Model):
    ideal: bool = False  #: motors and servos follow their commands exactly, without limits


#: [vehicle.altitude]: the thrust command T = m (g + kp (z - z0) + kd v_z) / (cos phi cos theta), NED z down
AltitudeHold = table_model("AltitudeHold", "vehicle.altitude", "The thrust command's gains (tt_thrust_params).")


_INERTIA, _ = _table_field(_core.member_of_key("vehicle.inertia_kg_m2"))


class Vehicle(_Model):
    inertia_kg_m2: _INERTIA  # type: ignore[valid-type]
    initial_attitude_deg: Attitude = (0.0, 0.0, 0.0)
    initial_rate_deg_s: _vec3(Real) = (0.0, 0.0, 0.0)
    airframe: Airframe | None = None       #: None: the paper's torque-level plant
    mass_kg: Positive = 2.5                #: used with an airframe
    initial_position_m: _vec3(Real) = (0.0, 0.0, 0.0)  #: NED, with an airframe
    actuators: Actuators = Actuators()
    altitude: AltitudeHold = AltitudeHold()
    faults: Annotated[tuple[VehicleFault, ...], BeforeValidator(_as_tuple)] = ()

    @property
    def fault_schedule(self) -> list[tuple[float, tuple[float, ...], tuple[int, ...], tuple[float, ...]]]:
        """Piecewise-constant actuator faults: [(onset [s], eta (3,), servo mode (3,), value (3,))]."""
        eta, mode, value = [1.0] * 3, [0] * 3, [0.0] * 3
        out: list = []
        for f in sorted(self.faults, key=lambda f: f.time_s):
            if f.rotor is not None:
                eta[f.rotor] = f.effectiveness
            else:
                mode[f.servo], value[f.servo] = f.servo_mode
            entry = (f.time_s, tuple(eta), tuple(mode), tuple(value))
            if out and out[-1][0] == f.time_s:
                out[-1] = entry
            else:
                out.append(entry)
        return out


_AXES = {"roll": 0, "pitch": 1, "yaw": 2}


class FaultEvent(_Model):
    """From ``time_s`` on, one axis's effectiveness and/or additive fault take new values."""

    time_s: NonNegative
    axis: Literal["roll", "pitch", "yaw"]
    effectiveness: Effectiveness | None = None
    bias_torque_n_m: Real | None = None

    @model_validator(mode="after")
    def _changes_something(self):
        if self.effectiveness is None and self.bias_torque_n_m is None:
            raise ValueError("a fault event must set effectiveness, bias_torque_n_m or both")
        return self


class _FaultSchedule(_Model):
    @property
    def schedule(self) -> list[tuple[float, tuple[float, ...], tuple[float, ...]]]:
        """Piecewise-constant faults: [(onset [s], K_u (3,), tau_f (3,) from then on)], by time."""
        K_u, tau_f = list(self.effectiveness), list(self.bias_torque_n_m)
        out: list = []
        for ev in sorted(self.events, key=lambda e: e.time_s):
            i = _AXES[ev.axis]
            if ev.effectiveness is not None:
                K_u[i] = ev.effectiveness
            if ev.bias_torque_n_m is not None:
                tau_f[i] = ev.bias_torque_n_m
            if out and out[-1][0] == ev.time_s:
                out[-1] = (ev.time_s, tuple(K_u), tuple(tau_f))
            else:
                out.append((ev.time_s, tuple(K_u), tuple(tau_f)))
        return out


#: [actuator_fault]: tau = K_u u + tau_f, (3), from t = 0, and the faults that start in flight
ActuatorFault = table_model("ActuatorFault", "actuator_fault", "Actuator faults of the paper's plant (tt_plant_params).",
                            _FaultSchedule, events=(Annotated[tuple[FaultEvent, ...], BeforeValidator(_as_tuple)], ()))
#: [disturbance]: d_tau_i = offset_i + amplitude_i sin(frequency_i t + phase_i), (68)
Disturbance = table_model("Disturbance", "disturbance", "The disturbance torque (68) (tt_plant_params).")
#: [uncertainty]: Lambda = -coefficient Z sin(frequency t) + zeta_coupling zeta (Z + Omega), (67)
Uncertainty = table_model("Uncertainty", "uncertainty", "The model uncertainty (67) (tt_plant_params).")
#: [unmodeled_dynamics]: zeta_dot = -decay zeta + state_gain x'x + forcing_amplitude sin(forcing_frequency t)
UnmodeledDynamics = table_model("UnmodeledDynamics", "unmodeled_dynamics",
                                "The unmodelled dynamics zeta (tt_plant_params); initial: zeta(0).",
                                initial=(Real, 0.0))


class Command(_Model):
    """Set-points (``step_times_s``, ``values_deg``), raw or joined by minimum-jerk transitions,
    or a trajectory read from a CSV file (``csv``, :mod:`tiltri.trajectory`)."""

    step_times_s: Annotated[tuple[NonNegative, ...], BeforeValidator(_as_tuple),
                            _capacity("TT_CMD_MAX_STEPS", "step times")] = ()
    values_deg: Annotated[tuple[Attitude, ...], BeforeValidator(_as_tuple)] = ()
    transition: Literal["step", "min_jerk"] = "step"  #: how the command moves between set-points
    transition_s: Positive | None = None              #: duration of a min_jerk transition
    csv: str | None = None                            #: trajectory file, relative to the scenario file
    csv_units: Literal["deg", "rad"] | None = None    #: the angles' unit, unless the header states it
    interpolation: Literal["cubic"] = "cubic"         #: C2 cubic spline through the rows
    boundary: Literal["clamped", "natural", "not-a-knot"] = "clamped"  #: the spline's end conditions


class SuperTwisting(_Model):
    upsilon1: Positive
    upsilon2: Positive
    kappa: Positive
    epsilon1: Positive
    gain_leakage_1_s: NonNegative
    initial_gain: NonNegative = 0.0


class RBF(_Model):
    centers: Annotated[tuple[Real, ...], BeforeValidator(_as_tuple), Field(min_length=1),
                       _capacity("TT_RBF_MAX_NODES", "centres")]
    width: Positive
    learning_rate: Positive
    weight_leakage: NonNegative
    initial_weight: Real = 0.0


class DynamicSignal(_Model):
    decay_1_s: Positive
    initial: NonNegative


class SMC(_Model):
    switching_gain_rad_s2: _vec3(Positive)


def law_block(law: str) -> type[BaseModel] | None:
    """The ``[control.LAW]`` block of a law beyond the paper, built from its params table: each
    member keyed ``control.LAW.KEY`` is a key with the member's range, unit and default."""
    info = _core.LAW_INFO[law]
    table = _core.TABLES[info.params_type]
    prefix = f"control.{law}."
    rows = [m for m in table.members if m.param and m.key.startswith(prefix)]
    if info.paper or not rows:
        return None
    fields: dict[str, Any] = {}
    for m in rows:
        key = m.key[len(prefix):]
        ann, default = _table_field(m)
        if keyword.iskeyword(key):  # e.g. astsmc's lambda: the attribute is lambda_
            fields[key + "_"] = (ann, Field(default, alias=key))
        else:
            fields[key] = (ann, default)
    config = ConfigDict(extra="forbid", frozen=True, strict=True, populate_by_name=True)
    model = create_model(f"Control_{law}", __config__=config, __doc__=f"[control.{law}]: {info.summary} "
                         f"({info.params_type}).", **fields)
    model._table_ = table
    return model


#: the blocks of the laws beyond the paper, by law, in the registry's order
LAW_BLOCKS: dict[str, type[BaseModel]] = {law: m for law in _core.LAWS if (m := law_block(law)) is not None}


class _PaperControl(_Model):
    integral_gain_1_s2: _vec3(Positive)
    attitude_gain_1_s: _vec3(Positive)
    rate_gain_1_s: _vec3(Positive)
    model_inertia_kg_m2: _vec3(Positive) | None = None
    model_mass_kg: Positive | None = None  # mass the thrust command assumes; defaults to vehicle.mass_kg
    torque_limit_n_m: _vec3(Positive) | None = None  # per-axis |u_i| limit; none by default (the paper)
    anti_windup: bool = True  # with a limit: hold states that would push a saturated axis further
    super_twisting: SuperTwisting
    rbf: RBF
    dynamic_signal: DynamicSignal
    smc: SMC


#: [control]: the outer gains and limits every law shares, the paper's blocks, and one block per law
#: beyond the paper (LAW_BLOCKS), each with its table's defaults
Control = create_model("Control", __base__=_PaperControl, __module__=__name__,
                       **{law: (model, model()) for law, model in LAW_BLOCKS.items()})


class Scenario(_Model):
    """A validated scenario. Field names follow the TOML file; SI accessors are properties."""

    name: str = "scenario"
    description: str = ""
    simulation: Simulation
    vehicle: Vehicle
    actuator_fault: ActuatorFault = ActuatorFault()
    disturbance: Disturbance = Disturbance()
    uncertainty: Uncertainty = Uncertainty()
    unmodeled_dynamics: UnmodeledDynamics = UnmodeledDynamics()
    command: Command
    control: Control
    sensors: Sensors | None = None      #: None: perfect sensing
    estimator: Estimator | None = None  #: None: the laws read the true attitude (with sensors: the gyro)
    _source: str = PrivateAttr("<string>")
    _trajectory: Any = PrivateAttr(None)

    @property
    def source(self) -> str:
        """The file the scenario was read from (``"<string>"`` for one built from a dict)."""
        return self._source

    @property
    def model_inertia(self) -> np.ndarray:
        """Inertia the controllers assume, shape (3,) [kg m^2] (defaults to the vehicle's)."""
        return np.array(self.control.model_inertia_kg_m2 or self.vehicle.inertia_kg_m2)

    @property
    def plant(self) -> str:
        """The plant of the core that runs this scenario: ``"attitude"`` or ``"vehicle"``."""
        return "attitude" if self.vehicle.airframe is None else "vehicle"

    @property
    def initial_state(self) -> np.ndarray:
        """Plant state at t = 0: [Z (rad), Omega (rad/s), zeta], shape (7,); with an airframe
        (19,): then NED position (m), velocity (0), rotor speeds at the hover trim share
        sqrt(m g / (n k_f)) and tilts 0."""
        v = self.vehicle
        att = np.concatenate([np.deg2rad(v.initial_attitude_deg), np.deg2rad(v.initial_rate_deg_s),
                              [self.unmodeled_dynamics.initial]])
        if v.airframe is None:
            return att
        n = len(v.airframe.rotors)
        w0 = math.sqrt(v.mass_kg * _core.GRAVITY / (n * v.airframe.k_f_n_s2))
        w = [w0 if i < n else 0.0 for i in range(3)]
        return np.concatenate([att, v.initial_position_m, np.zeros(3), w, np.zeros(3)])

    @property
    def model_mass(self) -> float:
        """Mass the thrust command assumes [kg] (defaults to the vehicle's)."""
        return self.control.model_mass_kg or self.vehicle.mass_kg

    @property
    def fault_schedule(self) -> list[tuple[float, tuple[float, ...], tuple[float, ...]]]:
        """In-flight fault changes, see :attr:`ActuatorFault.schedule`."""
        return self.actuator_fault.schedule

    @property
    def command_values(self) -> np.ndarray:
        """Commanded attitudes, shape (steps + 1, 3) [rad] ((0, 3) with a trajectory file)."""
        return np.deg2rad(np.array(self.command.values_deg, dtype=float).reshape(-1, 3))

    @property
    def transition_time(self) -> float:
        """Duration of each set-point transition [s]: 0 for raw steps."""
        return float(self.command.transition_s) if self.command.transition == "min_jerk" else 0.0

    @property
    def trajectory(self):
        """The :class:`~tiltri.trajectory.Trajectory` of ``command.csv`` (read at load), or None."""
        return self._trajectory

    @property
    def setpoints(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(step times (m,) [s], set-points (m + 1, 3) [rad]), None with a trajectory file."""
        if self.command.csv is not None:
            return None
        return np.array(self.command.step_times_s, dtype=float), self.command_values

    @property
    def fault_onsets(self) -> tuple[float, ...]:
        """The distinct times at which a fault starts or changes, in-flight events of the paper's
        plant (``actuator_fault.events``) and the vehicle's rotor and servo faults [s]."""
        times = {ev.time_s for ev in self.actuator_fault.events} | {f.time_s for f in self.vehicle.faults}
        return tuple(sorted(times))


def _field_path(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in ("function-after", "function-before") or str(part).startswith(("function-", "tuple[")):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out


def _model_at(root: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    """The model class that holds the last key of loc, walking root's fields."""
    model: Any = root
    for part in loc[:-1]:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return None
        ann = field.annotation
        candidates = [ann, *getattr(ann, "__args__", ())]
        model = next((c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None)
        if model is None:
            return None
    return model


def _allowed(root: type[BaseModel], err: dict) -> str:
    kind, msg, loc = err["type"], err["msg"], err["loc"]
    if kind == "extra_forbidden":
        model = _model_at(root, loc)
        keys = f" (allowed: {', '.join(model.model_fields)})" if model else ""
        return f"unknown key{keys}"
    if kind == "missing":
        if loc and isinstance(loc[-1], int):
            return f"too few elements: an element [{loc[-1]}] is required"
        return "required key is missing"
    if msg.startswith("Value error, "):
        return msg[len("Value error, "):]
    return msg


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


#: Where each member of the core's params structs comes from in a scenario file.
_MEMBER_FIELDS = {
    "outer.k0": "control.integral_gain_1_s2", "outer.k1": "control.attitude_gain_1_s",
    "outer.k2": "control.rate_gain_1_s", "outer.u_max": "control.torque_limit_n_m",
    "outer.anti_windup": "control.anti_windup",
    "ups1": "control.super_twisting.upsilon1", "ups2": "control.super_twisting.upsilon2",
    "kappa": "control.super_twisting.kappa", "eps1": "control.super_twisting.epsilon1",
    "gamma_th1": "control.super_twisting.gain_leakage_1_s", "th1_0": "control.super_twisting.initial_gain",
    "n_nodes": "control.rbf.centers", "mu": "control.rbf.centers", "sigma": "control.rbf.width",
    "Gamma_Theta": "control.rbf.learning_rate", "lambda_Theta": "control.rbf.weight_leakage",
    "Theta0": "control.rbf.initial_weight", "gamma0": "control.dynamic_signal.decay_1_s",
    "r0": "control.dynamic_signal.initial", "eta": "control.smc.switching_gain_rad_s2",
}


def scenario_field_of(member: str, s: Scenario | None = None, params_type: str = "") -> str:
    """The scenario field a member of a core params struct ("kappa", "outer.J") is filled from."""
    if member == "outer.J":
        explicit = s is None or s.control.model_inertia_kg_m2 is not None
        return "control.model_inertia_kg_m2" if explicit else "vehicle.inertia_kg_m2"
    table = _core.TABLES.get(params_type)
    if table is not None and "." not in member:
        row = next((m for m in table.members if m.name == member and m.key), None)
        if row is not None and row.key.startswith("control."):
            return row.key.replace(".lambda", ".lambda_") if row.key.endswith(".lambda") else row.key
    return _MEMBER_FIELDS.get(member, f"control (core member {member})")


def airframe_presets() -> dict[str, Path]:
    """The airframe presets shipped with the package, by name (``vehicle.airframe = NAME``)."""
    from importlib import resources

    folder = Path(str(resources.files("tiltri") / "scenarios" / "airframes"))
    return {p.stem: p for p in sorted(folder.glob("*.toml"))}


def sensor_presets() -> dict[str, Path]:
    """The IMU presets shipped with the package, by name (``sensors.preset = NAME``)."""
    from importlib import resources

    folder = Path(str(resources.files("tiltri") / "scenarios" / "sensors"))
    return {p.stem: p for p in sorted(folder.glob("*.toml"))}


def _resolve_sensors(data: dict, source: str) -> dict:
    sensors = data.get("sensors")
    if not isinstance(sensors, dict) or not isinstance(sensors.get("preset", ""), str) or not sensors.get("preset"):
        return data
    presets = sensor_presets()
    name = sensors["preset"]
    if name not in presets:
        raise ScenarioError(source, "sensors.preset", name, f"unknown preset (allowed: {', '.join(presets)})")
    data = dict(data)
    data["sensors"] = merge(read_toml(presets[name]), sensors)
    return data


def _resolve_airframe(data: dict, source: str) -> dict:
    """``vehicle.airframe = "NAME"`` or ``[vehicle.airframe] preset = "NAME"`` plus overrides: the
    preset's values, then the file's."""
    vehicle = data.get("vehicle")
    if not isinstance(vehicle, dict) or "airframe" not in vehicle:
        return data
    frame = vehicle["airframe"]
    if isinstance(frame, str):
        frame = {"preset": frame}
    if not isinstance(frame, dict) or not isinstance(frame.get("preset", ""), str):
        return data
    name = frame.get("preset", "")
    if name:
        presets = airframe_presets()
        if name not in presets:
            raise ScenarioError(source, "vehicle.airframe", name, f"unknown preset (allowed: {', '.join(presets)})")
        frame = merge(read_toml(presets[name]), frame)
    data = dict(data)
    data["vehicle"] = {**vehicle, "airframe": frame}
    return data


def _vehicle_checks(s: Scenario, source: str) -> None:
    if s.vehicle.airframe is None:
        if s.vehicle.faults:
            raise ScenarioError(source, "vehicle.faults", None, "rotor and servo faults need a rotor-level vehicle "
                                "(vehicle.airframe); the paper's plant takes actuator_fault")
        return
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


def parse_scenario(data: dict, source: str = "<string>") -> Scenario:
    """Validate a scenario given as a dict (the parsed TOML). Raises :class:`ScenarioError`."""
    s = validate(Scenario, _resolve_sensors(_resolve_airframe(data, source), source), source)
    _vehicle_checks(s, source)
    _cross_checks(s, source)
    s._source = source
    if s.command.csv is not None:
        from .trajectory import load_trajectory

        c = s.command
        s._trajectory = load_trajectory(c.csv, c.csv_units, c.boundary, source)
    return s


def validate(model: type[BaseModel], data: dict, source: str, error: type[ScenarioError] = ScenarioError):
    """model.model_validate(data), turning the first validation error into ``error`` naming the
    file, the field, the value and what is allowed (shared by scenario and campaign files)."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = err["loc"]
        value = None if err["type"] == "missing" else err.get("input")
        if err["type"] == "missing" and loc and isinstance(loc[-1], int):
            loc = loc[:-1]
        raise error(source, _field_path(loc) or "<file>", value, _allowed(model, err)) from None


def merge(base: dict, over: dict) -> dict:
    """Recursive merge of two parsed TOML documents: tables merge, everything else replaces."""
    out = dict(base)
    for key, value in over.items():
        out[key] = merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


_READS: ContextVar[dict[str, str] | None] = ContextVar("tiltri_scenario_reads", default=None)


@contextmanager
def recording_reads() -> Iterator[dict[str, str]]:
    """Within the block, every scenario file read (``extends`` parents, airframe and sensor presets
    included) is recorded in the yielded dict: resolved path -> SHA-256 of the bytes read."""
    reads: dict[str, str] = {}
    token = _READS.set(reads)
    try:
        yield reads
    finally:
        _READS.reset(token)


def read_toml(path: str | Path, _seen: tuple[Path, ...] = ()) -> dict:
    """Parse a TOML file, following ``extends = "other.toml"`` (relative to the file) recursively.

    A file that extends another holds only what differs from it.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(str(path), "<file>", None, f"cannot be read ({exc.strerror})") from None
    reads = _READS.get()
    if reads is not None:
        reads[str(path.resolve())] = hashlib.sha256(raw).hexdigest()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(str(path), "<file>", None, f"is not UTF-8 text: byte 0x{raw[exc.start]:02x} at offset "
                            f"{exc.start} ({exc.reason})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(str(path), "<toml>", None, f"is not valid TOML: {exc}") from None
    command = data.get("command")
    if isinstance(command, dict) and isinstance(command.get("csv"), str):  # relative to the file naming it
        data["command"] = {**command, "csv": str(path.parent / Path(command["csv"]).expanduser())}
    parent = data.pop("extends", None)
    if parent is None:
        return data
    if not isinstance(parent, str):
        raise ScenarioError(str(path), "extends", parent, "must be the path of another scenario file")
    base_path = (path.parent / parent).resolve()
    if base_path in _seen:
        raise ScenarioError(str(path), "extends", parent, "forms a cycle of files extending each other")
    return merge(read_toml(base_path, _seen + (path.resolve(),)), data)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file (following ``extends``).

    Raises
    ------
    ScenarioError
        If the file cannot be read, is not valid TOML, or any entry is invalid.
    """
    return parse_scenario(read_toml(path), str(path))

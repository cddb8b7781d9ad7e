"""Scenario files: one TOML loader that turns a file into frozen, validated objects.

Angles in a file may be given in degrees where the key says so (``_deg``,
``_deg_s``); everything the simulation sees is SI (rad, rad/s, N m, s).
Unknown keys, wrong types and out-of-range values are errors that name the
file, the field, the value and the allowed range (:class:`ScenarioError`).

The layout is documented field by field in ``scenarios/paper.toml`` and in
``docs/model.md``.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, model_validator

__all__ = ["Scenario", "ScenarioError", "load_scenario", "parse_scenario"]

_MAX_RBF_NODES = 16  # TT_RBF_MAX_NODES of the core
_MAX_COMMAND_STEPS = 64  # TT_CMD_MAX_STEPS of the core
_MAX_FAULT_TIMES = 16  # TT_FAULT_MAX_EVENTS of the core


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
        shown = "" if value is None else f" = {value!r}"
        super().__init__(f"{source}: {field}{shown}: {allowed}")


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

    @property
    def substeps(self) -> int:
        return int(round(self.controller_period_s / self.plant_step_s))

    @property
    def n_samples(self) -> int:
        return int(round(self.duration_s / self.controller_period_s))


class Vehicle(_Model):
    inertia_kg_m2: _vec3(Positive)
    initial_attitude_deg: Attitude = (0.0, 0.0, 0.0)
    initial_rate_deg_s: _vec3(Real) = (0.0, 0.0, 0.0)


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


class ActuatorFault(_Model):
    effectiveness: _vec3(Effectiveness) = (1.0, 1.0, 1.0)
    bias_torque_n_m: _vec3(Real) = (0.0, 0.0, 0.0)
    events: Annotated[tuple[FaultEvent, ...], BeforeValidator(_as_tuple)] = ()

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


class Disturbance(_Model):
    amplitude_n_m: _vec3(Real) = (0.0, 0.0, 0.0)
    frequency_rad_s: _vec3(NonNegative) = (0.0, 0.0, 0.0)
    phase_deg: _vec3(Real) = (0.0, 0.0, 0.0)
    offset_n_m: _vec3(Real) = (0.0, 0.0, 0.0)


class Uncertainty(_Model):
    coefficient: Real = 0.0
    frequency_rad_s: NonNegative = 1.0
    zeta_coupling: Real = 0.0


class UnmodeledDynamics(_Model):
    decay_1_s: Positive = 1.0
    state_gain: Real = 0.0
    forcing_amplitude: Real = 0.0
    forcing_frequency_rad_s: NonNegative = 0.0
    initial: Real = 0.0


class Command(_Model):
    step_times_s: Annotated[tuple[NonNegative, ...], BeforeValidator(_as_tuple), Field(max_length=_MAX_COMMAND_STEPS)] = ()
    values_deg: Annotated[tuple[Attitude, ...], BeforeValidator(_as_tuple), Field(min_length=1)]


class SuperTwisting(_Model):
    upsilon1: Positive
    upsilon2: Positive
    kappa: Positive
    epsilon1: Positive
    gain_leakage_1_s: NonNegative
    initial_gain: NonNegative = 0.0


class RBF(_Model):
    centers: Annotated[tuple[Real, ...], BeforeValidator(_as_tuple), Field(min_length=1, max_length=_MAX_RBF_NODES)]
    width: Positive
    learning_rate: Positive
    weight_leakage: NonNegative
    initial_weight: Real = 0.0


class DynamicSignal(_Model):
    decay_1_s: Positive
    initial: NonNegative


class SMC(_Model):
    switching_gain_rad_s2: _vec3(Positive)


class Control(_Model):
    integral_gain_1_s2: _vec3(Positive)
    attitude_gain_1_s: _vec3(Positive)
    rate_gain_1_s: _vec3(Positive)
    model_inertia_kg_m2: _vec3(Positive) | None = None
    torque_limit_n_m: _vec3(Positive) | None = None  # per-axis |u_i| limit; none by default (the paper)
    anti_windup: bool = True  # with a limit: hold states that would push a saturated axis further
    super_twisting: SuperTwisting
    rbf: RBF
    dynamic_signal: DynamicSignal
    smc: SMC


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

    @property
    def model_inertia(self) -> np.ndarray:
        """Inertia the controllers assume, shape (3,) [kg m^2] (defaults to the vehicle's)."""
        return np.array(self.control.model_inertia_kg_m2 or self.vehicle.inertia_kg_m2)

    @property
    def initial_state(self) -> np.ndarray:
        """Plant state at t = 0: [Z (rad), Omega (rad/s), zeta], shape (7,)."""
        v = self.vehicle
        return np.concatenate([np.deg2rad(v.initial_attitude_deg), np.deg2rad(v.initial_rate_deg_s),
                               [self.unmodeled_dynamics.initial]])

    @property
    def fault_schedule(self) -> list[tuple[float, tuple[float, ...], tuple[float, ...]]]:
        """In-flight fault changes, see :attr:`ActuatorFault.schedule`."""
        return self.actuator_fault.schedule

    @property
    def command_values(self) -> np.ndarray:
        """Commanded attitudes, shape (steps + 1, 3) [rad]."""
        return np.deg2rad(np.array(self.command.values_deg, dtype=float))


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
    n_fault_times = len({ev.time_s for ev in s.actuator_fault.events})
    if n_fault_times > _MAX_FAULT_TIMES:
        raise ScenarioError(source, "actuator_fault.events", n_fault_times,
                            f"at most {_MAX_FAULT_TIMES} distinct onset times")
    times = s.command.step_times_s
    if len(s.command.values_deg) != len(times) + 1:
        raise ScenarioError(source, "command.values_deg", len(s.command.values_deg),
                            f"must have one row more than command.step_times_s ({len(times) + 1} rows)")
    for i in range(1, len(times)):
        if not times[i] > times[i - 1]:
            raise ScenarioError(source, f"command.step_times_s[{i}]", times[i], "must be strictly increasing")


def parse_scenario(data: dict, source: str = "<string>") -> Scenario:
    """Validate a scenario given as a dict (the parsed TOML). Raises :class:`ScenarioError`."""
    s = validate(Scenario, data, source)
    _cross_checks(s, source)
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


def read_toml(path: str | Path, _seen: tuple[Path, ...] = ()) -> dict:
    """Parse a TOML file, following ``extends = "other.toml"`` (relative to the file) recursively.

    A file that extends another holds only what differs from it.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(str(path), "<file>", None, f"cannot be read ({exc.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(str(path), "<toml>", None, f"is not valid TOML: {exc}") from None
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

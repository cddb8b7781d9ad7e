"""A PX4 or ArduPilot parameter file as the ``[control.pid]`` block of a scenario
(``tiltri params``, docs/firmware_params.md).

Both firmwares' multicopter rate controllers output a torque per axis normalised to the
airframe's authority (1 = the largest torque of that axis); the ``pid`` law's rate gains act on
angular acceleration and reach torque through the model inertia, u = J v (tt_pid.h). So a gain g
of the firmware, in unit torque per (rad/s), becomes g * tau_max / J in tiltri, with tau_max [N m]
the torque one unit stands for on that axis: the airframe's (from the core's allocator), the
scenario's torque limit, or ``--torque-scale``.

Files: QGroundControl's ``.params`` export (``VEHICLE<TAB>COMPONENT<TAB>NAME<TAB>VALUE<TAB>TYPE``)
and ArduPilot's ``.param`` (``NAME,VALUE`` or ``NAME VALUE``), ``#`` comments in both. The
firmware is told by the names (QGroundControl exports ArduPilot vehicles too): ``MC_*`` PX4,
``ATC_*`` ArduPilot.
"""

from __future__ import annotations

import argparse
import ctypes as C
import json
import math
import os
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Callable

from . import _core
from .scenario import ScenarioError, load_scenario, merge, parse_scenario, read_toml

AXES = ("roll", "pitch", "yaw")
#: the scenario used for the inertia and the torque scale without --scenario: the paper's study
#: on the Y tricopter, whose airframe gives the torque per axis
DEFAULT_SCENARIO = "vehicle_base.toml"
#: PX4 leaves the yaw gain undivided below this yaw weight (AttitudeControl::setProportionalGain)
PX4_YAW_WEIGHT_MIN = 1e-4


# ---- reading the file ---------------------------------------------------------------------------

@dataclass(frozen=True)
class ParamFile:
    """The parameters of a file: name -> value, and the line each was read from."""

    path: str
    format: str  #: "QGroundControl .params" or "ArduPilot .param"
    values: dict[str, float]
    lines: dict[str, int]


_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _qgc_fields(text: str) -> list[str] | None:
    f = text.split("\t") if "\t" in text else text.split()
    f = [x.strip() for x in f]
    if len(f) == 5 and all(re.fullmatch(r"-?\d+", x) for x in (f[0], f[1], f[4])) and _NAME.match(f[2]):
        return [f[2], f[3]]
    return None


def _ardupilot_fields(text: str) -> list[str] | None:
    f = [x.strip() for x in (text.split(",") if "," in text else text.split())]
    if len(f) == 2 and _NAME.match(f[0]):
        return f
    return None


def read_params(path: str | Path) -> ParamFile:
    """Read a QGroundControl ``.params`` or an ArduPilot ``.param`` file. A line of neither form,
    a value that is not a number and a name given twice raise ScenarioError naming the line."""
    src = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ScenarioError(src, "<file>", None, f"cannot be read ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ScenarioError(src, "<file>", None, f"is not UTF-8 text: byte 0x{raw[exc.start]:02x} at offset "
                            f"{exc.start}") from None
    fmt, values, lines = None, {}, {}
    forms = {"QGroundControl .params": _qgc_fields, "ArduPilot .param": _ardupilot_fields}
    for n, line in enumerate(text.splitlines(), 1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        if fmt is None:
            fmt = next((name for name, parse in forms.items() if parse(body) is not None), None)
            if fmt is None:
                raise ScenarioError(src, f"line {n}", body, "is neither a QGroundControl .params line "
                                    "(VEHICLE<TAB>COMPONENT<TAB>NAME<TAB>VALUE<TAB>TYPE) nor an ArduPilot .param "
                                    "line (NAME,VALUE or NAME VALUE)")
        fields = forms[fmt](body)
        if fields is None:
            raise ScenarioError(src, f"line {n}", body, f"is not in the form of the lines above it ({fmt})")
        name, value = fields
        try:
            x = float(value)
        except ValueError:
            raise ScenarioError(src, f"line {n}: {name}", value, "must be a number") from None
        if name in values:
            raise ScenarioError(src, f"line {n}: {name}", x, f"is given twice (first on line {lines[name]})")
        values[name], lines[name] = x, n
    if fmt is None:
        raise ScenarioError(src, "<file>", None, "holds no parameter")
    return ParamFile(src, fmt, values, lines)


# ---- the mapping ----------------------------------------------------------------------------------

Get = Callable[[str], float]


@dataclass(frozen=True)
class Rule:
    """How one key of [control.pid] follows from the firmware's parameters.

    ``value(get, i, tau, J)`` gives element i (the only one of a scalar key) from ``get(NAME)``,
    the file's value of a parameter or the firmware's default; ``formula`` says it in words."""

    key: str
    formula: str
    value: Callable[[Get, int, tuple, tuple], float]
    group: str = ""  #: keys of one group are written together (PX4's yaw gain needs its weight)


@dataclass(frozen=True)
class Firmware:
    name: str
    prefix: str               #: the names of its attitude and rate controllers start so
    defaults: dict[str, float]  #: the firmware's default of every parameter a rule reads
    rules: tuple[Rule, ...]
    gain_like: re.Pattern     #: names of its attitude/rate controllers (unmapped ones are named)
    sources: str              #: where the mapping comes from (for the header)


def _px4_yaw_p(get: Get) -> float:
    w = get("MC_YAW_WEIGHT")
    return get("MC_YAW_P") / w if w > PX4_YAW_WEIGHT_MIN else get("MC_YAW_P")


_PR = ("MC_ROLLRATE", "MC_PITCHRATE", "MC_YAWRATE")
_PX4 = Firmware(
    "PX4", "MC_",
    defaults={
        **{f"{r}_{g}": v for r in _PR[:2] for g, v in (("P", 0.15), ("I", 0.2), ("D", 0.003), ("FF", 0.0), ("K", 1.0))},
        **{f"MC_YAWRATE_{g}": v for g, v in (("P", 0.2), ("I", 0.1), ("D", 0.0), ("FF", 0.0), ("K", 1.0))},
        "MC_RR_INT_LIM": 0.3, "MC_PR_INT_LIM": 0.3, "MC_YR_INT_LIM": 0.3,
        "MC_ROLL_P": 6.5, "MC_PITCH_P": 6.5, "MC_YAW_P": 2.8, "MC_YAW_WEIGHT": 0.4,
        "MC_ROLLRATE_MAX": 220.0, "MC_PITCHRATE_MAX": 220.0, "MC_YAWRATE_MAX": 200.0, "IMU_DGYRO_CUTOFF": 20.0},
    rules=(
        Rule("attitude_p_1_s", "MC_ROLL_P, MC_PITCH_P, MC_YAW_P / MC_YAW_WEIGHT (PX4 divides the yaw gain by its "
             "weight; MC_YAW_P alone when the weight is below 1e-4)",
             lambda g, i, t, J: g(("MC_ROLL_P", "MC_PITCH_P")[i]) if i < 2 else _px4_yaw_p(g), "attitude"),
        Rule("yaw_weight", "MC_YAW_WEIGHT", lambda g, i, t, J: g("MC_YAW_WEIGHT"), "attitude"),
        Rule("rate_max_rad_s", "MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MC_YAWRATE_MAX [deg/s] in rad/s",
             lambda g, i, t, J: math.radians(g(f"{_PR[i]}_MAX"))),
        Rule("rate_p_1_s", "MC_*RATE_K * MC_*RATE_P * tau_i / J_i", lambda g, i, t, J: g(f"{_PR[i]}_K")
             * g(f"{_PR[i]}_P") * t[i] / J[i]),
        Rule("rate_i_1_s2", "MC_*RATE_K * MC_*RATE_I * tau_i / J_i", lambda g, i, t, J: g(f"{_PR[i]}_K")
             * g(f"{_PR[i]}_I") * t[i] / J[i]),
        Rule("rate_d", "MC_*RATE_K * MC_*RATE_D * tau_i / J_i", lambda g, i, t, J: g(f"{_PR[i]}_K")
             * g(f"{_PR[i]}_D") * t[i] / J[i]),
        Rule("rate_ff_1_s", "MC_*RATE_FF * tau_i / J_i (PX4 does not scale FF by K)",
             lambda g, i, t, J: g(f"{_PR[i]}_FF") * t[i] / J[i]),
        Rule("integrator_limit_rad_s2", "MC_RR_INT_LIM, MC_PR_INT_LIM, MC_YR_INT_LIM * tau_i / J_i",
             lambda g, i, t, J: g(("MC_RR_INT_LIM", "MC_PR_INT_LIM", "MC_YR_INT_LIM")[i]) * t[i] / J[i]),
        Rule("d_cutoff_hz", "IMU_DGYRO_CUTOFF (the D-term low-pass, 2nd-order Butterworth in both)",
             lambda g, i, t, J: g("IMU_DGYRO_CUTOFF")),
    ),
    gain_like=re.compile(r"^MC_(ROLL|PITCH|YAW|RR_|PR_|YR_|TPA_)"),
    sources="PX4-Autopilot src/modules/mc_rate_control (mc_rate_control_params.yaml, "
            "RateControl.cpp), src/modules/mc_att_control (mc_att_control_params, AttitudeControl.cpp)")

_AR = ("ATC_RAT_RLL", "ATC_RAT_PIT", "ATC_RAT_YAW")
_ARDUPILOT = Firmware(
    "ArduPilot", "ATC_",
    defaults={
        **{f"{r}_{g}": v for r in _AR[:2] for g, v in (("P", 0.135), ("I", 0.135), ("D", 0.0036), ("FF", 0.0),
                                                       ("IMAX", 0.5), ("FLTD", 20.0))},
        **{f"ATC_RAT_YAW_{g}": v for g, v in (("P", 0.18), ("I", 0.018), ("D", 0.0), ("FF", 0.0), ("IMAX", 0.5),
                                              ("FLTD", 20.0))},
        "ATC_ANG_RLL_P": 4.5, "ATC_ANG_PIT_P": 4.5, "ATC_ANG_YAW_P": 4.5,
        "ATC_RATE_R_MAX": 0.0, "ATC_RATE_P_MAX": 0.0, "ATC_RATE_Y_MAX": 0.0},
    rules=(
        Rule("attitude_p_1_s", "ATC_ANG_RLL_P, ATC_ANG_PIT_P, ATC_ANG_YAW_P",
             lambda g, i, t, J: g(("ATC_ANG_RLL_P", "ATC_ANG_PIT_P", "ATC_ANG_YAW_P")[i]), "attitude"),
        Rule("yaw_weight", "1 (ArduPilot has no yaw weight)", lambda g, i, t, J: 1.0, "attitude"),
        Rule("rate_max_rad_s", "ATC_RATE_R_MAX, ATC_RATE_P_MAX, ATC_RATE_Y_MAX [deg/s] in rad/s (0: no limit in both)",
             lambda g, i, t, J: math.radians(g(("ATC_RATE_R_MAX", "ATC_RATE_P_MAX", "ATC_RATE_Y_MAX")[i]))),
        Rule("rate_p_1_s", "ATC_RAT_*_P * tau_i / J_i", lambda g, i, t, J: g(f"{_AR[i]}_P") * t[i] / J[i]),
        Rule("rate_i_1_s2", "ATC_RAT_*_I * tau_i / J_i", lambda g, i, t, J: g(f"{_AR[i]}_I") * t[i] / J[i]),
        Rule("rate_d", "ATC_RAT_*_D * tau_i / J_i (ArduPilot differentiates the error, the pid law the "
             "measured rate)", lambda g, i, t, J: g(f"{_AR[i]}_D") * t[i] / J[i]),
        Rule("rate_ff_1_s", "ATC_RAT_*_FF * tau_i / J_i", lambda g, i, t, J: g(f"{_AR[i]}_FF") * t[i] / J[i]),
        Rule("integrator_limit_rad_s2", "ATC_RAT_*_IMAX * tau_i / J_i",
             lambda g, i, t, J: g(f"{_AR[i]}_IMAX") * t[i] / J[i]),
        Rule("d_cutoff_hz", "ATC_RAT_RLL_FLTD (ArduPilot's D filter is first-order, the pid law's a 2nd-order "
             "Butterworth; one cutoff for the three axes)", lambda g, i, t, J: g("ATC_RAT_RLL_FLTD")),
    ),
    gain_like=re.compile(r"^ATC_(ANG_|RAT_|RATE_)"),
    sources="ArduPilot libraries/AC_AttitudeControl (AC_AttitudeControl_Multi.h, AC_AttitudeControl.h) "
            "and libraries/AC_PID (AC_PID.cpp)")

FIRMWARES = (_PX4, _ARDUPILOT)


def firmware_of(pf: ParamFile) -> Firmware:
    """The firmware whose attitude and rate parameters the file holds."""
    found = [fw for fw in FIRMWARES if any(n in fw.defaults for n in pf.values)]
    if len(found) != 1:
        what = "both PX4's (MC_*) and ArduPilot's (ATC_*)" if found else "none of PX4's (MC_*) or ArduPilot's (ATC_*)"
        raise ScenarioError(pf.path, "<file>", None, f"holds {what} attitude and rate parameters; "
                            "tiltri params reads one firmware's file")
    return found[0]


# ---- the torque scale -------------------------------------------------------------------------------

def torque_scale_arg(text: str) -> tuple[float, float, float]:
    """--torque-scale R,P,Y: three positive torques [N m]."""
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        v = ()
    if len(v) != 3 or not all(math.isfinite(x) and x > 0 for x in v):
        raise argparse.ArgumentTypeError(f"must be three positive numbers R,P,Y in N m, not {text!r}")
    return v  # type: ignore[return-value]


def airframe_torque(s) -> tuple[float, float, float]:
    """The largest torque per axis [N m] the scenario's airframe produces in both directions: the
    allocator's (tt_alloc_step) answer to a demand of one axis alone, far beyond reach, with the
    thrust free; the smaller of the two directions."""
    core = _core.load()
    T, lib = core.T, core.lib
    p, st = core.fcs_params(s).alloc, T.AllocState()
    if lib.tt_alloc_init(C.byref(p), C.byref(st)) != _core.Status.OK:
        raise ScenarioError(s.source, "vehicle.airframe", s.vehicle.airframe.name or None,
                            "refused by the allocator's check")
    out, tau = T.AllocOutput(), []
    for i in range(3):
        reach = []
        for sign in (1.0, -1.0):
            demand = (T.real * 4)(s.model_mass * _core.GRAVITY, 0.0, 0.0, 0.0)
            demand[1 + i] = sign * 1e6
            lib.tt_alloc_step(C.byref(p), C.byref(st), demand, C.byref(out))
            reach.append(max(0.0, sign * out.wrench[1 + i]))
        tau.append(min(reach))
    return tuple(tau)  # type: ignore[return-value]


def torque_scale(s, given: tuple[float, float, float] | None) -> tuple[tuple[float, float, float], str]:
    """(tau_max per axis [N m], where it comes from)."""
    if given is not None:
        return given, "--torque-scale"
    if s.plant == "vehicle":
        tau = airframe_torque(s)
        if not all(t > 0 for t in tau):
            axis = AXES[next(i for i, t in enumerate(tau) if not t > 0)]
            raise ScenarioError(s.source, "vehicle.airframe", s.vehicle.airframe.name or None,
                                f"produces no {axis} torque in one direction; give --torque-scale R,P,Y [N m]")
        return tau, (f"the largest torque per axis, both directions, of the airframe "
                     f"{s.vehicle.airframe.name or '(inline)'} (the allocator, thrust free)")
    if s.control.torque_limit_n_m is not None:
        return tuple(s.control.torque_limit_n_m), "control.torque_limit_n_m of the scenario"
    raise ScenarioError(s.source, "control.torque_limit_n_m", None,
                        "the scenario has neither an airframe nor a torque limit to scale the firmware's unit "
                        "torque by: give --torque-scale R,P,Y [N m]")


# ---- the block --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Conversion:
    """The result of :func:`convert`."""

    text: str                   #: the scenario file: header, ``extends``, ``[control.pid]``
    block: dict                 #: the keys of [control.pid] and their values
    firmware: str
    torque: tuple[float, float, float]
    inertia: tuple[float, float, float]
    unmapped: tuple[str, ...]   #: "NAME = VALUE" of attitude/rate parameters without a counterpart


def _fmt(x: float) -> str:
    return repr(float(f"{x:.12g}"))


def _unmapped(pf: ParamFile, fw: Firmware, used: set[str]) -> list[str]:
    """The file's attitude and rate parameters the pid law has no counterpart for, at a value
    other than 0 (0 turns each such feature off in both firmwares); and the D cutoff of an axis
    with D that differs from the one the law takes."""
    out = [f"{n} = {v:g}" for n, v in pf.values.items()
           if fw.gain_like.match(n) and n not in used and n not in fw.defaults and v != 0]
    if fw is _ARDUPILOT and "ATC_RAT_RLL_FLTD" in pf.values:
        d = pf.values["ATC_RAT_RLL_FLTD"]
        for r in _AR[1:]:
            v = pf.values.get(f"{r}_FLTD")
            if v is not None and v != d and pf.values.get(f"{r}_D", fw.defaults[f"{r}_D"]) != 0:
                out.append(f"{r}_FLTD = {v:g} (one D cutoff for all axes: ATC_RAT_RLL_FLTD's)")
    return out


def convert(path: str | Path, scenario: str | Path | None = None, torque: tuple[float, float, float] | None = None,
            out: str | Path | None = None) -> Conversion:
    """The [control.pid] block of a firmware parameter file, in a scenario file that extends
    ``scenario`` (default: the bundled vehicle_base.toml) and that ``out`` (None: stdout) will
    hold. A mapped value outside the pid table's range raises ScenarioError naming the parameter,
    its value, the key and the range; the result checks as a scenario before it is returned."""
    pf = read_params(path)
    fw = firmware_of(pf)
    bundled = scenario is None
    scen = Path(str(resources.files("tiltri") / "scenarios" / DEFAULT_SCENARIO)) if bundled else Path(scenario)
    s = load_scenario(scen)
    J = tuple(float(x) for x in s.model_inertia)
    tau, tau_source = torque_scale(s, torque)
    groups = {r.group for r in fw.rules if r.group}
    present = {r.key: False for r in fw.rules}
    block: dict[str, float | list[float]] = {}
    fed: dict[str, list[list[str]]] = {}
    used: set[str] = set()
    for rule in fw.rules:
        m = _core.member_of_key(f"control.pid.{rule.key}")
        n = m.dims[0] if m.dims else 1
        vals, names = [], []
        for i in range(n):
            read: list[str] = []

            def get(name: str) -> float:
                read.append(name)
                return pf.values.get(name, fw.defaults[name])

            vals.append(rule.value(get, i, tau, J))
            names.append(read)
            used.update(read)
        fed[rule.key] = names
        present[rule.key] = any(x in pf.values for axis in names for x in axis)
        for i, v in enumerate(vals):
            if not m.key_interval.contains(v):
                read = names[i] or ["<none>"]
                culprit = next((x for x in read if not (pf.values.get(x, 1.0) >= 0)), read[0])
                where = f"control.pid.{rule.key}" + (f"[{i}]" if m.dims else "")
                raise ScenarioError(pf.path, culprit, pf.values.get(culprit, fw.defaults.get(culprit)),
                                    f"gives {where} = {v:.6g}{'' if m.unit == '-' else ' ' + m.unit}, outside its "
                                    f"range {m.key_interval}")
        block[rule.key] = vals if m.dims else vals[0]
    for g in groups:  # a group is written whole when the file sets any of its parameters
        if any(present[r.key] for r in fw.rules if r.group == g):
            for r in fw.rules:
                present[r.key] = present[r.key] or r.group == g
    block = {k: v for k, v in block.items() if present[k]}
    if not block:
        raise ScenarioError(pf.path, "<file>", None, f"sets none of {fw.name}'s attitude and rate parameters "
                            f"that the pid law maps ({', '.join(sorted(fw.defaults))})")
    nyquist = 0.5 / s.simulation.controller_period_s
    if "d_cutoff_hz" in block and not block["d_cutoff_hz"] < nyquist:
        name = fed["d_cutoff_hz"][0][0]
        raise ScenarioError(pf.path, name, pf.values[name], f"gives control.pid.d_cutoff_hz = {block['d_cutoff_hz']:g} "
                            f"Hz, not below the Nyquist frequency {nyquist:g} Hz of {scen}'s controller period")
    unmapped = tuple(_unmapped(pf, fw, used))

    base = Path(out).absolute().parent if out is not None else Path.cwd()
    extends = str(scen.absolute()) if bundled else os.path.relpath(scen.absolute(), base)
    text = _render(pf, fw, s, scen, tau, tau_source, J, block, fed, extends)
    check = merge(read_toml(scen), {"control": {"pid": block}})
    parse_scenario(check, str(out) if out is not None else f"tiltri params {pf.path}")
    return Conversion(text, block, fw.name, tau, J, unmapped)


def _render(pf, fw, s, scen, tau, tau_source, J, block, fed, extends) -> str:
    inertia_key = "control.model_inertia_kg_m2" if s.control.model_inertia_kg_m2 is not None else \
        "vehicle.inertia_kg_m2"
    h = [f"# [control.pid] from the {fw.name} parameters of {pf.path} ({pf.format} file), by tiltri params.",
         "# Fly it: tiltri run THIS_FILE --controller pid (the law is chosen on the command line).",
         "#",
         f"# Normalisation: {fw.name}'s rate controller outputs torque per axis in units of the airframe's",
         "# largest torque on that axis (1 = full authority); the pid law's rate gains act on angular",
         "# acceleration, u = J v (tt_pid.h). A firmware gain g therefore becomes g * tau_i / J_i, with",
         "#   tau [N m]    = " + ", ".join(f"{a} {_fmt(t)}" for a, t in zip(AXES, tau)),
         f"#                  from {tau_source}",
         "#   J [kg m^2]   = " + ", ".join(f"{a} {_fmt(j)}" for a, j in zip(AXES, J)),
         f"#                  {inertia_key} of {scen}",
         f"# Mapping (docs/firmware_params.md; sources: {fw.sources}):"]
    for rule in fw.rules:
        if rule.key in block:
            h.append(f"#   {rule.key} = {rule.formula}")
    lines = [*h, "", f"extends = {json.dumps(extends)}", "", "[control.pid]"]
    for key, v in block.items():
        names = fed[key]
        value = f"[{', '.join(_fmt(x) for x in v)}]" if isinstance(v, list) else _fmt(v)
        src = " | ".join(", ".join(x + ("" if x in pf.values else " (default)") for x in axis) for axis in names)
        src = src if src.strip(" |") else next(r.formula for r in fw.rules if r.key == key)
        lines.append(f"{key} = {value}  # {src}")
    return "\n".join(lines) + "\n"

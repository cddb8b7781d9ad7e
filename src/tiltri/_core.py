"""Thin ctypes binding over the C core (``core/``).

The binding only mirrors the core's structs, fills them from a validated
:class:`~tiltri.scenario.Scenario`, allocates the output arrays and calls
``tt_sim_run``. All of the math is in C. What the core defines is read from it,
never re-typed here: the status codes and their meanings (``tt_status_name``,
``tt_status_str``), the laws (``tt_law``), the capacity limits (``tt_limit``) and
the names of the plant states (``tt_plant``). At load time every mirror is checked
against the layout the library reports, member by member (``tt_abi_field``).
"""

from __future__ import annotations

import ctypes as C
import enum
import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

if TYPE_CHECKING:
    from .scenario import Scenario

_LIBS = {"float64": "libtiltri_core.so", "float32": "libtiltri_core_f32.so"}

_dp = C.POINTER(C.c_double)


def _lib_path(precision: str) -> Path:
    if precision not in _LIBS:
        raise ValueError(f"precision must be one of {sorted(_LIBS)}, not {precision!r}")
    return Path(str(resources.files("tiltri") / "_lib" / _LIBS[precision]))


def _arr(t, *shape):
    for n in reversed(shape):
        t = t * n
    return t


# ---- the registry of the core (tt_registry.h, tt_config.h) ------------------------------------

class LawInfo(C.Structure):
    _c_name_ = "tt_law_info"
    _fields_ = [("name", C.c_char_p), ("summary", C.c_char_p), ("params_type", C.c_char_p),
                ("state_type", C.c_char_p), ("params_size", C.c_ulong), ("state_size", C.c_ulong),
                ("setup", C.CFUNCTYPE(C.c_int, C.c_void_p, C.c_void_p, C.c_void_p, C.POINTER(C.c_char_p))),
                ("paper", C.c_int)]


class LimitInfo(C.Structure):
    _c_name_ = "tt_limit_info"
    _fields_ = [("name", C.c_char_p), ("value", C.c_long), ("what", C.c_char_p)]


class PlantInfo(C.Structure):
    _c_name_ = "tt_plant_info"
    _fields_ = [("name", C.c_char_p), ("nx", C.c_int), ("state_names", C.POINTER(C.c_char_p)),
                ("state_units", C.POINTER(C.c_char_p)), ("model", C.c_void_p), ("params_type", C.c_char_p)]


class PlantModel(C.Structure):
    _c_name_ = "tt_plant_model"
    _fields_ = [("name", C.c_char_p), ("nx", C.c_int), ("nu", C.c_int), ("work_size", C.c_ulong)] + \
               [(n, C.c_void_p) for n in ("check", "start", "sample", "record", "step", "truth")]


class SimPlant(C.Structure):
    _c_name_ = "tt_sim_plant"
    _fields_ = [("model", C.c_void_p), ("params", C.c_void_p), ("work", C.c_void_p)]


class Actuation(C.Structure):
    _c_name_ = "tt_actuation"
    _fields_ = [("step", C.c_void_p), ("params", C.c_void_p), ("state", C.c_void_p)]


class AbiMember(C.Structure):
    _fields_ = [("type", C.c_char_p), ("field", C.c_char_p), ("offset", C.c_ulong), ("size", C.c_ulong)]


def _declare_registry(lib: C.CDLL) -> None:
    for name, res, args in (("tt_status_name", C.c_char_p, [C.c_int]), ("tt_status_str", C.c_char_p, [C.c_int]),
                            ("tt_law_count", C.c_int, []), ("tt_law", C.POINTER(LawInfo), [C.c_int]),
                            ("tt_limit_count", C.c_int, []), ("tt_limit", C.POINTER(LimitInfo), [C.c_int]),
                            ("tt_plant_count", C.c_int, []), ("tt_plant", C.POINTER(PlantInfo), [C.c_int]),
                            ("tt_abi_sizeof", C.c_ulong, [C.c_char_p]), ("tt_abi_field_count", C.c_int, []),
                            ("tt_abi_field", C.POINTER(AbiMember), [C.c_int])):
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = res, args


@dataclass(frozen=True)
class Limit:
    """A fixed capacity of the core's structs (tt_registry.h)."""

    name: str   #: the C macro, e.g. ``TT_CMD_MAX_STEPS``
    value: int
    what: str   #: what it bounds, in words


def _read_registry():
    lib = C.CDLL(str(_lib_path("float64")))
    _declare_registry(lib)
    codes = {}
    for code in range(256):
        name = lib.tt_status_name(code)
        if name is None:
            break
        codes[name.decode().removeprefix("TT_")] = code
    texts = {code: lib.tt_status_str(code).decode() for code in codes.values()}
    laws = tuple(lib.tt_law(i).contents.name.decode() for i in range(lib.tt_law_count()))
    paper = tuple(lib.tt_law(i).contents.name.decode() for i in range(lib.tt_law_count()) if lib.tt_law(i).contents.paper)
    limits = {}
    for i in range(lib.tt_limit_count()):
        info = lib.tt_limit(i).contents
        limits[info.name.decode()] = Limit(info.name.decode(), int(info.value), info.what.decode())
    plants = {}
    for i in range(lib.tt_plant_count()):
        info = lib.tt_plant(i).contents
        plants[info.name.decode()] = (tuple(info.state_names[q].decode() for q in range(info.nx)),
                                      tuple(info.state_units[q].decode() for q in range(info.nx)))
    return codes, texts, laws, paper, limits, plants


_CODES, STATUS, LAWS, PAPER_LAWS, LIMITS, PLANTS = _read_registry()
#: State names and units of the paper's attitude plant (the first 7 states of every plant).
PLANT_STATES, PLANT_UNITS = PLANTS["attitude"]

#: The core's status codes by name (``Status.OK``, ``Status.ERR_PARAM``, ...), read from tt_status_name.
Status = enum.IntEnum("Status", _CODES)
#: Meaning of each code, read from tt_status_str.
STATUS: dict[int, str]
# The loop hands a law only finite plant states, so a law that finds its measurement non-finite
# saw the state overflow its own arithmetic (float32 past 3.4e38): the run diverged too.
DIVERGED = frozenset({Status.ERR_SINGULAR, Status.ERR_INPUT_NONFINITE, Status.ERR_OUTPUT_NONFINITE,
                      Status.ERR_PLANT_NONFINITE})

#: standard gravity [m/s^2]: the vehicle's g and the thrust command's
GRAVITY = 9.80665

RBF_MAX_NODES = LIMITS["TT_RBF_MAX_NODES"].value
CMD_MAX_STEPS = LIMITS["TT_CMD_MAX_STEPS"].value
FAULT_MAX_EVENTS = LIMITS["TT_FAULT_MAX_EVENTS"].value
PLANT_NX = LIMITS["TT_PLANT_NX"].value
VEHICLE_MAX_ROTORS = LIMITS["TT_VEHICLE_MAX_ROTORS"].value
VEHICLE_MAX_FAULTS = LIMITS["TT_VEHICLE_MAX_FAULTS"].value
ALLOC_MAX_ROTORS = LIMITS["TT_ALLOC_MAX_ROTORS"].value
SIM_NX_MAX = LIMITS["TT_SIM_NX_MAX"].value


class Types:
    """ctypes mirrors of the core's structs for one precision of tt_real."""

    def __init__(self, real: type):
        R = real
        self.real = R

        class Outer(C.Structure):
            _c_name_ = "tt_outer_params"
            _fields_ = [("J", _arr(R, 3)), ("k0", _arr(R, 3)), ("k1", _arr(R, 3)), ("k2", _arr(R, 3)),
                        ("u_max", _arr(R, 3)), ("anti_windup", C.c_int)]

        class RastcParams(C.Structure):
            _c_name_ = "tt_rastc_params"
            _fields_ = [("outer", Outer), ("ups1", R), ("ups2", R), ("kappa", R), ("eps1", R),
                        ("gamma_th1", R), ("th1_0", R), ("n_nodes", C.c_int), ("mu", _arr(R, RBF_MAX_NODES)),
                        ("sigma", R), ("Gamma_Theta", R), ("lambda_Theta", R),
                        ("Theta0", _arr(R, RBF_MAX_NODES, 3)), ("gamma0", R), ("r0", R), ("cuc", C.c_int)]

        class RastcState(C.Structure):
            _c_name_ = "tt_rastc_state"
            _fields_ = [("e0", _arr(R, 3)), ("th1_hat", R), ("zint", _arr(R, 3)),
                        ("Theta_hat", _arr(R, RBF_MAX_NODES, 3)), ("r", R), ("u_last", _arr(R, 3))]

        class SmcParams(C.Structure):
            _c_name_ = "tt_smc_params"
            _fields_ = [("outer", Outer), ("eta", _arr(R, 3))]

        class SmcState(C.Structure):
            _c_name_ = "tt_smc_state"
            _fields_ = [("e0", _arr(R, 3)), ("u_last", _arr(R, 3))]

        class Meas(C.Structure):
            _c_name_ = "tt_meas"
            _fields_ = [("Z", _arr(R, 3)), ("Omega", _arr(R, 3))]

        class Ref(C.Structure):
            _c_name_ = "tt_ref"
            _fields_ = [("yd", _arr(R, 3)), ("yd_dot", _arr(R, 3)), ("yd_ddot", _arr(R, 3))]

        class Output(C.Structure):
            _c_name_ = "tt_output"
            _fields_ = [("u", _arr(R, 3)), ("e1", _arr(R, 3)), ("e2", _arr(R, 3)), ("v", _arr(R, 3)),
                        ("th1_hat", R), ("th2_hat", R), ("r", R), ("theta_norm", R)]

        NR = ALLOC_MAX_ROTORS

        class ThrustParams(C.Structure):
            _c_name_ = "tt_thrust_params"
            _fields_ = [(n, R) for n in ("mass", "g", "kp", "kd", "z_ref", "cos_min")]

        class AllocParams(C.Structure):
            _c_name_ = "tt_alloc_params"
            _fields_ = [("n_rotors", C.c_int), ("pos", _arr(R, NR, 3)), ("axis0", _arr(R, NR, 3)),
                        ("hinge", _arr(R, NR, 3)), ("spin", _arr(C.c_int, NR)), ("k_f", R), ("k_m", R),
                        ("w_min", R), ("w_max", R), ("tilt_min", _arr(R, NR)), ("tilt_max", _arr(R, NR)),
                        ("ideal", C.c_int)]

        class AllocOutput(C.Structure):
            _c_name_ = "tt_alloc_output"
            _fields_ = [("w_cmd", _arr(R, NR)), ("tilt_cmd", _arr(R, NR)), ("thrust", _arr(R, NR)),
                        ("wrench", _arr(R, 4)), ("error", _arr(R, 4)), ("saturated", C.c_int)]

        class AllocModel(C.Structure):
            _c_name_ = "tt_alloc_model"
            # B has TT_ALLOC_MAX_INPUTS = 2 virtual inputs per rotor columns (checked by check_layout)
            _fields_ = [("p", AllocParams), ("B", _arr(R, 4, 2 * NR)), ("P", _arr(R, 2 * NR, 4)), ("lock", _arr(R, NR)),
                        ("tmin", R), ("tmax", R), ("n", _arr(R, NR, 3, 2)), ("col", _arr(C.c_int, NR)),
                        ("nv", _arr(C.c_int, NR)), ("m", C.c_int), ("valid", C.c_int)]

        class AllocState(C.Structure):
            _c_name_ = "tt_alloc_state"
            _fields_ = [("last", AllocOutput), ("model", AllocModel)]

        class FcsParams(C.Structure):
            _c_name_ = "tt_vehicle_fcs_params"
            _fields_ = [("thrust", ThrustParams), ("alloc", AllocParams)]

        class FcsState(C.Structure):
            _c_name_ = "tt_vehicle_fcs_state"
            _fields_ = [("alloc", AllocState)]

        class LpfParams(C.Structure):
            _c_name_ = "tt_lpf_params"
            _fields_ = [("cutoff_hz", R), ("sample_hz", R)]

        class MahonyParams(C.Structure):
            _c_name_ = "tt_mahony_params"
            _fields_ = [("k_P", R), ("k_I", R), ("w_heading", R), ("g", R), ("accel_band", R), ("b0", _arr(R, 3))]

        class SensingParams(C.Structure):
            _c_name_ = "tt_sensing_params"
            _fields_ = [("sensors", SensorsParams), ("lpf", LpfParams), ("mahony", MahonyParams),
                        ("estimator", C.c_int)]

        class PidParams(C.Structure):
            _c_name_ = "tt_pid_params"
            _fields_ = [("outer", Outer), ("att_p", _arr(R, 3)), ("yaw_weight", R), ("rate_max", _arr(R, 3)),
                        ("rate_p", _arr(R, 3)), ("rate_i", _arr(R, 3)), ("rate_d", _arr(R, 3)),
                        ("rate_ff", _arr(R, 3)), ("int_max", _arr(R, 3)), ("d_cutoff_hz", R)]

        class StsmcParams(C.Structure):
            _c_name_ = "tt_stsmc_params"
            _fields_ = [("outer", Outer), ("k1", _arr(R, 3)), ("k2", _arr(R, 3))]

        class AstsmcParams(C.Structure):
            _c_name_ = "tt_astsmc_params"
            _fields_ = [("outer", Outer)] + [(n, R) for n in ("alpha_0", "omega1", "gamma1", "mu", "alpha_m", "eta",
                                                               "eps", "lambda")]

        class IndiParams(C.Structure):
            _c_name_ = "tt_indi_params"
            _fields_ = [("outer", Outer), ("cutoff_hz", R)]

        StepFn = C.CFUNCTYPE(C.c_int, C.c_void_p, C.c_void_p, C.POINTER(Meas), C.POINTER(Ref), R,
                             C.POINTER(Output))

        class Controller(C.Structure):
            _c_name_ = "tt_controller"
            _fields_ = [("step", StepFn), ("params", C.c_void_p), ("state", C.c_void_p),
                        ("weights", C.POINTER(R)), ("n_weights", C.c_int)]

        self.by_c_name: dict[str, type] = {}
        for name, cls in list(locals().items()):
            if isinstance(cls, type) and name[0].isupper():
                setattr(self, name, cls)
                if hasattr(cls, "_c_name_"):
                    self.by_c_name[cls._c_name_] = cls


class PlantParams(C.Structure):
    _c_name_ = "tt_plant_params"
    _fields_ = [(n, _arr(C.c_double, 3)) for n in ("J", "K_u", "tau_f")] + [
                ("n_faults", C.c_int), ("fault_t", _arr(C.c_double, FAULT_MAX_EVENTS)),
                ("fault_K_u", _arr(C.c_double, FAULT_MAX_EVENTS, 3)),
                ("fault_tau_f", _arr(C.c_double, FAULT_MAX_EVENTS, 3))] + \
               [(n, _arr(C.c_double, 3)) for n in ("dist_amp", "dist_freq", "dist_phase", "dist_offset")] + \
               [(n, C.c_double) for n in ("lambda_coef", "lambda_freq", "lambda_zeta", "zeta_decay",
                                          "zeta_gain", "zeta_forcing_amp", "zeta_forcing_freq")]


class Sensor3Params(C.Structure):
    _c_name_ = "tt_sensor3_params"
    _fields_ = [("noise_density", C.c_double), ("bias", _arr(C.c_double, 3)), ("bias_walk", C.c_double),
                ("scale", _arr(C.c_double, 3)), ("period", C.c_int), ("delay", C.c_int), ("seed", C.c_uint64),
                ("stream", C.c_uint64)]


class HeadingParams(C.Structure):
    _c_name_ = "tt_heading_params"
    _fields_ = [("noise_density", C.c_double), ("bias", C.c_double), ("bias_walk", C.c_double),
                ("period", C.c_int), ("delay", C.c_int), ("seed", C.c_uint64), ("stream", C.c_uint64)]


class SensorsParams(C.Structure):
    _c_name_ = "tt_sensors_params"
    _fields_ = [("dt", C.c_double), ("gyro", Sensor3Params), ("accel", Sensor3Params), ("heading", HeadingParams)]


class Truth(C.Structure):
    _c_name_ = "tt_truth"
    _fields_ = [("Z", _arr(C.c_double, 3)), ("Omega", _arr(C.c_double, 3)), ("specific_force", _arr(C.c_double, 3))]


class Sensing(C.Structure):
    _c_name_ = "tt_sensing"
    _fields_ = [("step", C.c_void_p), ("params", C.c_void_p), ("state", C.c_void_p)]


_NRV = VEHICLE_MAX_ROTORS
_NFV = VEHICLE_MAX_FAULTS


class VehicleParams(C.Structure):
    _c_name_ = "tt_vehicle_params"
    _fields_ = [("att", PlantParams), ("mass", C.c_double), ("g", C.c_double), ("n_rotors", C.c_int),
                ("pos", _arr(C.c_double, _NRV, 3)), ("axis0", _arr(C.c_double, _NRV, 3)),
                ("hinge", _arr(C.c_double, _NRV, 3)), ("spin", _arr(C.c_double, _NRV))] + \
               [(n, C.c_double) for n in ("k_f", "k_m", "w_min", "w_max", "tau_up", "tau_down")] + \
               [("tilt_min", _arr(C.c_double, _NRV)), ("tilt_max", _arr(C.c_double, _NRV)),
                ("tau_servo", C.c_double), ("rate_max", _arr(C.c_double, _NRV)), ("ideal", C.c_int),
                ("n_faults", C.c_int), ("fault_t", _arr(C.c_double, _NFV)),
                ("fault_eta", _arr(C.c_double, _NFV, _NRV)), ("fault_servo", _arr(C.c_int, _NFV, _NRV)),
                ("fault_servo_value", _arr(C.c_double, _NFV, _NRV))]


class Command(C.Structure):
    _c_name_ = "tt_command"
    _fields_ = [("n_steps", C.c_int), ("t_step", _arr(C.c_double, CMD_MAX_STEPS)),
                ("value", _arr(C.c_double, CMD_MAX_STEPS + 1, 3)), ("transition", C.c_double),
                ("n_knots", C.c_long), ("t_knot", _dp), ("coef", _dp)]


class SimParams(C.Structure):
    _c_name_ = "tt_sim_params"
    _fields_ = [("plant_dt", C.c_double), ("substeps", C.c_int), ("n_samples", C.c_long), ("command", Command),
                ("compute_delay", C.c_int)]


LOG_FIELDS = ("t", "Z", "Omega", "zeta", "y_d", "u", "e1", "e2", "v", "th1_hat", "th2_hat", "r", "theta_norm",
              "weights", "position", "velocity", "rotor_speed", "tilt", "thrust", "wrench", "wrench_cmd",
              "alloc_error", "saturated", "gyro", "attitude_estimate")


class Log(C.Structure):
    _c_name_ = "tt_log"
    _fields_ = [("stride", C.c_long)] + [(n, _dp) for n in LOG_FIELDS]


class Report(C.Structure):
    _c_name_ = "tt_sim_report"
    _fields_ = [("status", C.c_int), ("rows", C.c_long), ("t_stop", C.c_double),
                ("x_stop", _arr(C.c_double, SIM_NX_MAX)), ("nonfinite", C.c_int)]


SIM_NU_MAX = LIMITS["TT_SIM_NU_MAX"].value


class EnvParams(C.Structure):
    _c_name_ = "tt_env_params"
    _fields_ = [("sim", C.POINTER(SimParams)), ("plant", SimPlant), ("act", C.c_void_p), ("action", C.c_int)]


class EnvState(C.Structure):
    _c_name_ = "tt_env_state"
    _fields_ = [("k", C.c_long), ("status", C.c_int), ("x", _arr(C.c_double, SIM_NX_MAX)),
                ("input", _arr(C.c_double, SIM_NU_MAX)), ("next", _arr(C.c_double, SIM_NU_MAX))]


#: tt_env_action: an action is the torque command, or the plant's input itself
ENV_TORQUE, ENV_INPUT = 0, 1


def check_layout(lib: C.CDLL, mirrors: list[type], real: type, path: Path) -> None:
    """Every mirror against the library's layout: its size, and each member's offset and size.

    Raises ImportError naming the first mismatch (a binding out of step with its library)."""
    members: dict[str, dict[str, tuple[int, int]]] = {}
    for i in range(lib.tt_abi_field_count()):
        m = lib.tt_abi_field(i).contents
        members.setdefault(m.type.decode(), {})[m.field.decode()] = (int(m.offset), int(m.size))

    def fail(what: str) -> None:
        raise ImportError(f"{path}: {what}; rebuild tiltri")

    if lib.tt_abi_sizeof(b"tt_real") != C.sizeof(real):
        fail(f"tt_real has {lib.tt_abi_sizeof(b'tt_real')} bytes, the binding expects {C.sizeof(real)}")
    for m in mirrors:
        name = m._c_name_
        if C.sizeof(m) != lib.tt_abi_sizeof(name.encode()):
            fail(f"mirror of {name} has size {C.sizeof(m)}, the library says {lib.tt_abi_sizeof(name.encode())}")
        want = members.get(name, {})
        have = {f[0]: (getattr(m, f[0]).offset, getattr(m, f[0]).size) for f in m._fields_}
        if set(have) != set(want):
            fail(f"mirror of {name} has members {sorted(have)}, the library {sorted(want)}")
        for field, (off, size) in want.items():
            if have[field] != (off, size):
                fail(f"{name}.{field} is at offset {have[field][0]} with {have[field][1]} bytes in the mirror, "
                     f"at {off} with {size} in the library")


class Core:
    """One loaded core library (double or float controllers)."""

    def __init__(self, path: Path, real: type):
        self.path = path
        self.lib = C.CDLL(str(path))
        self.T = Types(real)
        T, lib = self.T, self.lib
        _declare_registry(lib)
        check_layout(lib, [*T.by_c_name.values(), PlantParams, VehicleParams, Command, SimParams, Log, Report,
                           LawInfo, LimitInfo, PlantInfo, PlantModel, SimPlant, Actuation, Sensor3Params,
                           HeadingParams, SensorsParams, Truth, Sensing, EnvParams, EnvState], real, path)
        sig = {
            "tt_rastc_init": (C.c_int, [C.POINTER(T.RastcParams), C.POINTER(T.RastcState)]),
            "tt_rastc_reset": (None, [C.POINTER(T.RastcParams), C.POINTER(T.RastcState)]),
            "tt_smc_init": (C.c_int, [C.POINTER(T.SmcParams), C.POINTER(T.SmcState)]),
            "tt_smc_reset": (None, [C.POINTER(T.SmcParams), C.POINTER(T.SmcState)]),
            "tt_rastc_step": (C.c_int, [C.POINTER(T.RastcParams), C.POINTER(T.RastcState), C.POINTER(T.Meas),
                                        C.POINTER(T.Ref), real, C.POINTER(T.Output)]),
            "tt_smc_step": (C.c_int, [C.POINTER(T.SmcParams), C.POINTER(T.SmcState), C.POINTER(T.Meas),
                                      C.POINTER(T.Ref), real, C.POINTER(T.Output)]),
            "tt_rbf_phi": (None, [C.POINTER(T.RastcParams), C.POINTER(real), C.POINTER(real)]),
            "tt_sim_run": (C.c_int, [C.POINTER(SimParams), C.POINTER(SimPlant), C.POINTER(C.c_double),
                                     C.POINTER(Sensing), C.POINTER(T.Controller), C.POINTER(Actuation),
                                     C.POINTER(Log), C.POINTER(Report)]),
            "tt_sensing_init": (C.c_int, [C.POINTER(T.SensingParams), C.c_void_p, C.POINTER(Truth),
                                          C.POINTER(C.c_char_p), C.POINTER(C.c_char_p)]),
            "tt_sensing_bind": (None, [C.POINTER(Sensing), C.POINTER(T.SensingParams), C.c_void_p]),
            "tt_plant_deriv": (None, [C.POINTER(PlantParams), C.c_double, C.c_void_p, C.POINTER(C.c_double),
                                      C.POINTER(C.c_double), C.POINTER(C.c_double)]),
            "tt_plant_exogenous": (None, [C.POINTER(PlantParams), C.c_double, C.c_void_p]),
            "tt_vehicle_fcs_init": (C.c_int, [C.POINTER(T.FcsParams), C.POINTER(T.FcsState),
                                              C.POINTER(C.c_char_p)]),
            "tt_actuation_vehicle": (None, [C.POINTER(Actuation), C.POINTER(T.FcsParams), C.POINTER(T.FcsState)]),
            "tt_vehicle_check": (C.c_int, [C.POINTER(VehicleParams), C.POINTER(C.c_char_p)]),
            "tt_env_obs_size": (C.c_int, [C.POINTER(EnvParams)]),
            "tt_env_action_size": (C.c_int, [C.POINTER(EnvParams)]),
            "tt_env_reset": (C.c_int, [C.POINTER(EnvParams), C.POINTER(EnvState), C.POINTER(C.c_double),
                                       C.POINTER(C.c_double)]),
            "tt_env_step": (C.c_int, [C.c_long, C.c_void_p, C.c_void_p, C.c_void_p, C.c_long, C.c_void_p, C.c_long,
                                      C.c_void_p]),
            "tt_alloc_step": (C.c_int, [C.POINTER(T.AllocParams), C.POINTER(T.AllocState), C.POINTER(real),
                                        C.POINTER(T.AllocOutput)]),
        }
        for name, (res, args) in sig.items():
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = res, args
        self.plants = {}
        for i in range(lib.tt_plant_count()):
            info = lib.tt_plant(i).contents
            self.plants[info.name.decode()] = PlantModel.from_address(info.model)
        self.laws = {}
        for i in range(lib.tt_law_count()):
            info = lib.tt_law(i).contents
            self.laws[info.name.decode()] = info
        # how to fill each kind of params struct from a scenario
        self._fillers: dict[str, Callable[[Scenario], Any]] = {
            "tt_rastc_params": self.rastc_params, "tt_smc_params": self.smc_params,
            "tt_pid_params": self.pid_params, "tt_stsmc_params": self.stsmc_params,
            "tt_astsmc_params": self.astsmc_params, "tt_indi_params": self.indi_params}

    # ---- filling structs from a scenario -------------------------------------------------
    def outer(self, s: Scenario):
        c = s.control
        return self.T.Outer(tuple(s.model_inertia), c.integral_gain_1_s2, c.attitude_gain_1_s, c.rate_gain_1_s,
                            c.torque_limit_n_m or (0.0, 0.0, 0.0), int(c.anti_windup))

    def rastc_params(self, s: Scenario, cuc: bool = True):
        c = s.control
        st, rbf, ds = c.super_twisting, c.rbf, c.dynamic_signal
        p = self.T.RastcParams()
        p.outer = self.outer(s)
        p.ups1, p.ups2, p.kappa, p.eps1 = st.upsilon1, st.upsilon2, st.kappa, st.epsilon1
        p.gamma_th1, p.th1_0 = st.gain_leakage_1_s, st.initial_gain
        p.n_nodes = len(rbf.centers)
        for j, mu in enumerate(rbf.centers):
            p.mu[j] = mu
            for i in range(3):
                p.Theta0[j][i] = rbf.initial_weight
        p.sigma, p.Gamma_Theta, p.lambda_Theta = rbf.width, rbf.learning_rate, rbf.weight_leakage
        p.gamma0, p.r0 = ds.decay_1_s, ds.initial
        p.cuc = int(cuc)
        return p

    def smc_params(self, s: Scenario):
        return self.T.SmcParams(self.outer(s), s.control.smc.switching_gain_rad_s2)

    def pid_params(self, s: Scenario):
        c = s.control.pid
        return self.T.PidParams(self.outer(s), c.attitude_p_1_s, c.yaw_weight, c.rate_max_rad_s, c.rate_p_1_s,
                                c.rate_i_1_s2, c.rate_d, c.rate_ff_1_s, c.integrator_limit_rad_s2, c.d_cutoff_hz)

    def stsmc_params(self, s: Scenario):
        c = s.control.stsmc
        return self.T.StsmcParams(self.outer(s), c.k1, c.k2)

    def astsmc_params(self, s: Scenario):
        c = s.control.astsmc
        return self.T.AstsmcParams(self.outer(s), c.initial_gain, c.omega1, c.gamma1, c.band_rad_s, c.gain_floor,
                                   c.floor_rate, c.eps, c.lambda_)

    def indi_params(self, s: Scenario):
        return self.T.IndiParams(self.outer(s), s.control.indi.filter_cutoff_hz)

    def fcs_params(self, s: Scenario):
        """The vehicle's flight-control actuation: thrust command and the allocator's airframe model."""
        v, a = s.vehicle, s.vehicle.airframe
        p = self.T.FcsParams()
        p.thrust = self.T.ThrustParams(s.model_mass, GRAVITY, v.altitude.kp_1_s2, v.altitude.kd_1_s,
                                       v.initial_position_m[2], 0.2)
        q = p.alloc
        q.n_rotors = len(a.rotors)
        for i, r in enumerate(a.rotors):
            q.pos[i][:], q.axis0[i][:], q.hinge[i][:] = r.position_m, r.axis, r.hinge
            q.spin[i] = r.spin
            q.tilt_min[i], q.tilt_max[i] = np.deg2rad(r.tilt_min_deg), np.deg2rad(r.tilt_max_deg)
        q.k_f, q.k_m = a.k_f_n_s2, a.k_m_n_m_s2
        q.w_min, q.w_max = a.rotor_speed_min_rad_s, a.rotor_speed_max_rad_s
        q.ideal = int(v.actuators.ideal)
        return p

    def setup_actuation(self, s: Scenario, source: str | None = None):
        """(tt_actuation, keep-alive) of a vehicle scenario; None for the paper's plant. The flight
        software's check of the airframe (and the plant's) refuse with a ScenarioError."""
        from .scenario import ScenarioError

        if s.plant != "vehicle":
            return None
        source = s.source if source is None else source
        p, st, field = self.fcs_params(s), self.T.FcsState(), C.c_char_p()
        status = self.lib.tt_vehicle_fcs_init(C.byref(p), C.byref(st), C.byref(field))
        if status != Status.OK:
            member = field.value.decode() if field.value else "?"
            axis = member.split(".")[-1]
            why = (f"the airframe cannot produce {'thrust' if axis == 'thrust' else axis + ' torque'}"
                   if axis in ("thrust", "roll", "pitch", "yaw") else f"{member}: {STATUS.get(status, status)}")
            raise ScenarioError(source, "vehicle.airframe", s.vehicle.airframe.name or None,
                                f"refused by the flight software's check: {why}")
        vp = vehicle_params(s)
        if self.lib.tt_vehicle_check(C.byref(vp), C.byref(field)) != Status.OK:
            raise ScenarioError(source, "vehicle.airframe", s.vehicle.airframe.name or None,
                                f"refused by the vehicle's check ({field.value.decode() if field.value else '?'})")
        act = Actuation()
        self.lib.tt_actuation_vehicle(C.byref(act), C.byref(p), C.byref(st))
        act._keep = (p, st)
        return act

    def setup_sensing(self, s: Scenario):
        """(tt_sensing, keep-alive) of a scenario with [sensors] or [estimator]; None: perfect sensing."""
        from .scenario import Estimator, ScenarioError, Sensors

        if s.sensors is None and s.estimator is None:
            return None
        sens, est = s.sensors or Sensors(), s.estimator
        dt = s.simulation.controller_period_s
        p = self.T.SensingParams()
        p.sensors.dt = dt
        g, a, h = p.sensors.gyro, p.sensors.accel, p.sensors.heading
        g.noise_density, g.bias_walk = np.deg2rad(sens.gyro.noise_density_deg_s_sqrthz), \
            np.deg2rad(sens.gyro.bias_walk_deg_s2_sqrthz)
        g.bias, g.scale = tuple(np.deg2rad(sens.gyro.bias_deg_s)), tuple(1.0 + np.array(sens.gyro.scale_error))
        a.noise_density, a.bias_walk = sens.accel.noise_density_m_s2_sqrthz, sens.accel.bias_walk_m_s3_sqrthz
        a.bias, a.scale = sens.accel.bias_m_s2, tuple(1.0 + np.array(sens.accel.scale_error))
        h.noise_density, h.bias = np.deg2rad(sens.heading.noise_density_deg_sqrthz), np.deg2rad(sens.heading.bias_deg)
        h.bias_walk = np.deg2rad(sens.heading.bias_walk_deg_s_sqrthz)
        for k, (c, m) in enumerate(((g, sens.gyro), (a, sens.accel), (h, sens.heading))):
            c.period, c.delay, c.seed, c.stream = m.period_samples, m.delay_samples, sens.seed, k
        p.lpf.cutoff_hz, p.lpf.sample_hz = sens.gyro_cutoff_hz, 1.0 / dt
        e = est or Estimator()
        p.mahony.k_P, p.mahony.k_I, p.mahony.w_heading = e.k_p_1_s, e.k_i_1_s2, e.heading_weight
        p.mahony.g, p.mahony.accel_band = GRAVITY, e.accel_band
        p.mahony.b0[:] = tuple(np.deg2rad(e.initial_bias_deg_s))
        p.estimator = int(est is not None)
        state = (C.c_double * ((self.lib.tt_abi_sizeof(b"tt_sensing_state") + 7) // 8))()
        x0 = s.initial_state
        truth = Truth(tuple(x0[0:3]), tuple(x0[3:6]), (0.0, 0.0, 0.0))
        part, field = C.c_char_p(), C.c_char_p()
        status = self.lib.tt_sensing_init(C.byref(p), state, C.byref(truth), C.byref(part), C.byref(field))
        if status != Status.OK:
            where = ".".join(v.value.decode() for v in (part, field) if v.value)
            section = "estimator" if where.startswith("mahony") else "sensors"
            raise ScenarioError(s.source, section, None, f"refused by the core's check ({where}): "
                                f"{STATUS.get(status, status)}")
        sn = Sensing()
        self.lib.tt_sensing_bind(C.byref(sn), C.byref(p), state)
        sn._keep = (p, state)
        return sn

    def setup_law(self, name: str, s: Scenario):
        """Build law ``name`` of the registry for scenario s: (tt_controller, n_weights).

        The struct keeps its params and state alive (``_keep``). A parameter the core's check
        rejects raises ScenarioError naming the scenario field it came from."""
        from .scenario import ScenarioError, scenario_field_of

        info = self.laws.get(name)
        if info is None:
            raise ValueError(f"unknown controller {name!r}; the core has {', '.join(self.laws)}")
        params = self._fillers[info.params_type.decode()](s)
        mirror = self.T.by_c_name.get(info.state_type.decode())  # a state Python never reads is opaque
        state = mirror() if mirror is not None else (C.c_double * ((info.state_size + 7) // 8))()
        ctrl, field = self.T.Controller(), C.c_char_p()
        status = info.setup(C.addressof(params), C.addressof(state), C.addressof(ctrl), C.byref(field))
        if status != Status.OK:
            member = field.value.decode() if field.value else "?"
            path = scenario_field_of(member, s, info.params_type.decode())
            value: Any = s
            for part in path.split("."):
                value = getattr(value, part, None)
            raise ScenarioError(s.source, path, value,
                                f"rejected by the core's {name} check ({member}: {STATUS.get(status, status)}); "
                                f"in {'float32' if self.T.real is C.c_float else 'float64'} it must be finite "
                                "and in its documented range")
        ctrl._keep = (params, state)  # the struct holds raw pointers into these
        return ctrl, ctrl.n_weights


def plant_params(s: Scenario) -> PlantParams:
    """The plant struct of a scenario (SI)."""
    f, d, lam, z = s.actuator_fault, s.disturbance, s.uncertainty, s.unmodeled_dynamics
    pp = PlantParams()
    pp.J, pp.K_u, pp.tau_f = s.vehicle.inertia_kg_m2, f.effectiveness, f.bias_torque_n_m
    schedule = s.fault_schedule
    pp.n_faults = len(schedule)
    for k, (t, K_u, tau_f) in enumerate(schedule):
        pp.fault_t[k] = t
        pp.fault_K_u[k][:] = K_u
        pp.fault_tau_f[k][:] = tau_f
    pp.dist_amp, pp.dist_freq, pp.dist_phase, pp.dist_offset = (
        d.amplitude_n_m, d.frequency_rad_s, tuple(np.deg2rad(d.phase_deg)), d.offset_n_m)
    pp.lambda_coef, pp.lambda_freq, pp.lambda_zeta = lam.coefficient, lam.frequency_rad_s, lam.zeta_coupling
    pp.zeta_decay, pp.zeta_gain = z.decay_1_s, z.state_gain
    pp.zeta_forcing_amp, pp.zeta_forcing_freq = z.forcing_amplitude, z.forcing_frequency_rad_s
    return pp


def vehicle_params(s: Scenario) -> VehicleParams:
    """The rotor-level vehicle of a scenario with an airframe (SI)."""
    v, a = s.vehicle, s.vehicle.airframe
    vp = VehicleParams()
    vp.att = plant_params(s)  # J, d_tau, Lambda, zeta; K_u = 1, tau_f = 0, no events (checked at load)
    vp.mass, vp.g, vp.n_rotors = v.mass_kg, GRAVITY, len(a.rotors)
    for i, r in enumerate(a.rotors):
        vp.pos[i][:], vp.axis0[i][:], vp.hinge[i][:] = r.position_m, r.axis, r.hinge
        vp.spin[i] = r.spin
        vp.tilt_min[i], vp.tilt_max[i] = np.deg2rad(r.tilt_min_deg), np.deg2rad(r.tilt_max_deg)
        vp.rate_max[i] = np.deg2rad(a.servo_rate_limit_deg_s)
    vp.k_f, vp.k_m = a.k_f_n_s2, a.k_m_n_m_s2
    vp.w_min, vp.w_max = a.rotor_speed_min_rad_s, a.rotor_speed_max_rad_s
    vp.tau_up, vp.tau_down = a.motor_time_constant_up_s, a.motor_time_constant_down_s
    vp.tau_servo = a.servo_time_constant_s
    vp.ideal = int(v.actuators.ideal)
    schedule = v.fault_schedule
    vp.n_faults = len(schedule)
    for k, (t, eta, mode, value) in enumerate(schedule):
        vp.fault_t[k] = t
        vp.fault_eta[k][:], vp.fault_servo[k][:], vp.fault_servo_value[k][:] = eta, mode, value
    return vp


def sim_params(s: Scenario) -> SimParams:
    sp = SimParams()
    sp.plant_dt = s.simulation.plant_step_s
    sp.substeps = s.simulation.substeps
    sp.n_samples = s.simulation.n_samples
    sp.compute_delay = int(s.simulation.computation_delay)
    sp.command.n_steps = len(s.command.step_times_s)
    for i, t in enumerate(s.command.step_times_s):
        sp.command.t_step[i] = t
    for i, row in enumerate(s.command_values):
        sp.command.value[i][:] = tuple(row)
    sp.command.transition = s.transition_time
    traj = s.trajectory
    if traj is not None:  # the core reads the scenario's arrays in place
        sp.command.n_knots = len(traj.t)
        sp.command.t_knot = traj.t.ctypes.data_as(_dp)
        sp.command.coef = traj.coef.ctypes.data_as(_dp)
        sp._keep = traj
    return sp


@functools.cache
def load(precision: str = "float64") -> Core:
    """The core library for 'float64' or 'float32' controllers (cached)."""
    return Core(_lib_path(precision), C.c_double if precision == "float64" else C.c_float)


LOG_VECTORS = ("Z", "Omega", "y_d", "u", "e1", "e2", "v")
LOG_SCALARS = ("t", "zeta", "th1_hat", "th2_hat", "r", "theta_norm")
#: what the rotor-level vehicle adds to the log, with the columns of each signal
VEHICLE_LOG = {"position": 3, "velocity": 3, "rotor_speed": 3, "tilt": 3, "thrust": 3, "wrench": 4,
               "wrench_cmd": 4, "alloc_error": 4, "saturated": 1}
#: bytes per value in the log (double)
LOG_ITEM_BYTES = 8


def log_columns(n_weights: int = 0) -> int:
    """Columns of the full log table: every signal, plus n_weights logged weights."""
    return 3 * len(LOG_VECTORS) + len(LOG_SCALARS) + n_weights


def run(s: Scenario, make_controller: Callable[[Core], tuple[Any, int]], precision: str = "float64",
        record_weights: bool = False, fields: tuple[str, ...] | None = None):
    """Run the closed loop. make_controller(core) returns (tt_controller struct, n_weights); the
    struct keeps whatever it points to alive (its ``_keep`` attribute).

    Returns (arrays: dict[str, ndarray], report: Report); arrays are cut to the rows written.
    With record_weights, ``arrays["weights"]`` holds the logged NN weights, (rows, n_weights).
    ``fields`` limits the log to those signals (the core skips the others).
    """
    core = load(precision)
    ctrl, n_weights = make_controller(core)
    rows = s.simulation.n_samples + 1
    keep = set(LOG_VECTORS + LOG_SCALARS) if fields is None else set(fields)
    widths = {n: 3 for n in LOG_VECTORS if n in keep}  # columns per signal; scalars have 1
    widths.update({n: 1 for n in LOG_SCALARS if n in keep})
    if record_weights and n_weights:
        widths["weights"] = n_weights
    if s.plant == "vehicle":
        widths.update({n: w for n, w in VEHICLE_LOG.items() if fields is None or n in fields})
    sens = core.setup_sensing(s)
    if sens is not None:
        widths.update({n: 3 for n in ("gyro", "attitude_estimate") if fields is None or n in fields})
    # One row-major table of every signal: the core writes a single memory stream, and the
    # block is large enough to be backed by huge pages. Each signal is a strided view into it.
    block = np.empty((rows, sum(widths.values())))
    base, out, log, col = block.ctypes.data, {}, Log(stride=block.shape[1]), 0
    for n, w in widths.items():
        out[n] = block[:, col] if n in LOG_SCALARS or n == "saturated" else block[:, col:col + w]
        setattr(log, n, C.cast(base + LOG_ITEM_BYTES * col, _dp))
        col += w
    rep = Report()
    model = core.plants[s.plant]
    pp = vehicle_params(s) if s.plant == "vehicle" else plant_params(s)
    act = core.setup_actuation(s)
    work = (C.c_double * ((model.work_size + 7) // 8))()  # 8-byte aligned
    plant = SimPlant(C.addressof(model), C.addressof(pp), C.addressof(work))
    x0 = np.ascontiguousarray(s.initial_state, dtype=float)
    status = core.lib.tt_sim_run(C.byref(sim_params(s)), C.byref(plant), x0.ctypes.data_as(_dp),
                                 None if sens is None else C.byref(sens), C.byref(ctrl),
                                 None if act is None else C.byref(act), C.byref(log), C.byref(rep))
    if status != rep.status:  # e.g. a NULL argument: the report was never filled
        raise RuntimeError(f"tt_sim_run returned {STATUS.get(status, status)!r} but reported "
                           f"{STATUS.get(rep.status, rep.status)!r}")
    return {n: a[: rep.rows] for n, a in out.items()}, rep

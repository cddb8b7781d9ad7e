"""Thin ctypes binding over the C core (``core/``).

The binding builds the core's structs from its tables, fills them from a validated
:class:`~tiltri.scenario.Scenario`, allocates the output arrays and calls
``tt_sim_run``. All of the math is in C. What the core defines is read from it,
never re-typed here: the status codes and their meanings (``tt_status_name``,
``tt_status_str``), the laws (``tt_law``), the capacity limits (``tt_limit``) and
the names of the plant states (``tt_plant``), and every struct: its structure is built from the
table the core exports (``tt_struct``, tt_params.h) and checked against the library's offsets
and sizes, member by member, at load.
"""

from __future__ import annotations

import ctypes as C
import enum
import functools
import keyword
import math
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


# ---- the tables of the core's structs (tt_params.h, tt_registry.h) ----------------------------

class MemberInfo(C.Structure):
    """tt_member_info: one member of a tabled struct. With StructInfo, the only struct this binding
    declares by hand: every other structure is built from the tables these two read."""

    _fields_ = [("name", C.c_char_p), ("type", C.c_char_p), ("shape", C.c_int), ("n0", C.c_int), ("n1", C.c_int),
                ("offset", C.c_ulong), ("size", C.c_ulong), ("unit", C.c_char_p), ("doc", C.c_char_p),
                ("param", C.c_int), ("n_default", C.c_int), ("default", C.c_double * 4), ("lo", C.c_double),
                ("hi", C.c_double), ("ends", C.c_int), ("key", C.c_char_p)]


class StructInfo(C.Structure):
    _fields_ = [("name", C.c_char_p), ("size", C.c_ulong),
                ("members", C.CFUNCTYPE(C.POINTER(MemberInfo), C.POINTER(C.c_int)))]


#: the ends of an allowed range (tt_params.h)
CLOSED, LO_OPEN, HI_OPEN, OPEN = 0, 1, 2, 3
#: the bound a table writes for "none" (TT_INF)
TABLE_INF = 1e308


@dataclass(frozen=True)
class Member:
    """A member of a core struct as its table declares it (tt_params.h)."""

    name: str
    type: str            #: C type of one element: "tt_real", "double", "int", a struct, a pointer
    dims: tuple[int, ...]  #: () for one value, (n0,) or (n0, n1) for an array
    offset: int          #: [bytes]
    size: int            #: [bytes]
    unit: str
    doc: str
    param: bool          #: a parameter (default, range and key hold)
    default: tuple[float, ...] = ()
    lo: float = -math.inf
    hi: float = math.inf
    ends: int = CLOSED
    key: str = ""

    @property
    def count(self) -> int:
        return math.prod(self.dims)


@dataclass(frozen=True)
class Table:
    name: str
    size: int
    members: tuple[Member, ...]

    def member(self, name: str) -> Member:
        return next(m for m in self.members if m.name == name)


def _read_tables(lib: C.CDLL) -> dict[str, Table]:
    lib.tt_struct_count.restype, lib.tt_struct_count.argtypes = C.c_int, []
    lib.tt_struct.restype, lib.tt_struct.argtypes = C.POINTER(StructInfo), [C.c_int]
    lib.tt_struct_members.restype = C.POINTER(MemberInfo)
    lib.tt_struct_members.argtypes = [C.c_int, C.POINTER(C.c_int)]
    tables = {}
    for i in range(lib.tt_struct_count()):
        info, n = lib.tt_struct(i).contents, C.c_int()
        rows = lib.tt_struct_members(i, C.byref(n))
        members = []
        for k in range(n.value):
            m = rows[k]
            dims = () if m.shape == 0 else (m.n0,) if m.shape == 1 else (m.n0, m.n1)
            bound = (lambda x: -math.inf if x <= -TABLE_INF else math.inf if x >= TABLE_INF else float(x))
            extra = dict(default=tuple(m.default[: m.n_default]), lo=bound(m.lo), hi=bound(m.hi), ends=m.ends,
                         key=m.key.decode()) if m.param else {}
            members.append(Member(m.name.decode(), m.type.decode(), dims, int(m.offset), int(m.size),
                                  m.unit.decode(), m.doc.decode(), bool(m.param), **extra))
        tables[info.name.decode()] = Table(info.name.decode(), int(info.size), tuple(members))
    return tables


def member_of_key(key: str) -> Member | None:
    """The parameter a scenario key sets ("control.pid.rate_p_1_s"), from the tables; None for a
    key no table names (a key the binding derives, or one of the paper's own blocks)."""
    return _KEYS.get(key)


def in_range(m: Member, x: float) -> bool:
    """x lies in the member's allowed range (tt_params.h)."""
    lo_ok = x > m.lo if m.ends in (LO_OPEN, OPEN) else x >= m.lo
    hi_ok = x < m.hi if m.ends in (HI_OPEN, OPEN) else x <= m.hi
    return math.isfinite(x) and lo_ok and hi_ok


def range_text(m: Member) -> str:
    """The allowed range as an interval: "(0, inf)", "[0, 1]"."""
    lo = "-inf" if m.lo == -math.inf else f"{m.lo:g}"
    hi = "inf" if m.hi == math.inf else f"{m.hi:g}"
    left = "(" if m.ends in (LO_OPEN, OPEN) or m.lo == -math.inf else "["
    right = ")" if m.ends in (HI_OPEN, OPEN) or m.hi == math.inf else "]"
    return f"{left}{lo}, {hi}{right}"


def class_name(c_name: str) -> str:
    """The Python name of a core struct: tt_vehicle_fcs_params -> VehicleFcsParams."""
    return "".join(w.capitalize() for w in c_name.removeprefix("tt_").split("_"))


_SCALARS = {"double": C.c_double, "int": C.c_int, "long": C.c_long, "unsigned long": C.c_ulong,
            "uint64_t": C.c_uint64, "const char *": C.c_char_p, "const char *const *": C.POINTER(C.c_char_p),
            "double *": C.POINTER(C.c_double), "const double *": C.POINTER(C.c_double)}


def _uses_real(tables: dict[str, Table], name: str) -> bool:
    return any(m.type in ("tt_real", "tt_real2", "tt_real *", "tt_ctrl_step_fn") or
               (m.type in tables and _uses_real(tables, m.type)) for m in tables[name].members)


def build_structs(tables: dict[str, Table], real: type, shared: dict[str, type] | None = None) -> dict[str, type]:
    """ctypes structures of every tabled struct for one precision of tt_real, each checked against
    the library's offsets and sizes; a struct without tt_real is taken from ``shared`` when given."""
    out: dict[str, type] = {}
    fn: dict[str, Any] = {}

    def step_fn() -> Any:  # tt_ctrl_step_fn (tt_sim.h), with the law's signals typed
        if "step" not in fn:
            fn["step"] = C.CFUNCTYPE(C.c_int, C.c_void_p, C.c_void_p, C.POINTER(make("tt_meas")),
                                     C.POINTER(make("tt_ref")), real, C.POINTER(make("tt_output")))
        return fn["step"]

    def element(t: str) -> Any:
        if t == "tt_real":
            return real
        if t == "tt_real2":
            return real * 2
        if t == "tt_real *":
            return C.POINTER(real)
        if t == "tt_ctrl_step_fn":
            return step_fn()
        if t == "tt_law_setup_fn":
            return C.CFUNCTYPE(C.c_int, C.c_void_p, C.c_void_p, C.c_void_p, C.POINTER(C.c_char_p))
        if t in _SCALARS:
            return _SCALARS[t]
        if t in tables:
            return make(t)
        if t.endswith("*") or t.endswith("_fn"):
            return C.c_void_p
        raise ImportError(f"the core's table names a member type the binding does not know: {t!r}")

    def make(name: str) -> type:
        if name in out:
            return out[name]
        if shared is not None and name in shared and not _uses_real(tables, name):
            out[name] = shared[name]
            return out[name]
        table = tables[name]
        fields = [(m.name, _arr(element(m.type), *m.dims)) for m in table.members]
        cls = type(class_name(name), (C.Structure,), {"_fields_": fields, "_c_name_": name, "_table_": table})
        if C.sizeof(cls) != table.size:
            raise ImportError(f"{name}: the binding's structure has {C.sizeof(cls)} bytes, the library's "
                              f"{table.size}; rebuild tiltri")
        for m in table.members:
            have = getattr(cls, m.name)
            if (have.offset, have.size) != (m.offset, m.size):
                raise ImportError(f"{name}.{m.name} is at offset {have.offset} with {have.size} bytes in the "
                                  f"binding, at {m.offset} with {m.size} in the library; rebuild tiltri")
        out[name] = cls
        return cls

    for name in tables:
        make(name)
    out["StepFn"] = step_fn()
    return out


def _declare_registry(lib: C.CDLL, S: dict[str, type]) -> None:
    for name, res, args in (("tt_status_name", C.c_char_p, [C.c_int]), ("tt_status_str", C.c_char_p, [C.c_int]),
                            ("tt_law_count", C.c_int, []), ("tt_law", C.POINTER(S["tt_law_info"]), [C.c_int]),
                            ("tt_limit_count", C.c_int, []), ("tt_limit", C.POINTER(S["tt_limit_info"]), [C.c_int]),
                            ("tt_plant_count", C.c_int, []), ("tt_plant", C.POINTER(S["tt_plant_info"]), [C.c_int]),
                            ("tt_abi_sizeof", C.c_ulong, [C.c_char_p])):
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
    tables = _read_tables(lib)
    structs = build_structs(tables, C.c_double)
    _declare_registry(lib, structs)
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
    info = {}
    for i in range(lib.tt_law_count()):
        law = lib.tt_law(i).contents
        info[law.name.decode()] = LawEntry(law.name.decode(), law.summary.decode(), law.params_type.decode(),
                                           law.state_type.decode(), bool(law.paper))
    return codes, texts, laws, paper, limits, plants, tables, structs, info


@dataclass(frozen=True)
class LawEntry:
    """A law of the registry (tt_law_info), in Python terms."""

    name: str
    summary: str
    params_type: str
    state_type: str
    paper: bool


_CODES, STATUS, LAWS, PAPER_LAWS, LIMITS, PLANTS, TABLES, _STRUCTS, LAW_INFO = _read_registry()
#: every parameter by the scenario key that sets it
_KEYS = {m.key: m for t in TABLES.values() for m in t.members if m.param and m.key}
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
SIM_NU_MAX = LIMITS["TT_SIM_NU_MAX"].value


class Types:
    """The core's structures for one precision of tt_real, built from its tables: ``T.PidParams``,
    ``T.Controller``, ... (class_name of the C name), and ``T.by_c_name``."""

    def __init__(self, tables: dict[str, Table], real: type):
        self.real = real
        self.by_c_name = build_structs(tables, real, shared=_STRUCTS)
        self.StepFn = self.by_c_name.pop("StepFn")
        for c_name, cls in self.by_c_name.items():
            setattr(self, class_name(c_name), cls)


# the structures without tt_real, the same in both precisions
PlantParams = _STRUCTS["tt_plant_params"]
VehicleParams = _STRUCTS["tt_vehicle_params"]
Command = _STRUCTS["tt_command"]
SimParams = _STRUCTS["tt_sim_params"]
Log = _STRUCTS["tt_log"]
Report = _STRUCTS["tt_sim_report"]
Truth = _STRUCTS["tt_truth"]
Sensing = _STRUCTS["tt_sensing"]
SimPlant = _STRUCTS["tt_sim_plant"]
Actuation = _STRUCTS["tt_actuation"]
PlantModel = _STRUCTS["tt_plant_model"]
EnvParams = _STRUCTS["tt_env_params"]
EnvState = _STRUCTS["tt_env_state"]
LOG_FIELDS = tuple(m.name for m in TABLES["tt_log"].members if m.name != "stride")

#: tt_env_action: an action is the torque command, or the plant's input itself
ENV_TORQUE, ENV_INPUT = 0, 1


class Core:
    """One loaded core library (double or float controllers)."""

    def __init__(self, path: Path, real: type):
        self.path = path
        self.lib = C.CDLL(str(path))
        self.tables = _read_tables(self.lib)
        self.T = Types(self.tables, real)
        T, lib = self.T, self.lib
        _declare_registry(lib, T.by_c_name)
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
            "tt_vehicle_fcs_init": (C.c_int, [C.POINTER(T.VehicleFcsParams), C.POINTER(T.VehicleFcsState),
                                              C.POINTER(C.c_char_p)]),
            "tt_actuation_vehicle": (None, [C.POINTER(Actuation), C.POINTER(T.VehicleFcsParams), C.POINTER(T.VehicleFcsState)]),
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
        # how to fill each kind of params struct from a scenario: the paper's laws by hand (their
        # keys are spread over the paper's blocks), every other law from its table
        self._fillers: dict[str, Callable[[Scenario], Any]] = {
            "tt_rastc_params": self.rastc_params, "tt_smc_params": self.smc_params}
        for law, entry in LAW_INFO.items():
            if entry.params_type not in self._fillers:
                self._fillers[entry.params_type] = functools.partial(self.table_params, law)

    # ---- filling structs from a scenario -------------------------------------------------
    def outer(self, s: Scenario):
        c = s.control
        return self.T.OuterParams(tuple(s.model_inertia), c.integral_gain_1_s2, c.attitude_gain_1_s, c.rate_gain_1_s,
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

    def table_params(self, law: str, s: Scenario):
        """The params of a law beyond the paper: outer from [control], each keyed member from the
        law's block [control.LAW] (tt_params.h)."""
        entry = LAW_INFO[law]
        p = self.T.by_c_name[entry.params_type]()
        block = getattr(s.control, law)
        prefix = f"control.{law}."
        for m in self.tables[entry.params_type].members:
            if m.type == "tt_outer_params":
                setattr(p, m.name, self.outer(s))
            elif m.param and m.key.startswith(prefix):
                key = m.key[len(prefix):]
                value = getattr(block, key + "_" if keyword.iskeyword(key) else key)
                setattr(p, m.name, value)
        return p

    def fcs_params(self, s: Scenario):
        """The vehicle's flight-control actuation: thrust command and the allocator's airframe model."""
        v, a = s.vehicle, s.vehicle.airframe
        p = self.T.VehicleFcsParams()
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
        p, st, field = self.fcs_params(s), self.T.VehicleFcsState(), C.c_char_p()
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


def scenario_value(s: Any, key: str) -> Any:
    """The value of a scenario key ("disturbance.phase_deg"), None where the scenario has none."""
    for part in key.split("."):
        s = getattr(s, part + "_" if keyword.iskeyword(part) else part, None)
        if s is None:
            return None
    return s


def fill_keyed(obj: C.Structure, s: Any) -> C.Structure:
    """Set every member of obj that its table keys to a scenario value (converted from the key's
    unit: degrees to radians); members without a value keep theirs."""
    for m in obj._table_.members:
        if not (m.param and m.key) or "[" in m.key:
            continue
        v = scenario_value(s, m.key)
        if v is None:
            continue
        if "_deg" in m.key.rsplit(".", 1)[-1] and m.unit.startswith("rad"):
            v = np.deg2rad(v)
        setattr(obj, m.name, tuple(v) if m.dims else v)
    return obj


def plant_params(s: Scenario) -> PlantParams:
    """The plant struct of a scenario (SI): every keyed member from its key, then the schedule of
    the faults that start in flight."""
    pp = fill_keyed(PlantParams(), s)
    schedule = s.fault_schedule
    pp.n_faults = len(schedule)
    for k, (t, K_u, tau_f) in enumerate(schedule):
        pp.fault_t[k] = t
        pp.fault_K_u[k][:] = K_u
        pp.fault_tau_f[k][:] = tau_f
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

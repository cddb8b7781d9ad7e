"""What the core names once and the binding reads at load: status codes, laws, limits, plants and
the tables of every struct (tt_registry.h)."""

from __future__ import annotations

import ctypes as C
import enum
import keyword
from dataclasses import dataclass
from typing import Any


from ._tables import Member, Table, _lib_path, _read_tables, build_structs, class_name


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
# A run that leaves its attitude envelope (TT_ERR_ENVELOPE) has diverged at a physical bound.
DIVERGED = frozenset({Status.ERR_SINGULAR, Status.ERR_INPUT_NONFINITE, Status.ERR_OUTPUT_NONFINITE,
                      Status.ERR_PLANT_NONFINITE, Status.ERR_ENVELOPE})
#: A vehicle that touches the ground ([world] ground) ends its run: landed or crashed.
GROUNDED = {Status.STOP_LANDED: "landed", Status.STOP_CRASHED: "crashed"}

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


def member_of_key(key: str) -> Member | None:
    """The parameter a scenario key sets ("control.pid.rate_p_1_s"), from the tables; None for a
    key no table names (a key the binding derives, or one of the paper's own blocks)."""
    return _KEYS.get(key)



#: members the binding derives from a key of another member, and the outer loop's inertia
_DERIVED_FIELDS = {"n_nodes": "control.rbf.centers", "mu": "control.rbf.centers", "Theta0": "control.rbf.initial_weight"}


def scenario_field_of(member: str, s: Any = None, params_type: str = "") -> str:
    """The scenario field a member of a core params struct ("kappa", "outer.J") is filled from,
    read from the struct's table (its key)."""
    if member == "outer.J":
        explicit = s is None or s.control.model_inertia_kg_m2 is not None
        return "control.model_inertia_kg_m2" if explicit else "vehicle.inertia_kg_m2"
    table, name = TABLES.get(params_type), member
    if member.startswith("outer."):
        table, name = TABLES["tt_outer_params"], member.removeprefix("outer.")
    row = None if table is None else next((m for m in table.members if m.name == name and m.param and m.key), None)
    if row is not None:
        return row.key + "_" if keyword.iskeyword(row.key.rsplit(".", 1)[-1]) else row.key
    return _DERIVED_FIELDS.get(member, f"control (core member {member})")

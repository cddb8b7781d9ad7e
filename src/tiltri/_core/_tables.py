"""The tables of the core's structs (tt_params.h) as the registry exports them, and the ctypes
structures built from them, checked member by member against the library's layout."""

from __future__ import annotations

import ctypes as C
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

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
                ("hi", C.c_double), ("ends", C.c_int), ("key", C.c_char_p), ("n0_name", C.c_char_p),
                ("n1_name", C.c_char_p)]


class StructInfo(C.Structure):
    _fields_ = [("name", C.c_char_p), ("size", C.c_ulong),
                ("members", C.CFUNCTYPE(C.POINTER(MemberInfo), C.POINTER(C.c_int)))]


#: the ends of an allowed range (tt_params.h)
CLOSED, LO_OPEN, HI_OPEN, OPEN = 0, 1, 2, 3
#: the bound a table writes for "none" (TT_INF)
TABLE_INF = 1e308


class Interval:
    """A real interval such as (0, 1]: the allowed range of a table's member, and a scenario
    key's check with its own message (an unbounded end is open)."""

    def __init__(self, lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False, hi_open: bool = False):
        self.lo, self.hi, self.lo_open, self.hi_open = lo, hi, lo_open, hi_open

    def __str__(self) -> str:
        lo = "-inf" if self.lo == -math.inf else f"{self.lo:g}"
        hi = "inf" if self.hi == math.inf else f"{self.hi:g}"
        return f"{'(' if self.lo_open or self.lo == -math.inf else '['}{lo}, {hi}{')' if self.hi_open or self.hi == math.inf else ']'}"

    def contains(self, x: float) -> bool:
        ok = math.isfinite(x)
        ok = ok and (x > self.lo if self.lo_open else x >= self.lo)
        return ok and (x < self.hi if self.hi_open else x <= self.hi)

    def __call__(self, x: float) -> float:
        if not self.contains(x):
            raise ValueError(f"must be a finite number in {self}")
        return float(x)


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
    dim_names: tuple[str, ...] = ()  #: the dimensions as the table writes them: "3", "TT_VEHICLE_MAX_ROTORS"

    @property
    def count(self) -> int:
        return math.prod(self.dims)

    @property
    def required(self) -> bool:
        """A parameter without a default (TT_REQUIRED): the scenario must give it."""
        return any(math.isnan(x) for x in self.default)

    @property
    def interval(self) -> Interval:
        """The allowed range of every element, in the member's unit."""
        return Interval(self.lo, self.hi, self.ends in (LO_OPEN, OPEN), self.ends in (HI_OPEN, OPEN))

    @property
    def key_scale(self) -> float:
        """The factor from the key's unit to the member's: pi/180 for a key in degrees of a member in
        radians (``phase_deg`` of ``dist_phase`` [rad]), else 1."""
        return math.pi / 180.0 if "_deg" in self.key.rsplit(".", 1)[-1] and self.unit.startswith("rad") else 1.0

    @property
    def key_interval(self) -> Interval:
        """The allowed range in the key's unit."""
        k = self.key_scale
        return Interval(self.lo / k, self.hi / k, self.ends in (LO_OPEN, OPEN), self.ends in (HI_OPEN, OPEN))

    @property
    def items(self) -> bool:
        """An array of items (sized by a capacity such as TT_VEHICLE_MAX_ROTORS), not a vector of 3."""
        return len(self.dims) == 1 and not self.dim_names[0].isdigit()

    @property
    def key_dims(self) -> tuple[int, ...]:
        """The shape of the key's value: the member's element where the key is per item of a list
        (``rotors[].axis`` of ``axis0[rotor][3]``), one value for every element where an array of
        items has a plain key (``servo_rate_limit_deg_s`` of ``rate_max[rotor]``), else the member's."""
        if "[]" in self.key:
            return self.dims[1:]
        return () if self.items else self.dims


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
            names = tuple(x.decode().replace(" ", "") for x in (m.n0_name, m.n1_name))[: len(dims)]
            members.append(Member(m.name.decode(), m.type.decode(), dims, int(m.offset), int(m.size),
                                  m.unit.decode(), m.doc.decode(), bool(m.param), dim_names=names, **extra))
        tables[info.name.decode()] = Table(info.name.decode(), int(info.size), tuple(members))
    return tables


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

"""The value types of scenario files: intervals with their own messages, vectors of 3, the
frozen strict model, and the keys built from the core's parameter tables (tt_params.h)."""

from __future__ import annotations

import keyword
import math
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, create_model

from .. import _core


def _capacity(limit: str, noun: str):
    """A length check against one of the core's capacity limits, with the limit in the message."""
    cap = _core.LIMITS[limit]

    def check(v: tuple) -> tuple:
        if len(v) > cap.value:
            raise ValueError(f"has {len(v)} {noun}; the core holds at most {cap.value} ({cap.what}: {cap.name}, "
                             "docs/scenarios.md)")
        return v

    return AfterValidator(check)


_Interval = _core.Interval  # a real interval with its own message, the tables' ranges too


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


def _unit(v: tuple[float, float, float]) -> tuple[float, float, float]:
    n = math.sqrt(sum(x * x for x in v))
    if not n > 0:
        raise ValueError("must be a non-zero direction")
    return tuple(x / n for x in v)


def _direction_or_zero(v: tuple[float, float, float]) -> tuple[float, float, float]:
    return v if not any(v) else _unit(v)


def _table_field(m: _core.Member) -> tuple[Any, Any]:
    """(annotation, default) of a scenario key from its member's table row: the range, the count
    and the default are the core's (tt_params.h), in the key's unit; no default: required."""
    k = m.key_scale
    item = Annotated[float, AfterValidator(m.key_interval)]
    integer = m.type in ("int", "long", "uint64_t")
    if integer:  # a count, a switch or a seed: an integer in the range (a seed below 2^63)
        item = Annotated[int, Field(ge=int(m.lo) if math.isfinite(m.lo) else None,
                                    le=int(m.hi) if math.isfinite(m.hi) else None,
                                    lt=2**63 if m.type == "uint64_t" else None)]
    required, dims = m.required, m.key_dims
    if not dims:
        return item, (... if required else int(m.default[0]) if integer else float(m.default[0]) / k)
    if dims != (3,):
        raise ImportError(f"a scenario key is a number or 3 of them, not {dims} ({m.key})")
    d = m.default * 3 if len(m.default) == 1 else m.default
    return _vec3(item), (... if required else tuple(float(x) / k for x in d))


def table_fields(section: str, skip: tuple[str, ...] = ()) -> dict[str, tuple[Any, Any]]:
    """The keys of a scenario section that the core's tables set (``"disturbance"``: every
    parameter keyed ``disturbance.KEY``), in table order, as create_model fields; the keys in
    ``skip`` are left to the caller (a key whose scenario form differs from its member's)."""
    fields: dict[str, tuple[Any, Any]] = {}
    for t in _core.TABLES.values():
        for m in t.members:
            if not m.param or m.key.rsplit(".", 1)[0] != section:
                continue
            key = m.key.rsplit(".", 1)[1]
            if key in skip or key in fields or key + "_" in fields:
                continue
            if keyword.iskeyword(key):  # e.g. astsmc's lambda: the attribute is lambda_, the key lambda
                ann, default = _table_field(m)
                fields[key + "_"] = (ann, Field(default, alias=key))
            else:
                fields[key] = _table_field(m)
    return fields


def table_model(name: str, section: str, doc: str, base: type[BaseModel] | None = None,
                first: dict[str, Any] | None = None, skip: tuple[str, ...] = (),
                override: dict[str, Any] | None = None, wrap: dict[str, Any] | None = None,
                order: tuple[str, ...] = (), **extra: Any) -> type[BaseModel]:
    """A section of the scenario built from the core's tables: the ``first`` fields, its keys
    (table_fields, less ``skip``), then the ``extra`` fields a table does not hold. ``override``
    gives a key another form in the file than its member's (a switch as ``true``/``false``, a spin
    as +1 or -1), ``wrap`` adds a validator to a key's (normalising a direction), ``order`` puts
    the keys it names first in that order; ``base`` adds validators and properties."""
    fields = {**(first or {}), **table_fields(section, skip), **extra}
    for key, form in (override or {}).items():
        fields[key] = form
    for key, validator in (wrap or {}).items():
        ann, default = fields[key]
        fields[key] = (Annotated[ann, validator], default)
    fields = {k: fields[k] for k in order} | {k: v for k, v in fields.items() if k not in order}
    return create_model(name, __base__=base or _Model, __module__=__name__, __doc__=doc, **fields)

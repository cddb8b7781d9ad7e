"""A campaign file (docs/campaigns.md), checked: its settings, each ``[[parameter]]`` and its
distribution, and the paths by which a parameter names one number of the base scenario."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from ..controllers import CORE_CONTROLLERS, PAPER_CONTROLLERS, SPEC_FORMS, is_user_spec
from ..scenario import ScenarioError, _as_tuple

__all__ = ["Campaign", "CampaignError", "Parameter", "NAME_PATTERN", "MIN_TRUNCATED_MASS"]

NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9._-]*$"
_NAME_MAX = 100  # characters; far below any file system's limit on one name
MIN_TRUNCATED_MASS = 1e-12  # the least probability a truncated normal's window may hold
# what the draws are made with; a results folder written with another sampler is not resumed
_SAMPLER = "uniform, choice, normal, truncated normal by inverse CDF"


class CampaignError(ScenarioError):
    """A campaign file that cannot be run; names the file, the entry, the value and what is allowed."""


Finite = Annotated[float, Field(allow_inf_nan=False)]


class Parameter(BaseModel):
    """One sampled parameter: ``path`` into the scenario, and its distribution."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    path: str
    distribution: Literal["uniform", "normal", "choice"]
    low: Finite | None = None
    high: Finite | None = None
    mean: Finite | None = None
    std: Finite | None = None
    values: Annotated[tuple[Finite, ...], BeforeValidator(_as_tuple)] | None = None
    relative: bool = False  # the draw multiplies the base scenario's value

    @model_validator(mode="after")
    def _complete(self):
        d = self.distribution
        if d == "uniform":
            if self.low is None or self.high is None or not self.low < self.high:
                raise ValueError("uniform needs low < high")
        elif d == "normal":
            if self.mean is None or self.std is None or not self.std > 0:
                raise ValueError("normal needs mean and std > 0 (low/high optional, to truncate)")
            if self.low is not None and self.high is not None and not self.low < self.high:
                raise ValueError("normal: truncation needs low < high")
        elif not self.values:
            raise ValueError("choice needs a non-empty list of values")
        return self

    @property
    def truncated(self) -> bool:
        return self.distribution == "normal" and (self.low is not None or self.high is not None)

    def _window(self) -> tuple[float, float, bool]:
        """The truncation window in standard units, mirrored (third item) so that it lies mostly
        below zero, where the normal CDF is resolved finely in floating point."""
        a = -math.inf if self.low is None else (self.low - self.mean) / self.std
        b = math.inf if self.high is None else (self.high - self.mean) / self.std
        return (-b, -a, True) if a + b > 0 else (a, b, False)

    def window_mass(self) -> float:
        """The probability that the untruncated normal falls in [low, high]."""
        from scipy.special import log_ndtr

        a, b, _ = self._window()
        la, lb = float(log_ndtr(a)), float(log_ndtr(b))
        q = -math.expm1(la - lb)  # = mass / Phi(b), exact even for a narrow window
        return math.exp(lb + math.log(q)) if q > 0 else 0.0

    def draw(self, rng: np.random.Generator) -> float:
        if self.distribution == "uniform":
            return float(rng.uniform(self.low, self.high))
        if self.distribution == "choice":
            return float(self.values[int(rng.integers(len(self.values)))])
        if not self.truncated:
            return float(rng.normal(self.mean, self.std))
        # u on the generator's grid of 2**-53 in [0, 1); 0 is taken as 2**-53, so that u is in
        # (0, 1) and a window open on one side never gives an infinite value
        return self._inverse_cdf(float(rng.random()) or 2.0**-53)

    def _inverse_cdf(self, u: float) -> float:
        """The truncated normal's quantile at u in (0, 1): one uniform draw, no rejection, in log
        space so that a window far in a tail is drawn as accurately as one around the mean."""
        from scipy.special import log_ndtr, ndtri_exp

        a, b, mirrored = self._window()  # b is finite: a truncated normal has a finite bound
        w = 1.0 - u if mirrored else u  # exact on the 2**-53 grid
        la, lb = float(log_ndtr(a)), float(log_ndtr(b))
        q = -math.expm1(la - lb)
        # Phi(z) = Phi(a) + w (Phi(b) - Phi(a)) = Phi(b) (1 - (1 - w) q)
        z = float(ndtri_exp(lb + math.log1p(-(1.0 - w) * q)))
        z = min(max(z, a), b)
        x = self.mean + self.std * (-z if mirrored else z)
        lo = -math.inf if self.low is None else self.low
        hi = math.inf if self.high is None else self.high
        return min(max(x, lo), hi)

    def extremes(self) -> tuple[float, ...]:
        """The values whose validity proves that every draw is valid."""
        if self.distribution == "uniform":
            return (self.low, self.high)
        if self.distribution == "choice":
            return tuple(self.values)
        big = 1e12  # an unbounded normal: the field must accept any real
        return (-big if self.low is None else self.low, big if self.high is None else self.high)


def _safe_name(name: str) -> str:
    if len(name) > _NAME_MAX or not re.fullmatch(NAME_PATTERN[1:-1], name):
        raise ValueError(f"must be a single folder name matching {NAME_PATTERN} of at most {_NAME_MAX} "
                         "characters (letters, digits, '.', '_', '-'; starting with a letter or a digit)")
    return name


def _known_controller(name: str) -> str:
    """A law of the core, or a user law's spec (resolved once the base scenario is loaded)."""
    if name not in CORE_CONTROLLERS and not is_user_spec(name):
        raise ValueError(f"unknown controller; a user law is written {SPEC_FORMS} "
                         f"(allowed: {', '.join(CORE_CONTROLLERS)})")
    return name


def _distinct(names: tuple[str, ...]) -> tuple[str, ...]:
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"names {', '.join(twice)} more than once; each controller may be listed once")
    return names


class Campaign(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    name: Annotated[str, AfterValidator(_safe_name)] = "campaign"
    description: str = ""
    base: str
    controllers: Annotated[tuple[Annotated[str, AfterValidator(_known_controller)], ...], BeforeValidator(_as_tuple),
                           Field(min_length=1), AfterValidator(_distinct)] = PAPER_CONTROLLERS
    samples: Annotated[int, Field(gt=0)]
    seed: Annotated[int, Field(ge=0)] = 0
    chunk_size: Annotated[int, Field(gt=0)] = 25
    parameter: Annotated[tuple[Parameter, ...], BeforeValidator(_as_tuple)] = ()


_Step = str | int  # a key of a table, or an index into a list


@dataclass(frozen=True)
class _Target:
    """A resolved parameter path: the keys and indices that lead to one number of the scenario
    (a scalar field, an element of a vector field, or a field of one table of a list of tables)."""

    steps: tuple[_Step, ...]
    column: str
    integer: bool = False  # the field holds whole numbers (a rotor or servo index)


_COMPONENT = re.compile(r"([^.\[\]]+)(?:\[([^\]]*)\])?")


def _parse_path(text: str) -> tuple[_Step, ...]:
    """``a.b`` (a number or a vector), ``a.b[i]`` (an element of a vector) or ``a.b[i].c`` (field
    c of table i of a list of tables), as keys and indices; at most one index per component."""
    steps: list[_Step] = []
    for part in text.split("."):
        m = _COMPONENT.fullmatch(part)
        if m is None:
            raise ValueError("empty component" if not part else "malformed component")
        steps.append(m.group(1))
        if m.group(2) is not None:
            if not m.group(2).isdigit():
                raise ValueError("index must be a non-negative integer")
            steps.append(int(m.group(2)))
    return tuple(steps)


def _show_steps(steps: tuple[_Step, ...]) -> str:
    return "".join(f"[{s}]" if isinstance(s, int) else ("." if k else "") + s for k, s in enumerate(steps))


class _NoElement(LookupError):
    """A path indexes past the end of a list of tables."""

    def __init__(self, where: tuple[_Step, ...], items: Any):
        super().__init__(_show_steps(where))
        self.where, self.items = where, items


def _get(d: Any, steps: tuple[_Step, ...]) -> Any:
    for k, s in enumerate(steps):
        if isinstance(s, int):
            if not isinstance(d, (list, tuple)):
                raise KeyError(s)
            if s >= len(d):
                if k + 1 < len(steps) and all(isinstance(e, dict) for e in d):  # a table's field
                    raise _NoElement(steps[:k], d)
                raise IndexError(s)
        elif not isinstance(d, dict) or s not in d:
            raise KeyError(s)
        d = d[s]
    return d


def _put(node: Any, steps: tuple[_Step, ...], value: Any) -> Any:
    """``node`` with the entry at ``steps`` set to ``value``: tables are changed in place, a
    tuple on the way is replaced by a list."""
    if not steps:
        return value
    head, rest = steps[0], steps[1:]
    if isinstance(node, dict):
        node[head] = _put(node[head], rest, value)
        return node
    seq = list(node)
    seq[head] = _put(seq[head], rest, value)
    return seq

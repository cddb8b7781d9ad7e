"""Monte Carlo robustness campaigns over fault and disturbance envelopes.

A campaign file names a base scenario, the controllers, a sample count, a seed and
a distribution for any scenario parameter: a number, an element of a numeric vector, or a field
of one table of a list of tables (``vehicle.faults[0].effectiveness``). Each sample draws its
parameters from ``numpy.random.default_rng([seed, sample])``, so a sample's values depend on
nothing but the file: not on the number of workers, the chunking or the order of completion.

Loading a campaign checks the file and then draws and validates every sample's scenario,
so that nothing it holds can stop a run half-way.

Work is cut into chunks of consecutive samples; each finished chunk is written as one
Parquet file, atomically, under ``OUT/results/``. Running the same command again skips
the chunks already on disk, so a campaign killed half-way completes with no row lost
and none duplicated. Chunks run on local processes (default; they never outlive the
process that started them) or on a Dask distributed cluster (``scheduler="tcp://HOST:PORT"``).

The file format is documented in docs/campaigns.md.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import multiprocessing
import os
import re
import signal
import sys
import threading
import time
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Iterator, Literal

import numpy as np
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from ._io import atomic_path, write_text
from .controllers import CORE_CONTROLLERS, PAPER_CONTROLLERS, SPEC_FORMS, ControllerError, is_user_spec, \
    load_controller, spec_file
from .metrics import METRIC_NAMES, RESPONSE_METRIC_NAMES
from .scenario import Scenario, ScenarioError, _as_tuple, parse_scenario, read_toml, validate
from .simulate import run_metrics

__all__ = ["Campaign", "CampaignError", "load_campaign", "load_envelope", "run_campaign", "read_results", "saved_samples",
           "summarize", "min_effectiveness"]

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


def _is_integer(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _whole(x: float) -> float | int:
    """x as an int when it is a whole number (a choice's values are stored as floats)."""
    return int(x) if float(x).is_integer() else x


def _is_real(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _describe(x: Any) -> str:
    """What a scenario entry is, for a message saying why it cannot be sampled."""
    if isinstance(x, bool):
        return "a boolean"
    if isinstance(x, str):
        return "a string"
    if x is None:
        return "not set in the base scenario"
    if isinstance(x, dict):
        return "a table"
    if isinstance(x, (list, tuple)):
        if not x:
            return "an empty list"
        if all(isinstance(e, dict) for e in x):
            return "a list of tables"
        if all(isinstance(e, (list, tuple)) for e in x):
            return "a list of lists"
        if all(map(_is_real, x)):
            return "a list of numbers"
        return "a list that is not all numbers"
    return f"a {type(x).__name__}"


_MUST = "must name a number or an element of a numeric vector of the base scenario"


def _tables(x: Any) -> bool:
    return isinstance(x, (list, tuple)) and len(x) > 0 and all(isinstance(e, dict) for e in x)


def _field_hint(table: dict, prefix: str) -> str:
    """How to name one number of a table: ``, or a field of one table of a list of tables, such as P.KEY``."""
    key = next((k for k, v in table.items() if _is_real(v)), "KEY")
    return f", or a field of one table of a list of tables, such as {prefix}.{key}"


def sample_seed(seed: int, i: int) -> int:
    """The sensor-noise seed of sample i of a campaign seeded ``seed``: drawn from [seed, i] (as the
    sample's parameters are), so it depends on nothing but the file and the sample index."""
    return int(np.random.SeedSequence([seed, i]).generate_state(1, np.uint64)[0] >> np.uint64(1))


class Plan:
    """A validated campaign: its base scenario as data, the resolved parameters, the chunks.

    Building it checks everything a run would: each parameter names a number (an element of a
    numeric vector, or a field of one table of a list of tables) of the base scenario, no value
    is sampled twice, an integer field is drawn from whole numbers, each distribution's
    extremes are valid values, and then every sample's scenario, drawn and validated in full.
    """

    def __init__(self, campaign: Campaign, base: dict, source: str, digest: str):
        self.campaign, self.source, self.digest = campaign, source, digest
        self.base = base
        #: where the user laws' relative paths and modules are looked for: the campaign file's folder
        self.law_dir = str(Path(source).resolve().parent)
        self.targets: list[tuple[Parameter, list[_Target]]] = []
        if not campaign.parameter:
            raise CampaignError(source, "parameter", None,
                                "at least one [[parameter]] table is required: without one every sample is the "
                                "same scenario (run a single scenario with `tiltri run`)")
        owner: dict[tuple[_Step, ...], int] = {}
        for k, par in enumerate(campaign.parameter):
            entry = f"parameter[{k}] ({par.path})"
            targets = self._resolve(par, entry)
            if par.relative:
                for t in targets:
                    if self._base_value(t) == 0:
                        raise CampaignError(source, entry, par.path, f"relative: the base value of {t.column} is 0, "
                                            "so every draw would leave it 0; sample it absolutely")
            if par.truncated:
                mass = par.window_mass()
                if not mass >= MIN_TRUNCATED_MASS:
                    window = (-math.inf if par.low is None else par.low, math.inf if par.high is None else par.high)
                    raise CampaignError(source, entry, window,
                                        f"normal(mean {par.mean:g}, std {par.std:g}) falls in the truncation "
                                        f"window [low, high] with probability {mass:.3g}; at least "
                                        f"{MIN_TRUNCATED_MASS:g} is required (widen the window or move the mean)")
            self._check_integers(par, targets, entry)
            self._check_range(par, targets, entry)
            for t in targets:
                j = owner.setdefault(t.steps, k)
                if j != k:
                    raise CampaignError(source, entry, par.path, f"samples {t.column}, which parameter[{j}] "
                                        f"({campaign.parameter[j].path}) samples already; sample each value once")
            self.targets.append((par, targets))
        self._check_samples()

    def _resolve(self, par: Parameter, entry: str) -> list[_Target]:
        """The scalar fields a parameter path names: only numbers of the base scenario can be sampled."""
        try:
            steps = _parse_path(par.path)
            keys, index = (steps[:-1], steps[-1]) if isinstance(steps[-1], int) else (steps, None)
            current = _get(self.base, keys)
        except _NoElement as gap:
            n, where = len(gap.items), _show_steps(gap.where)
            has = f"{where} is an empty list" if not n else f"{where} has {n} table{'s' * (n > 1)}, [0] to [{n - 1}]"
            raise CampaignError(self.source, entry, par.path,
                                f"{_MUST}, or a field of one table of a list of tables; {has} (a campaign samples "
                                "the fields of the base scenario's tables; it adds none)") from None
        except (KeyError, IndexError, ValueError):
            raise CampaignError(self.source, entry, par.path, "is not a parameter of the base scenario") from None

        def target(at: tuple[_Step, ...], column: str) -> _Target:
            return _Target(at, column, _is_integer(_get(self.base, at)))

        vector = isinstance(current, (list, tuple)) and len(current) > 0 and all(map(_is_real, current))
        if index is None and _is_real(current):
            return [target(keys, par.path)]
        if vector and index is None:
            return [target(keys + (i,), f"{par.path}[{i}]") for i in range(len(current))]
        if vector and index < len(current):
            return [target(steps, par.path)]
        must = _MUST
        if vector:
            why = f"it has {len(current)} elements, [0] to [{len(current) - 1}]"
        elif index is not None and isinstance(current, (list, tuple)) and index < len(current):
            why = f"that element is {_describe(current[index])}"
            if isinstance(current[index], dict):
                must += _field_hint(current[index], par.path)
        elif index is not None and _is_real(current):
            why = f"{_show_steps(keys)} is a number, not a vector"
        else:
            why = f"it is {_describe(current)}"
            if _tables(current) and index is None:
                must += _field_hint(current[0], f"{par.path}[0]")
        raise CampaignError(self.source, entry, par.path, f"{must}; {why}")

    @property
    def columns(self) -> list[str]:
        return [t.column for _, targets in self.targets for t in targets]

    @property
    def integer_columns(self) -> list[str]:
        """The columns of integer fields (a rotor or servo index): whole numbers, stored as int64."""
        return [t.column for _, targets in self.targets for t in targets if t.integer]

    def _base_value(self, t: _Target) -> float:
        return _get(self.base, t.steps)

    def _value(self, par: Parameter, t: _Target, draw: float) -> float | int:
        value = self._base_value(t) * draw if par.relative else draw
        return int(value) if t.integer else value  # whole: checked by _check_integers

    def _apply(self, d: dict, t: _Target, value: float) -> None:
        _put(d, t.steps, value)

    def _integer_values(self, t: _Target) -> str:
        """What an integer field accepts, for a message: the valid indices of a fault's rotor or servo."""
        s = t.steps
        if len(s) == 4 and s[:2] == ("vehicle", "faults") and s[3] in ("rotor", "servo"):
            rotors = (self.base["vehicle"].get("airframe") or {}).get("rotors") or ()
            if s[3] == "rotor":
                what, ok = "a rotor index", list(range(len(rotors)))
            else:
                what, ok = "the index of a rotor with a tilt servo", [i for i, r in enumerate(rotors)
                                                                      if any(r.get("hinge") or ())]
            listed = ", ".join(map(str, ok)) if ok else "none on this airframe"
            return f"{t.column} is {what} (allowed: {listed})"
        return f"{t.column} takes whole numbers"

    def _check_integers(self, par: Parameter, targets: list[_Target], entry: str) -> None:
        """An integer field (a rotor or servo index) is drawn from whole numbers: ``choice`` only."""
        for t in targets:
            if not t.integer:
                continue
            if par.distribution != "choice":
                raise CampaignError(self.source, entry, par.distribution,
                                    f"{self._integer_values(t)}: draw it with distribution = \"choice\" and "
                                    "whole-number values")
            for x in par.values:
                value = self._base_value(t) * x if par.relative else x
                if not float(value).is_integer():
                    gives = f"relative choice value {x:g} gives {value:g}, not" if par.relative else \
                        f"choice value {x:g} is not"
                    raise CampaignError(self.source, entry, _whole(x),
                                        f"{gives} a whole number; {self._integer_values(t)}")

    def _draw_of(self, i: int, par: Parameter, targets: list[_Target], t: _Target) -> float | int:
        """Sample i's value of target t of ``par`` (the parameter being checked, not yet in self.targets)."""
        rng = np.random.default_rng([self.campaign.seed, i])
        for p, ts in [*self.targets, (par, targets)]:
            for u in ts:
                v = self._value(p, u, p.draw(rng))
                if u is t:
                    return v
        raise AssertionError("target not found")

    def _check_range(self, par: Parameter, targets: list[_Target], entry: str) -> None:
        for t in targets:
            for x in par.extremes():
                d = copy.deepcopy(self.base)
                value = self._value(par, t, x)
                self._apply(d, t, value)
                try:
                    with warnings.catch_warnings():  # the samples' own warnings are reported
                        warnings.simplefilter("ignore")
                        parse_scenario(d, self.source)
                except ScenarioError as err:
                    what = "relative draw" if par.relative else par.distribution
                    drawn = ""
                    if par.distribution == "choice":  # a value of a choice is drawn exactly: name who draws it
                        i = next((i for i in range(self.campaign.samples)
                                  if self._draw_of(i, par, targets, t) == value), None)
                        drawn = "" if i is None else f" (first drawn by sample {i})"
                    sep = ", which " if err.allowed.startswith("must") else ": "
                    raise CampaignError(self.source, entry, _whole(x) if t.integer else x,
                                        f"{what} reaches {value:g} for {err.field}{drawn}{sep}{err.allowed}") from None

    def _check_samples(self) -> None:
        """Draw and validate every sample's scenario (no simulation). A warning is reported once
        per field, for the first sample that gives it, with the number of samples that do."""
        n = self.campaign.samples
        first: dict[tuple, list] = {}
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            for i in range(n):
                self.sample(i)
                for w in caught:
                    key = (w.category, getattr(w.message, "field", str(w.message)))
                    first.setdefault(key, [i, w.message, 0])[2] += 1
                caught.clear()
        for i, message, count in first.values():
            warnings.warn(self._sample_warning(message, i, f"{count} of {n} samples"), stacklevel=4)

    def _sample_warning(self, message: Warning, i: int, share: str) -> Warning:
        try:  # a ScenarioWarning: the same fields, named as a campaign error is
            return type(message)(self.source, f"sample {i}: {message.field}", message.value,
                                 f"{message.note} ({share})")
        except (AttributeError, TypeError):
            return UserWarning(f"{self.source}: sample {i}: {message} ({share})")

    def sample(self, i: int) -> tuple[dict[str, float], Scenario]:
        """Sample i: its drawn values by column, and the scenario it defines.

        Raises :class:`CampaignError` naming the sample (``sample 3: simulation.duration_s``)
        when the drawn scenario is not valid.
        """
        values, d = self._drawn(np.random.default_rng([self.campaign.seed, i]))
        d["name"] = f"{self.campaign.name}#{i}"
        if isinstance(d.get("sensors"), dict) and "sensors.seed" not in values:
            d["sensors"]["seed"] = sample_seed(self.campaign.seed, i)  # each sample's own noise
        try:  # the scenario's source names the sample in any error its run may raise
            return values, parse_scenario(d, f"{self.source} sample {i}")
        except ScenarioError as err:
            raise CampaignError(self.source, f"sample {i}: {err.field}", err.value, err.allowed) from None

    def _drawn(self, rng: np.random.Generator) -> tuple[dict[str, float], dict]:
        """Every parameter drawn from rng, in the file's order: the values by column, and the base
        scenario (as data) with them applied."""
        d = copy.deepcopy(self.base)
        values: dict[str, float] = {}
        for par, targets in self.targets:
            for t in targets:
                v = self._value(par, t, par.draw(rng))
                self._apply(d, t, v)
                values[t.column] = v
        return values, d

    def draw(self, rng: np.random.Generator, name: str | None = None) -> tuple[dict[str, float], Scenario]:
        """One scenario of the envelope drawn from ``rng`` (a sample of a campaign draws the same way
        from ``default_rng([seed, sample])``): its values by column, and the scenario. Raises
        :class:`CampaignError` when the drawn scenario is not valid."""
        values, d = self._drawn(rng)
        d["name"] = name or f"{self.campaign.name}#drawn"
        try:
            return values, parse_scenario(d, f"{self.source} (drawn)")
        except ScenarioError as err:
            raise CampaignError(self.source, f"drawn scenario: {err.field}", err.value, err.allowed) from None

    def law(self, name: str, scenario: Scenario):
        """Controller ``name`` of the file for one sample's scenario: a core law's name as it is, a
        user law loaded by its spec (in the process that runs it: a worker imports the module or
        opens the library itself, nothing compiled travels)."""
        return name if name in CORE_CONTROLLERS else load_controller(name, scenario, base=self.law_dir)

    def chunks(self) -> list[range]:
        n, cs = self.campaign.samples, self.campaign.chunk_size
        return [range(a, min(a + cs, n)) for a in range(0, n, cs)]


def _base_data(scenario: Scenario) -> dict:
    """A base scenario as the data a campaign draws into."""
    base = scenario.model_dump(mode="python")
    # the laws keep the base scenario's model inertia when the vehicle's inertia is sampled
    base["control"]["model_inertia_kg_m2"] = list(scenario.model_inertia)
    return base


def load_envelope(path: str | Path, base: Scenario | None = None) -> Plan:
    """The envelope of a campaign file, for drawing scenarios one at a time (:meth:`Plan.draw`,
    the per-episode sampling of ``tiltri.gym``): its ``[[parameter]]`` entries over ``base``
    (default: the file's own base scenario). The file is checked as :func:`load_campaign` checks
    it, against that base; its sample count, controllers and seed are not used."""
    plan = load_campaign(path, samples=1)
    if base is None:
        return plan
    data = _base_data(base)
    return Plan(plan.campaign, data, plan.source, hashlib.sha256(json.dumps(
        [plan.campaign.model_dump(mode="json"), data, _SAMPLER], sort_keys=True, default=str).encode()).hexdigest())


def load_campaign(path: str | Path, samples: int | None = None, seed: int | None = None) -> Plan:
    """Read and validate a campaign file (and its base scenario) before any run.

    ``samples`` and ``seed`` override the file's count and seed. Raises :class:`CampaignError`.
    """
    path = Path(path)
    source = str(path)
    try:
        raw = read_toml(path)
    except ScenarioError as err:
        raise CampaignError(err.source, err.field, err.value, err.allowed) from None
    if samples is not None:
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise CampaignError(source, "--samples", samples, "must be a positive integer")
        raw["samples"] = samples
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise CampaignError(source, "seed", seed, "must be an integer >= 0")
        raw["seed"] = seed
    campaign = validate(Campaign, raw, source, CampaignError)
    base_path = (path.parent / campaign.base).resolve()
    try:
        base_scenario = parse_scenario(read_toml(base_path), str(base_path))
    except ScenarioError as err:
        raise CampaignError(source, "base", campaign.base, f"is not a valid scenario: {err}") from None
    base = _base_data(base_scenario)
    laws = _user_law_files(campaign, base_scenario, source, path.resolve().parent)
    what = [campaign.model_dump(mode="json"), base, _SAMPLER] + ([laws] if laws else [])  # core laws only: as before
    digest = hashlib.sha256(json.dumps(what, sort_keys=True, default=str).encode()).hexdigest()
    return Plan(campaign, base, source, digest)


def _user_law_files(campaign: Campaign, scenario: Scenario, source: str, folder: Path) -> dict[str, str]:
    return user_law_files(campaign.controllers, scenario, source, folder, "controllers", CampaignError)


def user_law_files(names, scenario: Scenario, source: str, folder: Path, field: str,
                   error: type[CampaignError] = CampaignError) -> dict[str, str]:
    """Load every user law of ``names`` once, on ``scenario``, so that a spec that does not resolve
    stops a campaign or a contest before its first run (``error`` naming ``field[k]``); returns the
    SHA-256 of each law's file (results are resumed only with the same code)."""
    digests = {}
    for k, name in enumerate(names):
        if name in CORE_CONTROLLERS:
            continue
        try:
            load_controller(name, scenario, base=folder)
            file = spec_file(name, folder)
        except ControllerError as err:
            raise error(source, f"{field}[{k}]", name, err.allowed) from None
        digests[name] = hashlib.sha256(file.read_bytes()).hexdigest() if file is not None and file.is_file() else ""
    return digests


# ---- running -------------------------------------------------------------------------------

def min_effectiveness(scenario: Scenario) -> float:
    """The smallest actuator effectiveness a scenario reaches, in-flight faults included: on the
    paper's plant the smallest K_u, on a rotor-level vehicle the smallest rotor eta of its fault
    schedule (1.0 when healthy; servo faults leave it unchanged)."""
    if scenario.plant == "vehicle":
        return min([1.0, *(e for _, eta, _, _ in scenario.vehicle.fault_schedule for e in eta)])
    return min([*scenario.actuator_fault.effectiveness, *(k for _, K, _ in scenario.fault_schedule for k in K)])


def run_chunk(plan: Plan, samples: range) -> list[dict]:
    """Every controller on every sample of one chunk; one row per (sample, controller)."""
    rows = []
    for i in samples:
        with warnings.catch_warnings():  # reported once, when the campaign was loaded
            warnings.simplefilter("ignore")
            values, scenario = plan.sample(i)
        k_min = min_effectiveness(scenario)
        for name in plan.campaign.controllers:
            try:
                metrics, status, t_stop, reason = run_metrics(scenario, plan.law(name, scenario))
            except ScenarioError as err:  # e.g. a core check: named by sample, and picklable
                raise CampaignError(plan.source, f"sample {i}: {err.field}", err.value,
                                    f"{err.allowed} ({name})") from None
            rows.append({"sample": i, "controller": name, **values, **metrics.as_dict(), "status": status,
                         "t_stop": t_stop, "reason": reason, "min_effectiveness": k_min})
    return rows


def _table(rows: list[dict], columns: list[str], integer: list[str] = ()):
    import pyarrow as pa

    fields = [pa.field("sample", pa.int64()), pa.field("controller", pa.string())]
    fields += [pa.field(c, pa.int64() if c in integer else pa.float64()) for c in columns]
    fields += [pa.field(m, pa.float64()) for m in METRIC_NAMES + RESPONSE_METRIC_NAMES]
    fields += [pa.field("status", pa.string()), pa.field("t_stop", pa.float64()), pa.field("reason", pa.string()),
               pa.field("min_effectiveness", pa.float64())]
    schema = pa.schema(fields)
    return pa.Table.from_pylist(rows, schema=schema)


def _chunk_path(out: Path, k: int) -> Path:
    return out / "results" / f"chunk-{k:06d}.parquet"


def _write_chunk(out: Path, k: int, rows: list[dict], columns: list[str], integer: list[str] = ()) -> None:
    import pyarrow.parquet as pq

    with atomic_path(_chunk_path(out, k)) as tmp:
        pq.write_table(_table(rows, columns, integer), tmp)


def _check_manifest(plan: Plan, out: Path) -> None:
    manifest = out / "manifest.json"
    want = {"campaign": plan.campaign.name, "digest": plan.digest, "samples": plan.campaign.samples,
            "chunk_size": plan.campaign.chunk_size, "seed": plan.campaign.seed,
            "metrics": list(METRIC_NAMES + RESPONSE_METRIC_NAMES)}  # the chunks' columns: all alike, or refused
    if manifest.exists():
        have = json.loads(manifest.read_text())
        if have != want:
            why = "file, samples or chunking changed" if {k: have.get(k) for k in want if k != "metrics"} != \
                {k: v for k, v in want.items() if k != "metrics"} else "written by a tiltri with other metric columns"
            raise CampaignError(plan.source, "--out", str(out),
                                f"holds results of a different campaign ({why}); choose another --out or remove it")
    else:
        write_text(manifest, json.dumps(want, indent=2) + "\n")


class _Progress:
    """A rich progress bar on a terminal; plain log lines otherwise."""

    def __init__(self, total: int, done: int, stream=sys.stderr):
        self.total, self.done, self.t0, self.stream = total, done, time.monotonic(), stream
        self.start_done, self.last_log = done, 0.0
        self.bar = None
        if stream.isatty():
            from rich.console import Console
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn)

            self.bar = Progress(TextColumn("campaign"), BarColumn(), MofNCompleteColumn(),
                                TextColumn("{task.fields[rate]:.0f} runs/s"), TimeRemainingColumn(),
                                console=Console(file=stream))
            self.bar.start()
            self.task = self.bar.add_task("runs", total=total, completed=done, rate=0.0)

    def advance(self, n: int) -> None:
        self.done += n
        elapsed = max(time.monotonic() - self.t0, 1e-9)
        rate = (self.done - self.start_done) / elapsed
        if self.bar is not None:
            self.bar.update(self.task, completed=self.done, rate=rate)
        elif time.monotonic() - self.last_log > 2.0 or self.done == self.total:
            left = (self.total - self.done) / rate if rate > 0 else float("inf")
            # one write, newline included: an interrupt cannot leave half a line behind
            self.stream.write(f"campaign: {self.done}/{self.total} runs, {rate:.0f} runs/s, {left:.0f} s left\n")
            self.stream.flush()
            self.last_log = time.monotonic()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


_PR_SET_PDEATHSIG = 1  # linux/prctl.h
_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


def _die_with(parent: int, pdeathsig: bool = True) -> None:
    """Make this process exit when ``parent`` (the pid of its parent) exits.

    On Linux the kernel sends SIGKILL at the parent's death (``prctl(PR_SET_PDEATHSIG)``; strictly,
    when the parent's thread that started this process ends: here the one that runs the
    campaign and waits for its pool); the parent may have died before that took effect, so the
    parent pid is checked after it. A thread that watches the parent pid is the fallback
    everywhere: an orphan is re-parented, and its parent pid changes.
    """
    if pdeathsig and sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.2)
        os._exit(1)

    threading.Thread(target=watch, name="tiltri-parent-watch", daemon=True).start()


def _worker_init(parent: int) -> None:
    """Start of each local worker: die with the driver, and leave Ctrl-C to it.

    A terminal sends SIGINT to the whole process group; the driver stops the workers itself,
    so a worker ignores SIGINT (and prints no traceback), and SIGTERM simply ends it (a
    handler the driver installed is not the worker's). It was started with both blocked (see
    :func:`_local_map`) so that neither reaches it before this.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)
    _die_with(parent)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now: queued chunks are dropped, running ones killed (they are not on disk,
    so the next run does them again)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # the executor's own processes
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.kill()
    for p in procs:
        p.join(timeout=5)


def parallel_map(fn, shared: Any, tasks: list[tuple[int, Any]], workers: int | None = None,
                 scheduler: str | None = None, key: str = "tiltri") -> Iterator[tuple[int, Any]]:
    """The campaign engine: ``fn(shared, task)`` for every ``(k, task)`` of ``tasks``, on local worker
    processes (``workers``, default one per CPU) or on the Dask cluster at ``scheduler``; yields
    ``(k, result)`` in order of completion. ``shared`` goes to every worker once (Dask: scattered).
    Local workers never outlive the calling process; closing the generator (an interrupt, a failed
    task) stops them at once. Campaigns, tunings and contests all run through it."""
    if scheduler:
        return _dask_map(fn, shared, tasks, scheduler, key)
    return _local_map(fn, shared, tasks, workers or os.cpu_count() or 1)


def _local_map(fn, shared: Any, todo: list[tuple[int, Any]], workers: int) -> Iterator[tuple[int, Any]]:
    if workers == 1:
        for k, task in todo:
            yield k, fn(shared, task)
        return
    # workers are children of this process (fork on Linux, spawn elsewhere), so that they can
    # watch it; they start with SIGINT and SIGTERM blocked, until their initializer has run
    context = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_worker_init,
                               initargs=(os.getpid(),))
    try:
        masked = hasattr(signal, "pthread_sigmask")
        if masked:
            old = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
        try:
            futures = {pool.submit(fn, shared, task): k for k, task in todo}  # starts the workers
        finally:
            if masked:
                signal.pthread_sigmask(signal.SIG_SETMASK, old)
        for fut in as_completed(futures):
            yield futures[fut], fut.result()
    except BaseException:  # Ctrl-C, SIGTERM, a failed task, or the consumer closing this generator
        _stop_pool(pool)
        raise
    pool.shutdown()


def _dask_map(fn, shared: Any, todo: list[tuple[int, Any]], scheduler: str, key: str) -> Iterator[tuple[int, Any]]:
    from distributed import Client, as_completed as dask_completed

    with Client(scheduler, timeout="30s") as client:
        shared_f = client.scatter(shared, broadcast=True)
        futures = [client.submit(fn, shared_f, task, key=f"{key}-{k}", pure=False) for k, task in todo]
        index = {f.key: k for f, (k, _) in zip(futures, todo, strict=True)}
        for fut in dask_completed(futures):
            yield index[fut.key], fut.result()


def run_campaign(plan: Plan, out: str | Path, workers: int | None = None, scheduler: str | None = None,
                 progress: bool = True, report: bool = True) -> Path:
    """Run (or finish) a campaign; returns the output folder.

    Writes ``results/chunk-*.parquet`` (one file per chunk, atomically), then, with
    ``report``, ``summary.csv`` and the plots. Chunks already on disk are not run again.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _check_manifest(plan, out)
    for stale in (out / "results").glob(".chunk-*"):  # a write cut short by a kill: never renamed
        stale.unlink(missing_ok=True)
    chunks = plan.chunks()
    todo = [(k, c) for k, c in enumerate(chunks) if not _chunk_path(out, k).exists()]
    per_sample = len(plan.campaign.controllers)
    total = plan.campaign.samples * per_sample
    done = total - sum(len(c) for _, c in todo) * per_sample
    bar = _Progress(total, done) if progress else None
    stream = parallel_map(run_chunk, plan, todo, workers, scheduler, key=f"tiltri-{plan.digest[:12]}-chunk")
    try:
        for k, rows in stream:
            _write_chunk(out, k, rows, plan.columns, plan.integer_columns)
            if bar:
                bar.advance(len(rows))
    finally:
        stream.close()  # on an interrupt: stops the workers now, not when the generator is collected
        if bar:
            bar.close()
    if report:
        table = read_results(out)
        write_text(out / "summary.csv", summarize(table))
        _plots(table, out)
    return out


def saved_samples(plan: Plan, out: str | Path) -> int:
    """How many of the plan's samples have their results on disk under ``out``."""
    return sum(len(c) for k, c in enumerate(plan.chunks()) if _chunk_path(Path(out), k).exists())


def controller_order(names) -> list[str]:
    """The controllers of a campaign's rows in the order its tables use: the core's laws in
    registry order, then the user laws in the order they first appear."""
    seen = list(dict.fromkeys(names))
    return [c for c in CORE_CONTROLLERS if c in seen] + [c for c in seen if c not in CORE_CONTROLLERS]


def read_results(out: str | Path):
    """The whole campaign as one pyarrow Table, sorted by sample then controller order."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = sorted((Path(out) / "results").glob("chunk-*.parquet"))
    if not files:
        raise FileNotFoundError(f"{out}: no results")
    table = pa.concat_tables([pq.read_table(f) for f in files])
    order = {c: i for i, c in enumerate(controller_order(table.column("controller").to_pylist()))}
    rank = np.array([order[c] for c in table.column("controller").to_pylist()])
    idx = np.lexsort((rank, table.column("sample").to_numpy()))
    return table.take(pa.array(idx))


SUMMARY_COLUMNS = ("controller", "runs", "success_rate", "ise_median_rad2s", "ise_p95_rad2s", "ise_worst_rad2s",
                   "chattering_median")


def summarize(table) -> str:
    """summary.csv: per controller, success rate and ISE statistics over the completed runs."""
    from .study import metrics_table_csv

    rows = []
    controllers = table.column("controller").to_numpy(zero_copy_only=False)
    status = table.column("status").to_numpy(zero_copy_only=False)
    ise_all = table.column("ise_rad2s").to_numpy()
    chat_all = table.column("chattering").to_numpy()
    for name in controller_order(controllers):
        mine = controllers == name
        ok = mine & (status == "completed")
        ise, chat = ise_all[ok], chat_all[ok]
        stat = (lambda f, x: float(f(x)) if len(x) else float("nan"))
        rows.append({"controller": name, "runs": int(mine.sum()), "success_rate": float(ok.sum() / mine.sum()),
                     "ise_median_rad2s": stat(np.median, ise), "ise_p95_rad2s": stat(lambda x: np.percentile(x, 95), ise),
                     "ise_worst_rad2s": stat(np.max, ise), "chattering_median": stat(np.median, chat)})
    return metrics_table_csv(rows, SUMMARY_COLUMNS)


def _plots(table, out: Path) -> None:
    from . import plots

    plots.save(plots.campaign_cdf_figure(table), out, "ise_cdf")
    plots.save(plots.campaign_min_effectiveness_figure(table), out, "ise_vs_min_effectiveness")

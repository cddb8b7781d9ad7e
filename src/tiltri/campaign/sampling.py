"""A campaign's plan: the parameters resolved against the base scenario, every sample's scenario
drawn from ``numpy.random.default_rng([seed, sample])`` and validated before any run, and the
chunks of consecutive samples the runs are cut into."""

from __future__ import annotations

import copy
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..controllers import CORE_CONTROLLERS, load_controller
from ..scenario import Scenario, ScenarioError, parse_scenario
from .config import MIN_TRUNCATED_MASS, Campaign, CampaignError, Parameter, _get, _NoElement, _parse_path, _put, \
    _show_steps, _Step, _Target

__all__ = ["Plan", "sample_seed"]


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

"""Tuning every law with the same budget: CMA-ES over each law's gains, in log scale.

A contest file (docs/contest.md) names the laws, the training and test scenarios, the
evaluation budget, the effort weights w and, per law, the gains to tune with their bounds.
For each law and each w, one CMA-ES (pycma, ask/tell) minimises

    J(gains) = mean over the training scenarios of min(ISE [deg^2 s] + w * energy [N^2 m^2 s], F)

where a run that diverges or stops counts as F (2 - t_stop / duration), between F, the
contest's ``failure_value``, and 2 F: worse than any run that completed. One evaluation is one
candidate gain set on every training scenario; each law gets ``budget`` evaluations per w, in
whole generations of pycma's population size.

The search runs in the unit box: gain g_k = lo_k (hi_k / lo_k)^x_k with x_k in [0, 1], starting
from the law's gains in the first training scenario (clipped into the bounds), with step
``sigma0``. Every CMA-ES draws from its own generator seeded by [seed, law, w], and all
tunings advance one generation at a time together, their candidates evaluated in parallel by
the campaign engine (:func:`tiltri.campaign.parallel_map`): the gains found depend on the file
and its seed only, not on the number of workers or the order in which runs complete. After
every generation the state of every tuning is written atomically; a killed tuning resumes
from its last finished generation and ends exactly as an uninterrupted one.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import pickle
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from . import _core
from ._io import atomic_path, json_text, write_text
from .campaign.config import (CampaignError, _distinct, _get, _known_controller, _parse_path, _put, _safe_name,
                              _show_steps)
from .campaign.engine import parallel_map
from .campaign.loading import _base_data, load_campaign, user_law_files
from .controllers import CORE_CONTROLLERS, load_controller
from .scenario import ScenarioError, _as_tuple, parse_scenario, read_toml, recording_reads, validate
from .simulate import run_metrics, run_metrics_many

__all__ = ["ContestError", "ContestFile", "Contest", "load_contest", "tune", "cma_minimize", "read_tuned"]

TUNED_FILE = "tuned.json"
STATE_FILE = "tune-state.pkl"


class ContestError(CampaignError):
    """A contest file that cannot be used (names the file, the field, the value, what is allowed)."""


class Source(BaseModel):
    """One entry of ``train`` or ``test``: a scenario file, or draws from a campaign envelope."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    scenario: str | None = None
    campaign: str | None = None
    samples: Annotated[int, Field(gt=0)] | None = None  #: draws from the envelope
    seed: Annotated[int, Field(ge=0)] | None = None     #: replaces the envelope's seed
    first: Annotated[int, Field(ge=0)] = 0              #: index of the first draw

    @model_validator(mode="after")
    def _one_kind(self):
        if (self.scenario is None) == (self.campaign is None):
            raise ValueError("give exactly one of scenario = FILE or campaign = FILE")
        if self.scenario is not None and (self.samples is not None or self.seed is not None or self.first):
            raise ValueError("samples, seed and first apply to a campaign envelope only")
        if self.campaign is not None and self.samples is None:
            raise ValueError("a campaign entry needs samples = N (how many draws)")
        return self


def _weights(w: tuple[float, ...]) -> tuple[float, ...]:
    if any(not (math.isfinite(x) and x >= 0) for x in w):
        raise ValueError("every effort weight must be a finite number >= 0")
    if len(set(w)) != len(w):
        raise ValueError("effort weights must be distinct")
    return w


_Real = Annotated[float, BeforeValidator(lambda v: float(v) if isinstance(v, int) and not isinstance(v, bool) else v)]


class ContestFile(BaseModel):
    """The keys of a contest file (docs/contest.md)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    name: Annotated[str, AfterValidator(_safe_name)] = "contest"
    description: str = ""
    laws: Annotated[tuple[Annotated[str, AfterValidator(_known_controller)], ...], BeforeValidator(_as_tuple),
                    Field(min_length=1), AfterValidator(_distinct)]
    train: Annotated[tuple[Source, ...], BeforeValidator(_as_tuple), Field(min_length=1)]
    test: Annotated[tuple[Source, ...], BeforeValidator(_as_tuple), Field(min_length=1)]
    budget: Annotated[int, Field(gt=0, le=1_000_000)]           #: evaluations per law per w
    effort_weights: Annotated[tuple[_Real, ...], BeforeValidator(_as_tuple), Field(min_length=1),
                              AfterValidator(_weights)] = (0.0,)
    seed: Annotated[int, Field(ge=0)] = 0
    failure_value: Annotated[_Real, Field(gt=0, allow_inf_nan=False)] = 1.0e4  #: [deg^2 s]
    sigma0: Annotated[_Real, Field(gt=0, le=1)] = 0.25       #: initial CMA-ES step in the unit log box
    population: Annotated[int, Field(ge=2, le=1000)] | None = None  #: default pycma's 4 + 3 ln(d)
    bounds: dict[str, dict[str, Annotated[tuple[_Real, _Real], BeforeValidator(_as_tuple)]]]


@dataclass(frozen=True)
class Gain:
    """One tuned number: where it sits in a scenario and its bounds (low > 0, log scale)."""

    steps: tuple
    column: str
    low: float
    high: float

    def value(self, x: float) -> float:
        return float(self.low * (self.high / self.low) ** float(np.clip(x, 0.0, 1.0)))

    def unit(self, g: float) -> float:
        g = min(max(g, self.low), self.high)
        return math.log(g / self.low) / math.log(self.high / self.low)


@dataclass(frozen=True)
class Labelled:
    label: str          #: e.g. ``contest/paper_envelope.toml#12``
    data: dict          #: the scenario as a dict, ready for parse_scenario


class Contest:
    """A validated contest: the file, its training and test scenarios, each law's gains."""

    def __init__(self, spec: ContestFile, source: str, train: list[Labelled], test: list[Labelled],
                 gains: dict[str, list[Gain]], digest: str):
        self.spec, self.source, self.train, self.test, self.gains, self.digest = \
            spec, source, train, test, gains, digest
        self.law_dir = str(Path(source).resolve().parent)  # user laws resolve from the file's folder
        self.inputs: dict[str, str] = {}  # every file read (contest, scenarios, envelopes): path -> SHA-256

    def tunings(self) -> list[tuple[str, float]]:
        """(law, w) of every tuning, in the file's order: laws, then weights."""
        return [(law, w) for law in self.spec.laws for w in self.spec.effort_weights]

    def x0(self, law: str) -> np.ndarray:
        base = self.train[0].data
        return np.array([g.unit(float(_get(base, g.steps))) for g in self.gains[law]])

    def with_gains(self, data: dict, law: str, values: dict[str, float]) -> dict:
        return with_gains(data, self.gains[law], values)


def with_gains(data: dict, gains: list[Gain], values: dict[str, float]) -> dict:
    """A copy of the scenario ``data`` with each gain set to ``values[column]``."""
    d = copy.deepcopy(data)
    for g in gains:
        _put(d, g.steps, values[g.column])
    return d


def _set(data: Any) -> Any:
    """A scenario's data without its blocks left unset (None): what a digest of it hashes, so that a
    block the scenario model gains (absent: None) leaves the digests of every file without it as
    they were; a value that is set, or a default that changes, changes them."""
    if isinstance(data, dict):
        return {k: _set(v) for k, v in data.items() if v is not None}
    if isinstance(data, (list, tuple)):
        return [_set(v) for v in data]
    return data


def _content_key(data: dict) -> str:
    d = {k: v for k, v in _set(data).items() if k not in ("name", "description")}
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()


def _draws(src: Source, where: str, base_dir: Path, source: str) -> list[Labelled]:
    if src.scenario is not None:
        path = (base_dir / src.scenario).resolve()
        try:
            s = parse_scenario(read_toml(path), str(path))
        except ScenarioError as err:
            raise ContestError(source, f"{where}.scenario", src.scenario, f"is not a valid scenario: {err}") from None
        return [Labelled(src.scenario, _base_data(s))]
    path = (base_dir / src.campaign).resolve()
    try:
        plan = load_campaign(path, samples=src.first + src.samples, seed=src.seed)
    except CampaignError as err:
        raise ContestError(source, f"{where}.campaign", src.campaign, f"is not a valid campaign envelope: {err}") \
            from None
    seed = plan.campaign.seed
    out = []
    for i in range(src.first, src.first + src.samples):
        _, s = plan.sample(i)
        out.append(Labelled(f"{src.campaign}#{i} (seed {seed})", s.model_dump(mode="python")))
    return out


def _resolve_gains(spec: ContestFile, law: str, base: dict, source: str) -> list[Gain]:
    gains: list[Gain] = []
    for path, (low, high) in spec.bounds[law].items():
        field = f"bounds.{law}.{path}"
        try:
            steps = _parse_path(path)
        except ValueError as exc:
            raise ContestError(source, field, path, f"not a parameter path: {exc}") from None
        if steps[0] != "control":
            raise ContestError(source, field, path, "a tuned gain must be a field of [control] or of one of "
                               "its law blocks (control.pid.rate_p_1_s, ...): the plant is not tuned")
        if not (math.isfinite(low) and math.isfinite(high) and 0 < low < high):
            raise ContestError(source, field, [low, high], "bounds must be [low, high] with 0 < low < high "
                               "(gains are searched in log scale)")
        member = _core.member_of_key(path)
        if member is not None and not (member.interval.contains(low) and member.interval.contains(high)):
            raise ContestError(source, field, [low, high], f"must lie in the allowed range {member.interval} "
                               f"of {path} (its member {member.name} in the core's table)")
        try:
            value = _get(base, steps)
        except (KeyError, IndexError, LookupError):
            raise ContestError(source, field, path, "names no field of the law's scenario (see docs/scenarios.md "
                               "for the [control] blocks)") from None
        if isinstance(value, (list, tuple)) and value and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                               for v in value):
            for k in range(len(value)):
                gains.append(Gain(steps + (k,), _show_steps(steps + (k,)), float(low), float(high)))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            gains.append(Gain(steps, _show_steps(steps), float(low), float(high)))
        else:
            raise ContestError(source, field, path, "must name a number or a vector of numbers (found "
                               f"{type(value).__name__})")
    columns = [g.column for g in gains]
    twice = sorted({c for c in columns if columns.count(c) > 1})
    if twice:
        raise ContestError(source, f"bounds.{law}", twice[0], "is bounded twice; bound each gain once")
    return gains


def load_contest(path: str | Path) -> Contest:
    """Read and validate a contest file before any run: its keys, every training and test
    scenario (drawn and validated), each law's gains and bounds, and that no test scenario is a
    training scenario. Raises :class:`ContestError`."""
    with recording_reads() as inputs:
        contest = _load_contest(Path(path))
    contest.inputs = dict(sorted(inputs.items()))
    return contest


def _load_contest(path: Path) -> Contest:
    source = str(path)
    try:
        raw = read_toml(path)
    except ScenarioError as err:
        raise ContestError(err.source, err.field, err.value, err.allowed) from None
    spec = validate(ContestFile, raw, source, ContestError)
    extra = [law for law in spec.bounds if law not in spec.laws]
    if extra:
        raise ContestError(source, f"bounds.{extra[0]}", None, f"bounds a law that is not in laws ({', '.join(spec.laws)})")
    missing = [law for law in spec.laws if not spec.bounds.get(law)]
    if missing:
        raise ContestError(source, f"bounds.{missing[0]}", None, "missing: every law of laws needs [bounds.LAW] with "
                           "at least one gain, PATH = [low, high]")
    base_dir = path.parent
    train = [d for k, s in enumerate(spec.train) for d in _draws(s, f"train[{k}]", base_dir, source)]
    test = [d for k, s in enumerate(spec.test) for d in _draws(s, f"test[{k}]", base_dir, source)]
    seen = {_content_key(d.data): d.label for d in train}
    for d in test:
        other = seen.get(_content_key(d.data))
        if other is not None:
            raise ContestError(source, "test", d.label, f"is the same scenario as the training scenario {other}: "
                               "the test draws must be disjoint from the training draws (another seed, or "
                               "another first/samples range)")
    gains = {law: _resolve_gains(spec, law, train[0].data, source) for law in spec.laws}
    for law in spec.laws:  # a budget below one generation would tune nothing
        pop = population_of(len(gains[law]), spec.population)
        if spec.budget < pop:
            raise ContestError(source, "budget", spec.budget,
                               f"must be at least one generation of the search: {pop} candidates for {law}'s "
                               f"{len(gains[law])} gains ({'population' if spec.population else 'pycma default 4 + 3 ln n'})")
    for law in spec.laws:  # the bounds' extremes must give a valid scenario for the law
        for x in (0.0, 1.0):
            d = with_gains(train[0].data, gains[law], {g.column: g.value(x) for g in gains[law]})
            try:
                parse_scenario(d, source)
            except ScenarioError as err:
                raise ContestError(source, f"bounds.{law}", err.field,
                                   f"the {'high' if x else 'low'} bound gives an invalid scenario: {err.allowed}") \
                    from None
    what = [spec.model_dump(mode="json"), [_set(d.data) for d in train], [_set(d.data) for d in test]]
    laws = user_law_files(spec.laws, parse_scenario(train[0].data, source), source, base_dir.resolve(), "laws",
                          ContestError)
    if laws:  # a changed user law never reuses a tuning: its file's hash is in the digest
        what.append(laws)
    digest = hashlib.sha256(json.dumps(what, sort_keys=True, default=str).encode()).hexdigest()
    return Contest(spec, source, train, test, gains, digest)


# ---- evaluation ------------------------------------------------------------------------------

def evaluate(law: str, data: dict, law_dir: str | Path | None = None) -> dict:
    """One run of ``law`` (a core law, or a user law's spec, resolved from ``law_dir``) on a
    scenario given as a dict: its ISE, energy and chattering, status."""
    scenario = parse_scenario(data, data.get("name", "<contest>"))
    controller = law if law in CORE_CONTROLLERS else load_controller(law, scenario, base=law_dir)
    metrics, status, t_stop, reason = run_metrics(scenario, controller)
    return {"ise_deg2s": metrics.ise_deg2s, "energy": metrics.energy, "chattering": metrics.chattering,
            "status": status, "t_stop": t_stop, "reason": reason, "duration_s": scenario.simulation.duration_s}


def evaluate_many(law: str, datas: list[dict], law_dir: str | Path | None = None) -> list[dict]:
    """:func:`evaluate` of each scenario, a core law's runs in one call of the batch engine per time
    grid (tiltri.run_metrics_many; the same results as one by one to rounding, tt_batch.h)."""
    if law not in CORE_CONTROLLERS:
        return [evaluate(law, d, law_dir) for d in datas]
    scenarios = [parse_scenario(d, d.get("name", "<contest>")) for d in datas]
    return [{"ise_deg2s": m.ise_deg2s, "energy": m.energy, "chattering": m.chattering, "status": status,
             "t_stop": t_stop, "reason": reason, "duration_s": s.simulation.duration_s}
            for s, (m, status, t_stop, reason) in zip(scenarios, run_metrics_many(scenarios, law), strict=True)]


def score(run: dict, w: float, failure_value: float) -> float:
    """A run's share of the objective: ISE + w energy, capped at the failure value F. A run that
    did not complete counts as F (2 - t_stop / duration), between F and 2 F: worse than any run
    that completed, and less bad the longer it lasted, so that a search started among failing
    gains still has a slope to follow."""
    if run["status"] != "completed":
        t = run.get("t_stop")
        frac = min(max(t / run["duration_s"], 0.0), 1.0) if t is not None and math.isfinite(t) else 0.0
        return failure_value * (2.0 - frac)
    v = run["ise_deg2s"] + w * run["energy"]
    return min(v, failure_value) if math.isfinite(v) else failure_value


@dataclass(frozen=True)
class _TrainJob:
    """What every worker needs for the training runs: the scenarios and each law's gains."""

    train: tuple[dict, ...]
    gains: dict[str, list[Gain]]
    law_dir: str  # where user laws' specs resolve


def _train_task(job: _TrainJob, task: tuple[str, list[dict[str, float]]]) -> list[list[dict]]:
    """The training runs of some candidates of one law: per candidate, one run per training draw
    (all of them in one batch of the engine)."""
    law, candidates = task
    datas = [with_gains(d, job.gains[law], values) for values in candidates for d in job.train]
    runs = evaluate_many(law, datas, job.law_dir)
    n = len(job.train)
    return [runs[i * n:(i + 1) * n] for i in range(len(candidates))]


# ---- CMA-ES ----------------------------------------------------------------------------------

class _Normal:
    """pycma's ``randn`` option from a generator of its own: each CMA-ES draws from its own
    seeded stream (never numpy's global one), and the stream pickles with the strategy."""

    def __init__(self, seed):
        self.rng = np.random.default_rng(seed)

    def __call__(self, lam: int, n: int) -> np.ndarray:
        return self.rng.standard_normal((lam, n))


def population_of(n_gains: int, population: int | None = None) -> int:
    """Candidates in one CMA-ES generation over n_gains gains: the file's ``population``, else
    pycma's default 4 + floor(3 ln n) (n at least 2: one gain is searched with a second, unread one)."""
    return population if population is not None else 4 + int(3 * math.log(max(n_gains, 2)))


def _strategy(x0: np.ndarray, sigma0: float, budget: int, population: int | None, seed) -> Any:
    import cma

    opts = {"bounds": [0.0, 1.0], "randn": _Normal(seed), "seed": np.nan, "maxfevals": budget,
            "verbose": -9, "verb_disp": 0, "verb_log": 0, "verb_filenameprefix": "", "tolfun": 0.0,
            "tolfunhist": 0.0, "tolflatfitness": 10 ** 9, "tolstagnation": 10 ** 9}
    if population is not None:
        opts["popsize"] = population
    if len(x0) == 1:  # pycma needs two dimensions: a second coordinate that nothing reads
        x0 = np.array([x0[0], 0.5])
    return cma.CMAEvolutionStrategy(list(x0), sigma0, opts)


@dataclass
class _Tuning:
    law: str
    w: float
    es: Any
    budget: int
    evaluations: int = 0
    generations: int = 0
    best_x: list | None = None
    best_f: float = math.inf
    best_runs: list | None = None
    history: list | None = None  # best objective after each generation
    done: bool = False

    def popsize(self) -> int:
        return self.es.popsize

    def ask(self) -> list[np.ndarray] | None:
        if self.done or self.evaluations + self.popsize() > self.budget or self.es.stop():
            self.done = True
            return None
        return [np.asarray(x, dtype=float) for x in self.es.ask()]

    def tell(self, xs: list[np.ndarray], fs: list[float], runs: list[list[dict]]) -> None:
        self.es.tell(xs, fs)
        self.evaluations += len(xs)
        self.generations += 1
        j = int(np.argmin(fs))  # the first of equal bests: deterministic
        if fs[j] < self.best_f:
            self.best_f, self.best_x, self.best_runs = float(fs[j]), [float(v) for v in xs[j]], runs[j]
        self.history = [*(self.history or []), self.best_f]


def cma_minimize(objective, x0, budget: int, seed, sigma0: float = 0.25, population: int | None = None):
    """Minimise ``objective(list of unit-box points) -> list of values`` over [0, 1]^d with the
    same CMA-ES as the tuner, within ``budget`` evaluations. Returns (best x, best value,
    evaluations used). The tuner's search on its own, for tests and for other objectives."""
    t = _Tuning("-", 0.0, _strategy(np.asarray(x0, float), sigma0, budget, population, seed), budget)
    while (xs := t.ask()) is not None:
        fs = [float(f) for f in objective(xs)]
        t.tell(xs, fs, [None] * len(xs))
    return np.array(t.best_x[:len(x0)]), t.best_f, t.evaluations


# ---- the tuner ---------------------------------------------------------------------------------

def _gains_of(contest: Contest, law: str, x) -> dict[str, float]:
    return {g.column: g.value(v) for g, v in zip(contest.gains[law], x)}


def _tunings(contest: Contest) -> list[_Tuning]:
    spec = contest.spec
    out = []
    for i, law in enumerate(spec.laws):
        for j, w in enumerate(spec.effort_weights):
            es = _strategy(contest.x0(law), spec.sigma0, spec.budget, spec.population, [spec.seed, i, j])
            out.append(_Tuning(law, w, es, spec.budget))
    return out


def _save_state(out: Path, contest: Contest, tunings: list[_Tuning]) -> None:
    with atomic_path(out / STATE_FILE) as tmp:
        tmp.write_bytes(pickle.dumps({"digest": contest.digest, "tunings": tunings}))


def _load_state(out: Path, contest: Contest) -> list[_Tuning] | None:
    path = out / STATE_FILE
    if not path.exists():
        return None
    try:
        state = pickle.loads(path.read_bytes())
    except Exception:  # noqa: BLE001 - an unreadable state is started again, never half-used
        return None
    if state.get("digest") != contest.digest:
        raise ContestError(contest.source, "--out", str(out), "holds a tuning of a different contest file "
                           "(laws, scenarios, budget, weights, seed or bounds changed); choose another --out or "
                           "remove it")
    return state["tunings"]


def read_tuned(out: str | Path) -> dict | None:
    """``OUT/tuned.json`` as a dict, or None when there is none."""
    path = Path(out) / TUNED_FILE
    return json.loads(path.read_text()) if path.exists() else None


def _tuned_json(contest: Contest, tunings: list[_Tuning]) -> dict:
    rows = []
    for t in tunings:
        runs = t.best_runs or []
        rows.append({
            "law": t.law, "effort_weight": t.w,
            "gains": _gains_of(contest, t.law, t.best_x) if t.best_x is not None else None,
            "objective": t.best_f,
            "train_ise_deg2s_mean": float(np.mean([r["ise_deg2s"] for r in runs])) if runs else None,
            "train_energy_mean": float(np.mean([r["energy"] for r in runs])) if runs else None,
            "train_failures": sum(r["status"] != "completed" for r in runs),
            "evaluations": t.evaluations, "generations": t.generations, "population": t.popsize(),
            "history": t.history or [],
        })
    spec = contest.spec
    return {"contest": spec.name, "digest": contest.digest, "seed": spec.seed, "budget": spec.budget,
            "effort_weights": list(spec.effort_weights), "failure_value": spec.failure_value,
            "train": [d.label for d in contest.train], "tunings": rows}


def tune(contest: Contest, out: str | Path, workers: int | None = None, scheduler: str | None = None,
         progress: bool = True) -> dict:
    """Tune every law for every effort weight (or finish a killed tuning); writes and returns
    ``OUT/tuned.json``. A finished tuning of the same file is returned as it is."""
    out = Path(out)
    done = read_tuned(out)
    if done is not None:
        if done.get("digest") != contest.digest:
            raise ContestError(contest.source, "--out", str(out), "holds a tuning of a different contest file "
                               "(laws, scenarios, budget, weights, seed or bounds changed); choose another --out "
                               "or remove it")
        return done
    out.mkdir(parents=True, exist_ok=True)
    tunings = _load_state(out, contest) or _tunings(contest)
    job = _TrainJob(tuple(d.data for d in contest.train), contest.gains, contest.law_dir)
    spec = contest.spec
    while True:
        asked = [(k, t, t.ask()) for k, t in enumerate(tunings)]
        asked = [(k, t, xs) for k, t, xs in asked if xs is not None]
        if not asked:
            break
        # one task per tuning: its population's candidates on every training draw, in one batch
        tasks = [(n, (t.law, [_gains_of(contest, t.law, x) for x in xs])) for n, (k, t, xs) in enumerate(asked)]
        per: dict[int, list] = {}
        gen = max(t.generations for t in tunings)  # in the task keys: a Dask key names one run only
        stream = parallel_map(_train_task, job, tasks, workers, scheduler,
                              key=f"tiltri-tune-{contest.digest[:12]}-g{gen}")
        try:
            for n, runs in stream:
                per[asked[n][0]] = runs
        finally:
            stream.close()
        for k, t, xs in asked:
            runs = per[k]
            fs = [float(np.mean([score(r, t.w, spec.failure_value) for r in rr])) for rr in runs]
            t.tell(xs, fs, runs)
        _save_state(out, contest, tunings)
        if progress:
            gen = max(t.generations for t in tunings)
            best = ", ".join(f"{t.law}@{t.w:g}: {t.best_f:.4g}" for t in tunings)
            sys.stderr.write(f"tune: generation {gen}: {best}\n")
            sys.stderr.flush()
    tuned = _tuned_json(contest, tunings)
    write_text(out / TUNED_FILE, json_text(tuned, indent=2) + "\n")
    (out / STATE_FILE).unlink(missing_ok=True)
    return tuned

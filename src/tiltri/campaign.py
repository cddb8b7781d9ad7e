"""Monte Carlo robustness campaigns over fault and disturbance envelopes.

A campaign file names a base scenario, the controllers, a sample count, a seed and
a distribution for any scenario parameter. Each sample draws its parameters from
``numpy.random.default_rng([seed, sample])``, so a sample's values depend on nothing
but the file: not on the number of workers, the chunking or the order of completion.

Work is cut into chunks of consecutive samples; each finished chunk is written as one
Parquet file, atomically, under ``OUT/results/``. Running the same command again skips
the chunks already on disk, so a campaign killed half-way completes with no row lost
and none duplicated. Chunks run on local processes (default) or on a Dask distributed
cluster (``scheduler="tcp://HOST:PORT"``).

The file format is documented in docs/campaigns.md.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Iterator, Literal

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from ._io import atomic_path, write_text
from .controllers import CORE_CONTROLLERS
from .metrics import METRIC_NAMES
from .scenario import Scenario, ScenarioError, _as_tuple, parse_scenario, read_toml, validate
from .simulate import run_metrics

__all__ = ["Campaign", "CampaignError", "load_campaign", "run_campaign", "read_results", "summarize"]


class CampaignError(ScenarioError):
    """A campaign file that cannot be run; names the file, the entry, the value and what is allowed."""


class Parameter(BaseModel):
    """One sampled parameter: ``path`` into the scenario, and its distribution."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    path: str
    distribution: Literal["uniform", "normal", "choice"]
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    values: Annotated[tuple[float, ...], BeforeValidator(_as_tuple)] | None = None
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

    def draw(self, rng: np.random.Generator) -> float:
        if self.distribution == "uniform":
            return float(rng.uniform(self.low, self.high))
        if self.distribution == "choice":
            return float(self.values[int(rng.integers(len(self.values)))])
        lo = -math.inf if self.low is None else self.low
        hi = math.inf if self.high is None else self.high
        while True:  # truncation by rejection; deterministic for a given generator
            x = float(rng.normal(self.mean, self.std))
            if lo <= x <= hi:
                return x

    def extremes(self) -> tuple[float, ...]:
        """The values whose validity proves that every draw is valid."""
        if self.distribution == "uniform":
            return (self.low, self.high)
        if self.distribution == "choice":
            return tuple(self.values)
        big = 1e12  # an unbounded normal: the field must accept any real
        return (-big if self.low is None else self.low, big if self.high is None else self.high)


class Campaign(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    name: str = "campaign"
    description: str = ""
    base: str
    controllers: Annotated[tuple[Literal["rastc", "rastc_nocuc", "smc"], ...], BeforeValidator(_as_tuple),
                           Field(min_length=1)] = CORE_CONTROLLERS
    samples: Annotated[int, Field(gt=0)]
    seed: Annotated[int, Field(ge=0)] = 0
    chunk_size: Annotated[int, Field(gt=0)] = 25
    parameter: Annotated[tuple[Parameter, ...], BeforeValidator(_as_tuple)] = ()


@dataclass(frozen=True)
class _Target:
    """A resolved parameter path: a scalar field, or one element of a vector field."""

    keys: tuple[str, ...]
    index: int | None
    column: str


def _parse_path(text: str) -> tuple[tuple[str, ...], int | None]:
    index = None
    if text.endswith("]") and "[" in text:
        text, idx = text[:-1].split("[", 1)
        if not idx.isdigit():
            raise ValueError("index must be a non-negative integer")
        index = int(idx)
    keys = tuple(text.split("."))
    if not all(keys):
        raise ValueError("empty component")
    return keys, index


def _get(d: dict, keys: tuple[str, ...]) -> Any:
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            raise KeyError(k)
        d = d[k]
    return d


def _set(d: dict, keys: tuple[str, ...], value: Any) -> None:
    for k in keys[:-1]:
        d = d[k]
    d[keys[-1]] = value


class Plan:
    """A validated campaign: its base scenario as data, the resolved parameters, the chunks."""

    def __init__(self, campaign: Campaign, base: dict, source: str, digest: str):
        self.campaign, self.source, self.digest = campaign, source, digest
        self.base = base
        self.targets: list[tuple[Parameter, list[_Target]]] = []
        for k, par in enumerate(campaign.parameter):
            entry = f"parameter[{k}] ({par.path})"
            try:
                keys, index = _parse_path(par.path)
                current = _get(base, keys)
            except (KeyError, ValueError):
                raise CampaignError(source, entry, par.path, "is not a parameter of the base scenario") from None
            if isinstance(current, (list, tuple)) and index is None:
                targets = [_Target(keys, i, f"{par.path}[{i}]") for i in range(len(current))]
            elif isinstance(current, (list, tuple)) and index < len(current):
                targets = [_Target(keys, index, par.path)]
            elif isinstance(current, (int, float)) and not isinstance(current, bool) and index is None:
                targets = [_Target(keys, None, par.path)]
            else:
                raise CampaignError(source, entry, par.path, "must name a number or an element of a vector")
            self.targets.append((par, targets))
            self._check_range(par, targets, entry)

    @property
    def columns(self) -> list[str]:
        return [t.column for _, targets in self.targets for t in targets]

    def _value(self, par: Parameter, t: _Target, draw: float) -> float:
        cur = _get(self.base, t.keys)
        base = cur[t.index] if t.index is not None else cur
        return base * draw if par.relative else draw

    def _apply(self, d: dict, t: _Target, value: float) -> None:
        if t.index is None:
            _set(d, t.keys, value)
        else:
            vec = list(_get(d, t.keys))
            vec[t.index] = value
            _set(d, t.keys, vec)

    def _check_range(self, par: Parameter, targets: list[_Target], entry: str) -> None:
        for t in targets:
            for x in par.extremes():
                d = copy.deepcopy(self.base)
                value = self._value(par, t, x)
                self._apply(d, t, value)
                try:
                    parse_scenario(d, self.source)
                except ScenarioError as err:
                    what = "relative draw" if par.relative else par.distribution
                    raise CampaignError(self.source, entry, x,
                                        f"{what} reaches {value:g} for {err.field}, which {err.allowed}") from None

    def sample(self, i: int) -> tuple[dict[str, float], Scenario]:
        """Sample i: its drawn values by column, and the scenario it defines."""
        rng = np.random.default_rng([self.campaign.seed, i])
        d = copy.deepcopy(self.base)
        values: dict[str, float] = {}
        for par, targets in self.targets:
            for t in targets:
                v = self._value(par, t, par.draw(rng))
                self._apply(d, t, v)
                values[t.column] = v
        d["name"] = f"{self.campaign.name}#{i}"
        return values, parse_scenario(d, f"{self.source} sample {i}")

    def chunks(self) -> list[range]:
        n, cs = self.campaign.samples, self.campaign.chunk_size
        return [range(a, min(a + cs, n)) for a in range(0, n, cs)]


def load_campaign(path: str | Path, samples: int | None = None) -> Plan:
    """Read and validate a campaign file (and its base scenario) before any run.

    ``samples`` overrides the file's count. Raises :class:`CampaignError`.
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
    campaign = validate(Campaign, raw, source, CampaignError)
    base_path = (path.parent / campaign.base).resolve()
    try:
        base_scenario = parse_scenario(read_toml(base_path), str(base_path))
    except ScenarioError as err:
        raise CampaignError(source, "base", campaign.base, f"is not a valid scenario: {err}") from None
    base = base_scenario.model_dump(mode="python")
    # the laws keep the base scenario's model inertia when the vehicle's inertia is sampled
    base["control"]["model_inertia_kg_m2"] = list(base_scenario.model_inertia)
    digest = hashlib.sha256(json.dumps([campaign.model_dump(mode="json"), base], sort_keys=True,
                                       default=str).encode()).hexdigest()
    return Plan(campaign, base, source, digest)


# ---- running -------------------------------------------------------------------------------

def run_chunk(plan: Plan, samples: range) -> list[dict]:
    """Every controller on every sample of one chunk; one row per (sample, controller)."""
    rows = []
    for i in samples:
        values, scenario = plan.sample(i)
        k_min = min([*scenario.actuator_fault.effectiveness, *(k for _, K, _ in scenario.fault_schedule for k in K)])
        for name in plan.campaign.controllers:
            metrics, status, t_stop, reason = run_metrics(scenario, name)
            rows.append({"sample": i, "controller": name, **values, **metrics.as_dict(), "status": status,
                         "t_stop": t_stop, "reason": reason, "min_effectiveness": k_min})
    return rows


def _table(rows: list[dict], columns: list[str]):
    import pyarrow as pa

    fields = [pa.field("sample", pa.int64()), pa.field("controller", pa.string())]
    fields += [pa.field(c, pa.float64()) for c in columns]
    fields += [pa.field(m, pa.float64()) for m in METRIC_NAMES]
    fields += [pa.field("status", pa.string()), pa.field("t_stop", pa.float64()), pa.field("reason", pa.string()),
               pa.field("min_effectiveness", pa.float64())]
    schema = pa.schema(fields)
    return pa.Table.from_pylist(rows, schema=schema)


def _chunk_path(out: Path, k: int) -> Path:
    return out / "results" / f"chunk-{k:06d}.parquet"


def _write_chunk(out: Path, k: int, rows: list[dict], columns: list[str]) -> None:
    import pyarrow.parquet as pq

    with atomic_path(_chunk_path(out, k)) as tmp:
        pq.write_table(_table(rows, columns), tmp)


def _check_manifest(plan: Plan, out: Path) -> None:
    manifest = out / "manifest.json"
    want = {"campaign": plan.campaign.name, "digest": plan.digest, "samples": plan.campaign.samples,
            "chunk_size": plan.campaign.chunk_size, "seed": plan.campaign.seed}
    if manifest.exists():
        have = json.loads(manifest.read_text())
        if have != want:
            raise CampaignError(plan.source, "--out", str(out),
                                "holds results of a different campaign (file, samples or chunking changed); "
                                "choose another --out or remove it")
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
            print(f"campaign: {self.done}/{self.total} runs, {rate:.0f} runs/s, {left:.0f} s left",
                  file=self.stream, flush=True)
            self.last_log = time.monotonic()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _local_map(plan: Plan, todo: list[tuple[int, range]], workers: int) -> Iterator[tuple[int, list[dict]]]:
    if workers == 1:
        for k, chunk in todo:
            yield k, run_chunk(plan, chunk)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(run_chunk, plan, chunk): k for k, chunk in todo}
        for fut in as_completed(futures):
            yield futures[fut], fut.result()


def _dask_map(plan: Plan, todo: list[tuple[int, range]], scheduler: str) -> Iterator[tuple[int, list[dict]]]:
    from distributed import Client, as_completed as dask_completed

    with Client(scheduler, timeout="30s") as client:
        plan_f = client.scatter(plan, broadcast=True)
        futures = [client.submit(run_chunk, plan_f, chunk, key=f"tiltri-{plan.digest[:12]}-chunk-{k}",
                                 pure=False) for k, chunk in todo]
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
    try:
        stream = _dask_map(plan, todo, scheduler) if scheduler else \
            _local_map(plan, todo, workers or os.cpu_count() or 1)
        for k, rows in stream:
            _write_chunk(out, k, rows, plan.columns)
            if bar:
                bar.advance(len(rows))
    finally:
        if bar:
            bar.close()
    if report:
        table = read_results(out)
        write_text(out / "summary.csv", summarize(table))
        _plots(table, out)
    return out


def read_results(out: str | Path):
    """The whole campaign as one pyarrow Table, sorted by sample then controller order."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = sorted((Path(out) / "results").glob("chunk-*.parquet"))
    if not files:
        raise FileNotFoundError(f"{out}: no results")
    table = pa.concat_tables([pq.read_table(f) for f in files])
    order = {c: i for i, c in enumerate(CORE_CONTROLLERS)}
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
    for name in [c for c in CORE_CONTROLLERS if c in set(controllers)]:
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

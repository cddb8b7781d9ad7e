"""Running a campaign: every controller on every sample, chunk by chunk; each finished chunk is
written as one Parquet file, atomically, under ``OUT/results/``, and a run that is started again
skips the chunks already on disk."""

from __future__ import annotations

import json
import sys
import time
import warnings
from pathlib import Path

from .._io import atomic_path, json_text, write_text
from ..metrics import METRIC_NAMES, RESPONSE_METRIC_NAMES
from ..scenario import Scenario, ScenarioError
from ..simulate import run_metrics
from .config import CampaignError
from .engine import parallel_map
from .outputs import _plots, read_results, summarize
from .sampling import Plan

__all__ = ["run_campaign", "run_chunk", "saved_samples", "min_effectiveness"]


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
        write_text(manifest, json_text(want, indent=2) + "\n")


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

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
from ..simulate import run_metrics, run_metrics_many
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


def _core_error(plan: Plan, i: int, name: str, err: ScenarioError) -> CampaignError:
    """A core check's refusal, named by sample (and picklable)."""
    return CampaignError(plan.source, f"sample {i}: {err.field}", err.value, f"{err.allowed} ({name})")


def run_chunk(plan: Plan, samples: range) -> list[dict]:
    """Every controller on every sample of one chunk; one row per (sample, controller).

    The runs the core's batch engines take (either plant under a C law) go through them, one batch
    per controller, plant and time grid, the worlds side by side in SIMD lanes (tt_batch.h,
    tt_batch_vehicle.h); a law in Python runs world by world through tiltri.run_metrics. A
    run's row is the same either way (status, t_stop, reason and the response indices exactly, the
    trapezoid indices to rounding: tests/test_campaign.py)."""
    drawn = []
    for i in samples:
        with warnings.catch_warnings():  # reported once, when the campaign was loaded
            warnings.simplefilter("ignore")
            values, scenario = plan.sample(i)
        drawn.append((i, values, scenario, min_effectiveness(scenario)))
    out: dict[tuple[int, str], tuple] = {}
    for name in plan.campaign.controllers:
        laws = {}  # a user law loaded once per chunk, a core law by its name
        for i, _, scenario, _ in drawn:
            laws.setdefault(i, plan.law(name, scenario))
        law = laws[drawn[0][0]] if drawn else name
        same = all(laws[i] is law or laws[i] == law for i in laws)
        try:
            if same:
                runs = run_metrics_many([s for _, _, s, _ in drawn], law)
            else:
                runs = [run_metrics(s, laws[i]) for i, _, s, _ in drawn]
        except ScenarioError as err:  # a core check refused one: find which, run by run
            for i, _, scenario, _ in drawn:
                try:
                    run_metrics(scenario, laws[i])
                except ScenarioError as one:
                    raise _core_error(plan, i, name, one) from None
            raise _core_error(plan, drawn[0][0], name, err) from None
        for (i, *_), run in zip(drawn, runs, strict=True):
            out[i, name] = run
    rows = []
    for i, values, _, k_min in drawn:
        for name in plan.campaign.controllers:
            metrics, status, t_stop, reason = out[i, name]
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

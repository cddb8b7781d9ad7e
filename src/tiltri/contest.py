"""The contest: every law tuned with the same budget, compared on held-out scenarios.

``run_contest`` tunes every law of a contest file (:mod:`tiltri.tune`, or reuses a finished
tuning in the same folder), then runs every law on every test scenario with its paper gains
(the laws of the paper's tables), its hand-set defaults (the other laws) and its tuned gains
for each effort weight w, and writes

* ``results/chunk-*.parquet``: one row per (test scenario, law, gains), written atomically per
  chunk of test scenarios; a killed contest runs only the chunks that are missing;
* ``leaderboard.csv`` and ``leaderboard.md``: per law and gains, the median and IQR of ISE,
  energy and chattering over the completed runs, bootstrap 95 % confidence intervals of the
  medians, the failure rate, and against RASTC with the same gains (tuned at the same w; the
  paper's gains for the paper and default rows) the paired win rate and the p-value of a
  two-sided Wilcoxon signed-rank test on the paired objective;
* ``fig_contest_front``, ``fig_contest_box``, ``fig_contest_cdf`` (.png, .pdf).

The objective of a test run is the tuning's: ISE [deg^2 s] + w energy [N^2 m^2 s], capped at the
failure value F; a failed run counts as F (2 - t_stop / duration) (w = 0 for the paper and
default gains).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._io import atomic_path, json_text, write_text
from .campaign.engine import parallel_map
from .controllers import PAPER_CONTROLLERS
from .tune import Contest, ContestError, evaluate_many, score, tune, with_gains

__all__ = ["run_contest", "leaderboard", "paired_stats", "bootstrap_ci", "read_contest_results",
           "LEADERBOARD_COLUMNS"]

REFERENCE = "rastc"   #: the law every other is compared with
CHUNK = 10            #: test scenarios per results chunk
BOOTSTRAP_RESAMPLES = 2000

LEADERBOARD_COLUMNS = (
    "law", "gains", "effort_weight", "runs", "failure_rate",
    "ise_median_deg2s", "ise_iqr_deg2s", "ise_ci_low_deg2s", "ise_ci_high_deg2s",
    "energy_median", "energy_iqr", "energy_ci_low", "energy_ci_high",
    "chattering_median", "chattering_iqr", "objective_median",
    "win_rate_vs_rastc", "wilcoxon_p_vs_rastc", "pairs_vs_rastc")


@dataclass(frozen=True)
class Variant:
    """A law with one set of gains: ``paper``, ``default`` or ``tuned`` at effort weight w."""

    law: str
    gains: str          # "paper" | "default" | "tuned"
    w: float            # the objective's effort weight (0 for paper and default)
    values: tuple = ()  # (column, value) of the tuned gains

    @property
    def name(self) -> str:
        return variant_name(self.law, self.gains, self.w)


def variant_name(law: str, gains: str, w: float) -> str:
    """A law and its gains as the leaderboard and the figures name them: ``pid tuned w=0.1``."""
    return f"{law} {gains}" + (f" w={w:g}" if gains == "tuned" else "")


def with_variants(df):
    """The test runs with a ``variant`` column, each run's :func:`variant_name`."""
    return df.assign(variant=[variant_name(law, g, w) for law, g, w in zip(df["law"], df["gains"], df["effort_weight"])])


def variants(contest: Contest, tuned: dict) -> list[Variant]:
    """Every law's paper (or default) gains, then its tuned gains at each w, in the file's order."""
    by = {(t["law"], t["effort_weight"]): t for t in tuned["tunings"]}
    out = []
    for law in contest.spec.laws:
        out.append(Variant(law, "paper" if law in PAPER_CONTROLLERS else "default", 0.0))
        for w in contest.spec.effort_weights:
            t = by[(law, w)]
            if t["gains"] is not None:
                out.append(Variant(law, "tuned", w, tuple(sorted(t["gains"].items()))))
    return out


@dataclass(frozen=True)
class _TestJob:
    test: tuple[dict, ...]
    labels: tuple[str, ...]
    variants: tuple[Variant, ...]
    gains: dict
    failure_value: float
    law_dir: str


def _test_chunk(job: _TestJob, chunk: range) -> list[dict]:
    """Every variant on the chunk's test scenarios, a variant's runs in one batch of the engine."""
    runs = {}
    for n, v in enumerate(job.variants):
        datas = [with_gains(job.test[i], job.gains[v.law], dict(v.values)) if v.values else job.test[i]
                 for i in chunk]
        for i, r in zip(chunk, evaluate_many(v.law, datas, job.law_dir), strict=True):
            runs[i, n] = r
    rows = []
    for i in chunk:
        for n, v in enumerate(job.variants):
            r = runs[i, n]
            rows.append({"scenario": i, "label": job.labels[i], "law": v.law, "gains": v.gains,
                         "effort_weight": v.w, **{k: r[k] for k in ("ise_deg2s", "energy", "chattering")},
                         "objective": score(r, v.w, job.failure_value), "status": r["status"],
                         "t_stop": r["t_stop"], "reason": r["reason"]})
    return rows


def _chunk_path(out: Path, k: int) -> Path:
    return out / "results" / f"chunk-{k:06d}.parquet"


def _write_rows(path: Path, rows: list[dict]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = pa.schema([("scenario", pa.int64()), ("label", pa.string()), ("law", pa.string()),
                        ("gains", pa.string()), ("effort_weight", pa.float64()), ("ise_deg2s", pa.float64()),
                        ("energy", pa.float64()), ("chattering", pa.float64()), ("objective", pa.float64()),
                        ("status", pa.string()), ("t_stop", pa.float64()), ("reason", pa.string())])
    with atomic_path(path) as tmp:
        pq.write_table(pa.Table.from_pylist(rows, schema=schema), tmp)


def _check_manifest(contest: Contest, out: Path, tuned: dict) -> None:
    """contest.json: what the test results belong to (digest, tuned gains), checked on a resume;
    then the tiltri version and every input file with its SHA-256, for the record."""
    from ._version import __version__

    key = {"contest": contest.spec.name, "digest": contest.digest,
           "tuned": [(t["law"], t["effort_weight"], t["gains"]) for t in tuned["tunings"]]}
    key = json.loads(json.dumps(key))
    path = out / "contest.json"
    if path.exists():
        have = json.loads(path.read_text())
        if {k: have.get(k) for k in key} != key:
            raise ContestError(contest.source, "--out", str(out), "holds test results of a different contest or "
                               "tuning; choose another --out or remove it")
    else:
        record = {**key, "tiltri": __version__, "source": str(Path(contest.source).resolve()),
                  "inputs": [{"path": p, "sha256": h} for p, h in contest.inputs.items()],
                  "test": [d.label for d in contest.test]}
        write_text(path, json_text(record, indent=2) + "\n")


def read_contest_results(out: str | Path):
    """The test runs of a contest as a pandas DataFrame, in scenario then variant order."""
    import pandas as pd
    import pyarrow.parquet as pq

    files = sorted((Path(out) / "results").glob("chunk-*.parquet"))
    if not files:
        raise FileNotFoundError(f"{out}: no contest results")
    return pd.concat([pq.read_table(f).to_pandas() for f in files], ignore_index=True)


def run_contest(contest: Contest, out: str | Path, workers: int | None = None, scheduler: str | None = None,
                progress: bool = True) -> Path:
    """Tune (or reuse the tuning), run the test set, write the leaderboard and figures."""
    out = Path(out)
    tuned = tune(contest, out, workers, scheduler, progress)
    _check_manifest(contest, out, tuned)
    vs = variants(contest, tuned)
    job = _TestJob(tuple(d.data for d in contest.test), tuple(d.label for d in contest.test), tuple(vs),
                   contest.gains, contest.spec.failure_value, contest.law_dir)
    n = len(contest.test)
    chunks = [range(a, min(a + CHUNK, n)) for a in range(0, n, CHUNK)]
    for stale in (out / "results").glob(".chunk-*"):
        stale.unlink(missing_ok=True)
    todo = [(k, c) for k, c in enumerate(chunks) if not _chunk_path(out, k).exists()]
    stream = parallel_map(_test_chunk, job, todo, workers, scheduler, key=f"tiltri-contest-{contest.digest[:12]}")
    try:
        for done, (k, rows) in enumerate(stream, 1):
            _write_rows(_chunk_path(out, k), rows)
            if progress:
                import sys

                sys.stderr.write(f"contest: test chunk {done}/{len(todo)}\n")
    finally:
        stream.close()
    df = read_contest_results(out)
    board = leaderboard(df, [v.name for v in vs], contest.spec.seed)
    from .studies import metrics_table_csv

    write_text(out / "leaderboard.csv", metrics_table_csv(board, LEADERBOARD_COLUMNS))
    write_text(out / "leaderboard.md", leaderboard_md(board, contest))
    from . import contest_figures as figures

    figures.save(figures.contest_front_figure(board), out, "fig_contest_front")
    figures.save(figures.contest_box_figure(with_variants(df), [v.name for v in vs]), out, "fig_contest_box")
    figures.save(figures.contest_cdf_figure(df, contest.spec.effort_weights), out, "fig_contest_cdf")
    return out


# ---- statistics ------------------------------------------------------------------------------

def paired_stats(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(win rate of a over b, two-sided Wilcoxon signed-rank p-value) on paired values where lower
    is better. A tie counts half a win; the test drops zero differences (scipy's ``wilcox``) and
    gives p = 1 when every pair ties."""
    from scipy.stats import wilcoxon

    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape or a.ndim != 1 or len(a) == 0:
        raise ValueError("paired_stats needs two 1-D arrays of the same, non-zero length")
    win = float(np.mean(a < b) + 0.5 * np.mean(a == b))
    if np.all(a == b):
        return win, 1.0
    return win, float(wilcoxon(a, b, zero_method="wilcox", alternative="two-sided").pvalue)


def bootstrap_ci(x: np.ndarray, seed, statistic=np.median, confidence: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of ``statistic`` (scipy.stats.bootstrap,
    BOOTSTRAP_RESAMPLES resamples, seeded); NaN for fewer than two values. ``statistic`` takes an
    ``axis`` argument, as numpy's reductions do: scipy evaluates it on every resample at once (the
    same resamples, and the same value per resample, as one by one)."""
    from scipy.stats import bootstrap

    x = np.asarray(x, float)
    if len(x) < 2 or np.all(x == x[0]):
        v = float(statistic(x)) if len(x) else math.nan
        return v, v
    res = bootstrap((x,), statistic, n_resamples=BOOTSTRAP_RESAMPLES, confidence_level=confidence,
                    method="percentile", rng=np.random.default_rng(seed), vectorized=True)
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def _iqr(x: np.ndarray) -> float:
    return float(np.subtract(*np.percentile(x, [75, 25]))) if len(x) else math.nan


def _median(x: np.ndarray) -> float:
    return float(np.median(x)) if len(x) else math.nan


def leaderboard(df, order: list[str], seed: int = 0) -> list[dict]:
    """The leaderboard rows from the test runs (one row per law and gains, in ``order``)."""
    df = with_variants(df)
    groups = {name: g.sort_values("scenario") for name, g in df.groupby("variant", sort=False)}
    rows = []
    for k, name in enumerate(order):
        g = groups.get(name)
        if g is None:
            continue
        law, gains, w = g["law"].iloc[0], g["gains"].iloc[0], float(g["effort_weight"].iloc[0])
        ok = g[g["status"] == "completed"]
        ise, energy, chat = (ok[c].to_numpy(float) for c in ("ise_deg2s", "energy", "chattering"))
        ise_ci = bootstrap_ci(ise, [seed, k, 0])
        energy_ci = bootstrap_ci(energy, [seed, k, 1])
        row = {"law": law, "gains": gains, "effort_weight": w, "runs": len(g),
               "failure_rate": float(1 - len(ok) / len(g)),
               "ise_median_deg2s": _median(ise), "ise_iqr_deg2s": _iqr(ise),
               "ise_ci_low_deg2s": ise_ci[0], "ise_ci_high_deg2s": ise_ci[1],
               "energy_median": _median(energy), "energy_iqr": _iqr(energy),
               "energy_ci_low": energy_ci[0], "energy_ci_high": energy_ci[1],
               "chattering_median": _median(chat), "chattering_iqr": _iqr(chat),
               "objective_median": _median(g["objective"].to_numpy(float)),
               "win_rate_vs_rastc": math.nan, "wilcoxon_p_vs_rastc": math.nan, "pairs_vs_rastc": 0}
        ref_name = variant_name(REFERENCE, "tuned" if gains == "tuned" else "paper", w)
        ref = groups.get(ref_name)
        if law != REFERENCE and ref is not None:
            pair = g.merge(ref, on="scenario", suffixes=("", "_ref"))
            if len(pair):
                row["win_rate_vs_rastc"], row["wilcoxon_p_vs_rastc"] = paired_stats(
                    pair["objective"].to_numpy(float), pair["objective_ref"].to_numpy(float))
                row["pairs_vs_rastc"] = len(pair)
        rows.append(row)
    return rows


def leaderboard_md(rows: list[dict], contest: Contest) -> str:
    spec = contest.spec
    fmt = lambda v: "-" if isinstance(v, float) and math.isnan(v) else (f"{v:.4g}" if isinstance(v, float) else str(v))
    lines = [f"Leaderboard: {spec.name}, {len(contest.test)} held-out test scenarios, "
             f"budget {spec.budget} evaluations per law and w, seed {spec.seed}", "",
             "| law | gains | w | failures | ISE [deg²·s] median (IQR) [95 % CI] | energy [N²·m²·s] median (IQR) "
             "[95 % CI] | chattering [N·m/s] median | objective median | win rate vs rastc | Wilcoxon p |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['law']} | {r['gains']} | {fmt(r['effort_weight']) if r['gains'] == 'tuned' else '-'} "
            f"| {r['failure_rate'] * 100:.0f} % "
            f"| {fmt(r['ise_median_deg2s'])} ({fmt(r['ise_iqr_deg2s'])}) [{fmt(r['ise_ci_low_deg2s'])}, "
            f"{fmt(r['ise_ci_high_deg2s'])}] "
            f"| {fmt(r['energy_median'])} ({fmt(r['energy_iqr'])}) [{fmt(r['energy_ci_low'])}, "
            f"{fmt(r['energy_ci_high'])}] "
            f"| {fmt(r['chattering_median'])} | {fmt(r['objective_median'])} "
            f"| {fmt(r['win_rate_vs_rastc'])} | {fmt(r['wilcoxon_p_vs_rastc'])} |")
    lines += ["", f"Objective: ISE + w · energy, capped at the failure value F = {spec.failure_value:g}; a failed "
              "run counts as F (2 - t_stop / duration); the paper and default gains at w = 0. "
              "Win rate and p: paired by test scenario against rastc with the same kind of gains "
              "(tuned at the same w; paper gains for the paper and default rows); a tie counts half."]
    return "\n".join(lines) + "\n"

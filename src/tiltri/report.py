"""``tiltri report``: one self-contained HTML page from the outputs of the studies (``paper``,
``cases``, ``vehicle``, ``sensing``), of campaigns, and of any folder of ``*.csv`` tables.

The page holds every table, interactive figures (plotly: zoom, pan, values on hover) drawn from
the series the studies wrote, the values of every scenario flown, tiltri's version, and the
SHA-256 of every input file. plotly.js is inlined once, every style is inline, and no element
refers to anything outside the file: it opens with no network.

Data flows one way: the report reads what the studies wrote (``manifest.json``, the tables,
``series/*.parquet``) and never runs a simulation. Long series are decimated for drawing, to at
most :data:`MAX_POINTS` points per curve, keeping the smallest and largest value of each span so
that peaks and chattering keep their extent; the page says so under every figure it applies to.
See docs/report.md.
"""

from __future__ import annotations

import base64
import csv
import hashlib
import html
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._io import write_text

__all__ = ["ReportError", "build_report", "find_outputs", "decimate", "MAX_POINTS", "Report"]

MAX_POINTS = 2000  #: the most points of one drawn curve
IMAGE_LIMIT = 2 << 20  #: the largest PNG of a folder without series that is embedded [bytes]
JSON_LIMIT = 64 << 10  #: the largest JSON file of such a folder that is shown [bytes]
STUDY_TITLES = {"paper": "The paper's study (Table 1)", "cases": "The robustness cases (Table 2)",
                "vehicle": "The rotor-level vehicle (Table 3)", "sensing": "Sensing in the loop (Table 4)"}
LAW_COLOURS = {"rastc": "#1f77b4", "rastc_nocuc": "#2ca02c", "smc": "#d62728", "pid": "#9467bd",
               "stsmc": "#8c564b", "astsmc": "#e377c2", "indi": "#7f7f7f"}
SERIES_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")
AXES = ("roll", "pitch", "yaw")
_DEG = 180.0 / np.pi


class ReportError(ValueError):
    """A folder the report cannot be made from (the CLI exits 2 with its message)."""


# --- reading -------------------------------------------------------------------------------------------

class _Reader:
    """Every file the report reads from the outputs goes through here, so that the page can list
    each one with its size and SHA-256."""

    def __init__(self, root: Path):
        self.root = root
        self.read: dict[Path, tuple[int, str]] = {}

    def note(self, path: Path, data: bytes | None = None) -> str:
        if path not in self.read:
            if data is None:
                h = hashlib.sha256()
                with open(path, "rb") as fh:
                    for block in iter(lambda: fh.read(1 << 20), b""):
                        h.update(block)
                digest = h.hexdigest()
            else:
                digest = hashlib.sha256(data).hexdigest()
            self.read[path] = (path.stat().st_size, digest)
        return self.read[path][1]

    def bytes(self, path: Path) -> bytes:
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise ReportError(f"{path}: cannot be read ({exc.strerror})") from None
        self.note(path, data)
        return data

    def text(self, path: Path) -> str:
        data = self.bytes(path)
        try:
            return data.decode("utf-8")
        except UnicodeDecodeError:
            raise ReportError(f"{path}: is not UTF-8 text") from None

    def json(self, path: Path) -> dict:
        try:
            data = json.loads(self.text(path))
        except json.JSONDecodeError as exc:
            raise ReportError(f"{path}: is not valid JSON ({exc})") from None
        if not isinstance(data, dict):
            raise ReportError(f"{path}: must hold a JSON object")
        return data

    def parquet(self, path: Path, columns: list[str] | None = None):
        import pyarrow.parquet as pq

        if not path.is_file():
            raise ReportError(f"{path}: missing (the manifest lists it)")
        self.note(path)
        try:
            return pq.read_table(path, columns=columns)
        except Exception as exc:  # pyarrow raises several types for a damaged or foreign file
            raise ReportError(f"{path}: cannot be read as Parquet ({exc})") from None


def _kind(folder: Path) -> str | None:
    """What a folder holds: "study", "campaign", "contest", "tables" (``*.csv``) or None."""
    manifest = folder / "manifest.json"
    if manifest.is_file():
        try:
            data = json.loads(manifest.read_text(encoding="utf-8"))
        except OSError as exc:
            raise ReportError(f"{manifest}: cannot be read ({exc.strerror})") from None
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ReportError(f"{manifest}: is not valid JSON ({exc})") from None
        if isinstance(data, dict) and "study" in data:
            return "study"
        if isinstance(data, dict) and "campaign" in data and (folder / "results").is_dir():
            return "campaign"
    if (folder / "contest.json").is_file() and (folder / "leaderboard.csv").is_file():
        return "contest"
    if any(p.is_file() for p in folder.glob("*.csv")):
        return "tables"
    return None


def find_outputs(root: str | Path) -> list[tuple[str, Path]]:
    """The output folders under ``root`` (``root`` itself when it is one), as (kind, folder)
    sorted by path; a folder that is one is not searched further.

    Raises :class:`ReportError` when ``root`` is not a folder or holds none.
    """
    root = Path(root)
    if not root.exists():
        raise ReportError(f"{root}: no such folder")
    if not root.is_dir():
        raise ReportError(f"{root}: is not a folder (give the folder a study, campaign or contest wrote)")
    found = []
    for here, dirs, _ in os.walk(root):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        kind = _kind(Path(here))
        if kind is not None:
            found.append((kind, Path(here)))
            dirs[:] = []
    if not found:
        raise ReportError(f"{root}: holds no tiltri outputs: no study's manifest.json, campaign's results/ or "
                          "*.csv table in it or in any folder under it (run tiltri paper, cases, vehicle, "
                          "sensing, campaign or contest first)")
    return sorted(found, key=lambda kf: kf[1].as_posix())


def _csv_table(reader: _Reader, path: Path) -> tuple[list[str], list[list[str]]]:
    rows = list(csv.reader(reader.text(path).splitlines()))
    if not rows:
        raise ReportError(f"{path}: is empty (a table needs at least its header)")
    return rows[0], rows[1:]


def _md_title_units(reader: _Reader, path: Path) -> tuple[str, list[str]]:
    """The title (the first line, when it is not the table) and the column headings of a ``.md`` table."""
    if not path.is_file():
        return "", []
    lines = reader.text(path).splitlines()
    title = lines[0].strip() if lines and not lines[0].startswith("|") else ""
    head = next((ln for ln in lines if ln.startswith("|")), "")
    return title, [c.strip() for c in head.strip().strip("|").split("|")] if head else []


# --- figures -------------------------------------------------------------------------------------------

def decimate(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """At most ``max_points`` points of the curve (t, y) for drawing: the samples are cut into
    ``max_points // 2`` spans of equal count and each span gives its smallest and largest finite
    value, in time order. A curve that is short enough comes back whole.

    Parameters
    ----------
    t, y : ndarray, shape (n,)

    Returns
    -------
    t, y : ndarray, shape (m,), m <= max_points
    """
    t, y = np.asarray(t, float), np.asarray(y, float)
    n = len(t)
    if n <= max_points:
        return t, y
    spans = max_points // 2
    per = -(-n // spans)  # samples per span, rounded up
    pad = spans * per - n
    finite = np.isfinite(y)
    lo = np.pad(np.where(finite, y, np.inf), (0, pad), constant_values=np.inf).reshape(spans, per)
    hi = np.pad(np.where(finite, y, -np.inf), (0, pad), constant_values=-np.inf).reshape(spans, per)
    start = np.arange(spans) * per
    i_lo = np.minimum(start + lo.argmin(axis=1), n - 1)
    i_hi = np.minimum(start + hi.argmax(axis=1), n - 1)
    idx = np.unique(np.concatenate([i_lo, i_hi]))
    return t[idx], y[idx]


@dataclass
class _Curve:
    name: str
    t: np.ndarray
    y: np.ndarray
    colour: str | None = None
    dash: str | None = None
    diverged_at: float | None = None  #: when the run of a diverged law stopped [s]
    text: list[str] | None = None     #: a label per point, shown on hover
    shape: str = "linear"             #: "hv" for a step curve


@dataclass
class _Figure:
    title: str
    panels: list[tuple[str, list[_Curve]]]  # (y-axis title, curves)
    note: str = ""
    x_title: str = "t [s]"
    mode: str = "lines"
    samples: int = 0  # the most samples of one curve before decimation
    kept: int = 0     # the most points of one drawn curve


def _plotly_json(fig: _Figure) -> str:
    """The figure as plotly JSON (typed arrays, float32): subplots stacked on a shared time axis."""
    import plotly.graph_objects as go
    import plotly.io as pio
    from plotly.subplots import make_subplots

    rows = len(fig.panels)
    titles = []
    for title, curves in fig.panels:
        ended = [f"{c.name} at {c.diverged_at:.3g} s" for c in curves if c.diverged_at is not None]
        titles.append(title + (f" (diverged: {', '.join(ended)})" if ended else ""))
    pf = make_subplots(rows=rows, cols=1, shared_xaxes=True, vertical_spacing=min(0.08, 0.3 / rows),
                       subplot_titles=titles if rows > 1 else None)
    if rows == 1:
        pf.update_yaxes(title_text=titles[0], row=1, col=1)
    shown = set()
    for r, (_, curves) in enumerate(fig.panels, start=1):
        if any(c.diverged_at is not None for c in curves):
            # a diverged run would stretch the axis to its blow-up: show the completed runs' range,
            # or with none, the diverged runs' 1st to 99th percentiles (the modebar's autoscale shows all)
            done = [np.asarray(c.y, float) for c in curves if c.diverged_at is None]
            ys = [y[np.isfinite(y)] for y in (done or [np.asarray(c.y, float) for c in curves])]
            ys = np.concatenate(ys) if ys else np.array([])
            if len(ys):
                lo, hi = (float(ys.min()), float(ys.max())) if done else \
                    (float(np.percentile(ys, 1)), float(np.percentile(ys, 99)))
                pad = 0.05 * (hi - lo) or 1.0
                pf.update_yaxes(range=[lo - pad, hi + pad], row=r, col=1)
        for c in curves:
            t, y = decimate(c.t, c.y) if fig.mode == "lines" else (np.asarray(c.t, float), np.asarray(c.y, float))
            fig.samples, fig.kept = max(fig.samples, len(c.t)), max(fig.kept, len(t))
            y32 = np.where(np.abs(y) < 1e38, y, np.nan).astype(np.float32)  # beyond float32 or not finite: a gap
            line = {k: v for k, v in (("color", c.colour), ("dash", c.dash)) if v}
            trace = dict(x=t.astype(np.float32), y=y32, name=c.name, legendgroup=c.name,
                         showlegend=c.name not in shown, mode=fig.mode)
            if c.text is not None:
                trace.update(text=c.text, hovertemplate="%{text}<br>x %{x}<br>y %{y}")
            if "lines" in fig.mode:
                trace.update(line=line, line_shape=c.shape)
            if "markers" in fig.mode:
                trace.update(marker={"color": c.colour, "size": 5} if c.colour else {"size": 5})
            pf.add_trace(go.Scatter(**trace), row=r, col=1)
            shown.add(c.name)
    pf.update_xaxes(title_text=fig.x_title, row=rows, col=1)
    pf.update_layout(title=dict(text=fig.title, y=0.995, yanchor="top"), height=150 + 190 * rows,
                     margin=dict(l=70, r=20, t=95, b=50),
                     hovermode="closest", template="plotly_white", legend=dict(orientation="h", y=1.0,
                                                                               yanchor="bottom", x=0))
    return pio.to_json(pf, validate=False)


class _Runs:
    """The runs of a study's manifest and their series, read column by column as needed."""

    def __init__(self, reader: _Reader, folder: Path, manifest: dict):
        self.reader, self.folder = reader, folder
        self.keys = tuple(manifest.get("keys", ()))
        self.runs = manifest.get("runs", [])
        self.cache: dict[tuple[str, str], np.ndarray] = {}

    def find(self, **key) -> dict | None:
        for run in self.runs:
            if all(run.get(k) == v for k, v in key.items()):
                return run
        return None

    def values(self, name: str) -> list[str]:
        """The distinct values of one part of the runs' keys, in the order of the runs."""
        return list(dict.fromkeys(run[name] for run in self.runs if name in run))

    def has_series(self) -> bool:
        return any("series" in run for run in self.runs)

    def column(self, run: dict, name: str) -> np.ndarray | None:
        path = run.get("series", {}).get("path")
        if path is None:
            return None
        if (path, name) not in self.cache:
            file = self.folder / path
            import pyarrow.parquet as pq

            if not file.is_file():
                raise ReportError(f"{file}: missing (the manifest lists it)")
            names = pq.read_schema(file).names
            if name not in names:
                self.cache[path, name] = None
            else:
                self.cache[path, name] = self.reader.parquet(file, [name]).column(name).to_numpy()
        return self.cache[path, name]

    def vec(self, run: dict, signal: str, labels=AXES) -> np.ndarray | None:
        cols = [self.column(run, f"{signal}_{label}") for label in labels]
        return None if any(c is None for c in cols) else np.column_stack(cols)


def _diverged_at(run: dict) -> float | None:
    return None if run.get("status") == "completed" else float(run.get("t_stop_s", 0.0))


def _law_curves(runs: _Runs, select: dict, quantity) -> list[_Curve]:
    """One curve per law of the runs matching ``select``; ``quantity(run)`` -> y or None."""
    curves = []
    for law in runs.values("controller"):
        run = runs.find(**select, controller=law)
        if run is None:
            continue
        t, y = runs.column(run, "t"), quantity(run)
        if t is not None and y is not None:
            curves.append(_Curve(law, t, y, LAW_COLOURS.get(law), diverged_at=_diverged_at(run)))
    return curves


def _norm_deg(runs: _Runs, signal: str):
    def q(run):
        v = runs.vec(run, signal)
        return None if v is None else np.sqrt((v ** 2).sum(axis=1)) * _DEG
    return q


def _axis_deg(runs: _Runs, signal: str, i: int):
    def q(run):
        v = runs.column(run, f"{signal}_{AXES[i]}")
        return None if v is None else v * _DEG
    return q


def _axis(runs: _Runs, signal: str, i: int):
    return lambda run: runs.column(run, f"{signal}_{AXES[i]}")


def _figures_paper(runs: _Runs) -> list[_Figure]:
    figs = []
    panels = []
    for i, axis in enumerate(AXES):
        curves = _law_curves(runs, {}, _axis_deg(runs, "Z", i))
        first = runs.runs[0] if runs.runs else None
        cmd = None if first is None else runs.column(first, f"y_d_{axis}")
        if cmd is not None:
            curves.append(_Curve("command y_d", runs.column(first, "t"), cmd * _DEG, "#000000", "dash"))
        panels.append((f"{axis} [deg]", curves))
    figs.append(_Figure("Attitude of the three laws and the command", panels))
    figs.append(_Figure("Tracking error e1 = Z − y_d",
                        [(f"{axis} error [deg]", _law_curves(runs, {}, _axis_deg(runs, "e1", i)))
                         for i, axis in enumerate(AXES)]))
    figs.append(_Figure("Control torque u", [(f"{axis} torque [N·m]", _law_curves(runs, {}, _axis(runs, "u", i)))
                                             for i, axis in enumerate(AXES)]))
    rastc = runs.find(controller="rastc")
    if rastc is not None:
        t = runs.column(rastc, "t")
        col = lambda name: runs.column(rastc, name)  # noqa: E731
        panels = [("super-twisting gains [-]", [_Curve("th1_hat", t, col("th1_hat"), SERIES_COLOURS[0]),
                                                _Curve("th2_hat", t, col("th2_hat"), SERIES_COLOURS[1])]),
                  ("dynamic signal r [-]", [_Curve("r", t, col("r"), SERIES_COLOURS[2])]),
                  ("‖Theta_hat‖ [N·m]", [_Curve("NN weight norm", t, col("theta_norm"), SERIES_COLOURS[3])]),
                  ("zeta [-]", [_Curve("unmodeled dynamics zeta", t, col("zeta"), SERIES_COLOURS[4])])]
        figs.append(_Figure("RASTC: adaptive gains, dynamic signal, NN weights and unmodeled dynamics",
                            [(title, [c for c in curves if c.y is not None]) for title, curves in panels]))
    return figs


def _figures_cases(runs: _Runs) -> list[_Figure]:
    cases = runs.values("case")
    figs = [_Figure("Tracking error ‖e1‖ of the three laws, case by case",
                    [(f"{case}: ‖e1‖ [deg]", _law_curves(runs, {"case": case}, _norm_deg(runs, "e1")))
                     for case in cases])]
    panels = []
    for i, axis in enumerate(AXES):
        curves = []
        for k, case in enumerate(cases):
            run = runs.find(case=case, controller="rastc")
            if run is not None and runs.column(run, "t") is not None:
                curves.append(_Curve(case, runs.column(run, "t"), _axis_deg(runs, "Z", i)(run),
                                     SERIES_COLOURS[k % len(SERIES_COLOURS)]))
        panels.append((f"{axis} [deg]", curves))
    figs.append(_Figure("RASTC's attitude under each case", panels))
    return figs


def _figures_vehicle(runs: _Runs) -> list[_Figure]:
    figs = []
    conditions = runs.values("condition")
    for af in runs.values("airframe"):
        figs.append(_Figure(f"{af}: attitude error ‖e1‖ of the three laws",
                            [(f"{cond}: ‖e1‖ [deg]", _law_curves(runs, {"airframe": af, "condition": cond},
                                                                 _norm_deg(runs, "e1")))
                             for cond in conditions]))
        panels = []
        for cond in conditions:
            run = runs.find(airframe=af, condition=cond, controller="rastc")
            curves = []
            if run is not None and runs.column(run, "t") is not None:
                t = runs.column(run, "t")
                for k, rotor in enumerate(("0 front left", "1 front right", "2 tail")):
                    y = runs.column(run, f"rotor_speed_{k}")
                    if y is not None:
                        curves.append(_Curve(f"rotor {rotor}", t, y, SERIES_COLOURS[k]))
            ended = "" if run is None or run.get("status") == "completed" else \
                f" (RASTC diverged at {run.get('t_stop_s', 0):.3g} s)"
            panels.append((f"{cond}: rotor speed [rad/s]{ended}", curves))
        figs.append(_Figure(f"{af}: RASTC's rotor speeds", panels))
    return figs


def _figures_sensing(runs: _Runs) -> list[_Figure]:
    figs = []
    conditions = runs.values("sensing")

    def true_error(run):
        z, yd = runs.vec(run, "Z"), runs.vec(run, "y_d")
        return None if z is None or yd is None else np.sqrt(((z - yd) ** 2).sum(axis=1)) * _DEG

    for plant in runs.values("plant"):
        figs.append(_Figure(f"{plant} plant: true attitude error ‖Z − y_d‖ of the three laws",
                            [(f"{cond}: ‖Z − y_d‖ [deg]", _law_curves(runs, {"plant": plant, "sensing": cond},
                                                                      true_error))
                             for cond in conditions]))
    if "paper" in runs.values("plant"):
        figs.append(_Figure("paper plant: roll torque u with each sensing",
                            [(f"{cond}: u roll [N·m]", _law_curves(runs, {"plant": "paper", "sensing": cond},
                                                                   _axis(runs, "u", 0)))
                             for cond in conditions]))
    return figs


STUDY_FIGURES = {"paper": _figures_paper, "cases": _figures_cases, "vehicle": _figures_vehicle,
                 "sensing": _figures_sensing}


def _campaign_figures(table) -> list[_Figure]:
    from .controllers import CORE_CONTROLLERS

    ctrl = np.asarray(table.column("controller").to_pylist())
    ok = np.asarray(table.column("status").to_pylist()) == "completed"
    ise = table.column("ise_rad2s").to_numpy()
    eff = table.column("min_effectiveness").to_numpy()
    sample = table.column("sample").to_numpy()
    laws = [c for c in CORE_CONTROLLERS if c in set(ctrl)]
    cdf, scatter = [], []
    for law in laws:
        mine = ctrl == law
        x = np.sort(ise[mine & ok])
        y = np.arange(1, len(x) + 1) / max(int(mine.sum()), 1)
        if len(x) > MAX_POINTS:
            keep = np.unique(np.linspace(0, len(x) - 1, MAX_POINTS).astype(int))
            x, y = x[keep], y[keep]
        cdf.append(_Curve(law, x, y, LAW_COLOURS.get(law), shape="hv"))
        sel = np.flatnonzero(mine & ok)
        if len(sel) > MAX_POINTS:
            sel = sel[np.unique(np.linspace(0, len(sel) - 1, MAX_POINTS).astype(int))]
        scatter.append(_Curve(law, eff[sel], ise[sel], LAW_COLOURS.get(law),
                              text=[f"{law}, sample {k}" for k in sample[sel]]))
    most = max((int(((ctrl == law) & ok).sum()) for law in laws), default=0)
    note = f"Of the {most} completed runs of a controller, {MAX_POINTS} evenly spaced are drawn." \
        if most > MAX_POINTS else ""
    figs = [_Figure("Empirical CDF of ISE per controller (ends at its success rate)",
                    [("fraction of the runs [-]", cdf)], note=note, x_title="ISE [rad²·s]", mode="lines+markers"),
            _Figure("ISE of each completed run against the smallest actuator effectiveness of its sample",
                    [("ISE [rad²·s]", scatter)], note=note, x_title="smallest effectiveness [-]", mode="markers")]
    return figs


def _contest_figures(df) -> list[_Figure]:
    """The ISE-energy fronts and the CDFs of the test-set ISE, from the contest's test runs."""
    laws = list(dict.fromkeys(df["law"]))
    colour = {law: LAW_COLOURS.get(law, SERIES_COLOURS[k % len(SERIES_COLOURS)]) for k, law in enumerate(laws)}
    ok = df["status"] == "completed"
    front = []
    for law in laws:
        mine = df[(df["law"] == law) & ok]
        for gains in ("paper", "default", "tuned"):
            g = mine[mine["gains"] == gains]
            if not len(g):
                continue
            ws = sorted(set(g["effort_weight"]))
            e = np.array([g.loc[g["effort_weight"] == w, "energy"].median() for w in ws])
            i = np.array([g.loc[g["effort_weight"] == w, "ise_deg2s"].median() for w in ws])
            label = [f"{law} {gains}" + (f" w={w:g}" if gains == "tuned" else "") for w in ws]
            front.append(_Curve(f"{law} {gains}", e, i, colour[law], dash=None if gains == "tuned" else "dot",
                                text=label))
    panels = []
    weights = sorted(set(df.loc[df["gains"] == "tuned", "effort_weight"]))
    for title, mask in [("paper / default gains", df["gains"] != "tuned")] + \
            [(f"tuned at w = {w:g}", (df["gains"] == "tuned") & (df["effort_weight"] == w)) for w in weights]:
        curves = []
        for law in laws:
            g = df[mask & (df["law"] == law)]
            if not len(g):
                continue
            x = np.sort(g.loc[g["status"] == "completed", "ise_deg2s"].to_numpy(float))
            curves.append(_Curve(law, x, np.arange(1, len(x) + 1) / len(g), colour[law], shape="hv"))
        panels.append((f"fraction of runs, {title}", curves))
    return [_Figure("Median ISE against median energy over the test set: tuned at each w (solid), paper or "
                    "default gains (dotted); lower left is better", [("median ISE [deg²·s]", front)],
                    x_title="median energy [N²·m²·s]", mode="lines+markers"),
            _Figure("Empirical CDF of the test-set ISE per law (each curve ends at the law's completion rate)",
                    panels, x_title="ISE [deg²·s]", mode="lines+markers")]


def _results(page: _Page, folder: Path, read):
    """The results of a campaign or a contest (``read(folder)``, its chunk files noted as read),
    or None when it has none."""
    files = sorted((folder / "results").glob("chunk-*.parquet"))
    for f in files:
        page.reader.note(f)
    if not files:
        return None
    try:
        return read(folder)
    except Exception as exc:  # pyarrow and pandas raise several types for a damaged file
        raise ReportError(f"{folder / 'results'}: cannot be read ({exc})") from None


def _contest_section(page: _Page, folder: Path) -> _Section:
    from .contest import read_contest_results

    m = page.reader.json(folder / "contest.json")
    sec = _Section("contest", folder, f"Contest {m.get('contest')}: {_rel(folder, page.root) or '.'}")
    sec.body.append(f'<p class="meta">written by tiltri {_esc(m.get("tiltri", "?"))}; {len(m.get("test", []))} '
                    f'held-out test scenarios; digest of the contest file and its scenarios '
                    f'<span class="hash">{_esc(m.get("digest", "?"))}</span>.</p>')
    sec.body.append(page.table(folder / "leaderboard.csv"))
    if (folder / "tuned.json").is_file():
        tuned = page.reader.json(folder / "tuned.json")
        rows = "".join(
            f"<tr><td>{_esc(t['law'])}</td><td>{t['effort_weight']:g}</td><td>{t['objective']:.5g}</td>"
            f"<td>{t['evaluations']}</td><td>{t['generations']}</td><td>"
            + ", ".join(f"{_esc(k)} = {v:.4g}" for k, v in (t.get("gains") or {}).items()) + "</td></tr>"
            for t in tuned.get("tunings", []))
        sec.body.append('<figure class="table"><figcaption>Tuned gains (tuned.json): the best candidate of each '
                        'tuning and its training objective</figcaption><div class="scroll"><table class="kv">'
                        "<thead><tr><th>law</th><th>w</th><th>objective</th><th>evaluations</th><th>generations</th>"
                        f"<th>gains</th></tr></thead><tbody>{rows}</tbody></table></div></figure>")
    df = _results(page, folder, read_contest_results)
    if df is not None:
        for fig in _contest_figures(df):
            sec.body.append(page.figure(fig))
            sec.figures += 1
    inputs = m.get("inputs", [])
    if inputs:
        rows, changed = [], []
        for e in inputs:
            path = Path(e.get("path", ""))
            now = page.reader.note(path) if path.is_file() else None
            state = "as recorded" if now == e.get("sha256") else ("missing" if now is None else "changed")
            if state != "as recorded":
                changed.append(f"{path} is {state}")
            rows.append(f"<tr><td>{_esc(path)}</td><td class=\"hash\">{_esc(e.get('sha256'))}</td><td>{state}</td></tr>")
        if changed:
            sec.body.append(f'<p class="warn">Input files differ from those the contest read: {_esc("; ".join(changed))}.</p>')
        sec.body.append(f"<details><summary>Input files ({len(inputs)}), with their SHA-256 when the contest ran"
                        f'</summary><table class="kv"><thead><tr><th>file</th><th>SHA-256</th><th>now</th></tr>'
                        f"</thead><tbody>{''.join(rows)}</tbody></table></details>")
    return sec


# --- the page ------------------------------------------------------------------------------------------

@dataclass
class _Section:
    kind: str
    folder: Path
    title: str
    body: list[str] = field(default_factory=list)
    figures: int = 0


@dataclass
class Report:
    """What :func:`build_report` wrote."""

    path: Path
    sections: list[str]
    figures: int
    tables: int
    bytes: int


def _esc(x) -> str:
    return html.escape(str(x), quote=True)


def _rel(path: Path, root: Path) -> str:
    try:
        return path.relative_to(root).as_posix()
    except ValueError:
        return path.as_posix()


class _Page:
    def __init__(self, root: Path, reader: _Reader):
        self.root, self.reader = root, reader
        self.n_fig = self.n_table = 0

    def table(self, path: Path, title: str = "") -> str:
        header, rows = _csv_table(self.reader, path)
        md_title, units = _md_title_units(self.reader, path.with_suffix(".md"))
        title = title or md_title or path.name
        self.n_table += 1
        head = "".join(f'<th title="{_esc(units[i]) if i < len(units) else ""}">{_esc(h)}</th>'
                       for i, h in enumerate(header))
        body = "".join("<tr>" + "".join(f"<td>{_esc(c)}</td>" for c in row) + "</tr>" for row in rows)
        return (f'<figure class="table"><figcaption>{_esc(title)} <span class="src">({_esc(_rel(path, self.root))})'
                f'</span></figcaption><div class="scroll"><table class="data" data-source="{_esc(_rel(path, self.root))}">'
                f"<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div></figure>")

    def figure(self, fig: _Figure) -> str:
        spec = _plotly_json(fig)
        self.n_fig += 1
        fid = f"fig-{self.n_fig}"
        note = fig.note
        if fig.mode == "lines" and fig.samples > fig.kept:
            note = (note + " " if note else "") + (f"Drawn from at most {MAX_POINTS} points per curve: each "
                                                   f"curve's {fig.samples} samples are cut into {MAX_POINTS // 2} "
                                                   "spans, each drawn by its smallest and largest value.")
        return (f'<figure class="plot"><div class="figure" id="{fid}" data-title="{_esc(fig.title)}"></div>'
                f'<script>(function () {{ var f = {spec}; Plotly.newPlot("{fid}", f.data, f.layout, CONFIG); }})();'
                f"</script>{f'<figcaption>{_esc(note)}</figcaption>' if note else ''}</figure>")


def _flatten(value, prefix: str = "") -> dict[str, str]:
    """Scenario values as ``section.key`` -> text (lists of numbers kept whole)."""
    out = {}
    if isinstance(value, dict):
        for k, v in value.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
    elif isinstance(value, list) and any(isinstance(v, (dict, list)) for v in value):
        if not value:
            out[prefix] = "[]"
        for i, v in enumerate(value):
            out.update(_flatten(v, f"{prefix}[{i}]"))
    else:
        out[prefix] = json.dumps(value, ensure_ascii=False)
    return out


def _scenario_html(scenarios: dict) -> str:
    if not scenarios:
        return ""
    names = list(scenarios)
    first = _flatten(scenarios[names[0]])
    rows = "".join(f"<tr><td>{_esc(k)}</td><td>{_esc(v)}</td></tr>" for k, v in first.items())
    parts = [f"<details><summary>Scenario values: {_esc(names[0])} ({len(first)} values)</summary>"
             f'<table class="kv"><tbody>{rows}</tbody></table></details>']
    for name in names[1:]:
        flat = _flatten(scenarios[name])
        diff = {k: v for k, v in flat.items() if first.get(k) != v}
        gone = [k for k in first if k not in flat  # a list of tables that became empty, or the other way round:
                and not any(f.startswith(k + "[") or k.startswith(f + "[") for f in flat)]
        rows = "".join(f"<tr><td>{_esc(k)}</td><td>{_esc(v)}</td></tr>" for k, v in diff.items())
        rows += "".join(f"<tr><td>{_esc(k)}</td><td>(unset)</td></tr>" for k in gone)
        parts.append(f"<details><summary>Scenario values: {_esc(name)}: {len(diff) + len(gone)} differ from "
                     f"{_esc(names[0])}</summary><table class=\"kv\"><tbody>{rows}</tbody></table></details>")
    return "".join(parts)


def _check_entry(folder: Path, entry: dict, page: _Page) -> str | None:
    """None when the file is as the manifest recorded it, else what is wrong."""
    path = folder / entry.get("path", "")
    if not path.is_file():
        return f"{_rel(path, page.root)} is missing"
    if page.reader.note(path) != entry.get("sha256"):
        return f"{_rel(path, page.root)} has changed since the study wrote it"
    return None


def _study_section(page: _Page, folder: Path) -> _Section:
    manifest_path = folder / "manifest.json"
    m = page.reader.json(manifest_path)
    study = str(m.get("study"))
    sec = _Section("study", folder, f"{STUDY_TITLES.get(study, study)}: {_rel(folder, page.root) or '.'}")
    sec.body.append(f'<p class="meta">study <b>{_esc(study)}</b>, written by tiltri {_esc(m.get("tiltri", "?"))}; '
                    f"{len(m.get('runs', []))} runs.</p>")
    problems = []
    for entry in [*(t[k] for t in m.get("tables", []) for k in ("csv", "md")), *m.get("figures", []),
                  *(r["series"] for r in m.get("runs", []) if "series" in r)]:
        problem = _check_entry(folder, entry, page)
        if problem:
            problems.append(problem)
    if problems:
        sec.body.append('<p class="warn">Not as the study wrote it: ' + "; ".join(map(_esc, problems[:10])) +
                        (f" and {len(problems) - 10} more" if len(problems) > 10 else "") + ".</p>")
    for t in m.get("tables", []):
        sec.body.append(page.table(folder / t["csv"]["path"]))
    runs = _Runs(page.reader, folder, m)
    if runs.has_series() and study in STUDY_FIGURES:
        for fig in STUDY_FIGURES[study](runs):
            if any(curves for _, curves in fig.panels):
                sec.body.append(page.figure(fig))
                sec.figures += 1
    elif not runs.has_series():
        sec.body.append('<p class="note">No series in this folder (the study was run without them): no figures.</p>')
    sec.body.append(_scenario_html(m.get("scenarios", {})))
    rows = []
    for entry in m.get("inputs", []):
        path = Path(entry.get("path", ""))
        state = "not on this machine" if not path.is_file() else (
            "unchanged" if hashlib.sha256(path.read_bytes()).hexdigest() == entry.get("sha256") else "changed since")
        rows.append(f"<tr><td>{_esc(path)}</td><td class=\"hash\">{_esc(entry.get('sha256'))}</td>"
                    f"<td>{state}</td></tr>")
    sec.body.append(f"<details><summary>Input files of the study ({len(rows)}, SHA-256 as read)</summary>"
                    f'<table class="kv"><thead><tr><th>file</th><th>SHA-256</th><th>now</th></tr></thead>'
                    f"<tbody>{''.join(rows)}</tbody></table></details>")
    return sec


def _campaign_section(page: _Page, folder: Path) -> _Section:
    from .campaign import read_results

    m = page.reader.json(folder / "manifest.json")
    sec = _Section("campaign", folder, f"Campaign {m.get('campaign')}: {_rel(folder, page.root) or '.'}")
    meta = ", ".join(f"{k} {_esc(m[k])}" for k in ("samples", "seed", "chunk_size") if k in m)
    sec.body.append(f'<p class="meta">{meta}; digest of its settings and base scenario '
                    f'<span class="hash">{_esc(m.get("digest", "?"))}</span>.</p>')
    if (folder / "summary.csv").is_file():
        sec.body.append(page.table(folder / "summary.csv", "Summary per controller, over the completed runs"))
    table = _results(page, folder, read_results)
    if table is not None:
        expected = m.get("samples")
        done = len(set(table.column("sample").to_pylist()))
        if expected is not None and done < expected:
            sec.body.append(f'<p class="warn">{done} of {expected} samples have results (the campaign was '
                            "stopped; running it again resumes it).</p>")
        for fig in _campaign_figures(table):
            sec.body.append(page.figure(fig))
            sec.figures += 1
    for name in sorted(p.name for p in folder.glob("*.csv") if p.name != "summary.csv"):
        sec.body.append(page.table(folder / name))
    return sec


def _tables_section(page: _Page, folder: Path) -> _Section:
    sec = _Section("tables", folder, f"Tables: {_rel(folder, page.root) or '.'}")
    for path in sorted(folder.glob("*.csv")):
        sec.body.append(page.table(path))
    for path in sorted(folder.glob("*.json")):
        if path.stat().st_size <= JSON_LIMIT:
            text = page.reader.text(path)
            sec.body.append(f"<details><summary>{_esc(path.name)}</summary><pre>{_esc(text)}</pre></details>")
    for path in sorted(folder.glob("*.png")):
        if path.stat().st_size <= IMAGE_LIMIT:
            data = base64.b64encode(page.reader.bytes(path)).decode("ascii")
            sec.body.append(f'<figure class="image"><img alt="{_esc(path.stem)}" src="data:image/png;base64,{data}">'
                            f"<figcaption>{_esc(path.name)}</figcaption></figure>")
    return sec


_CSS = """
body { font: 15px/1.45 system-ui, sans-serif; margin: 0 auto; max-width: 1200px; padding: 0 24px 48px; color: #222; }
h1 { margin-bottom: 0.2em; } h2 { border-top: 2px solid #ccc; padding-top: 0.8em; margin-top: 2em; }
.meta, .note, figcaption { color: #555; } .warn { color: #a00; font-weight: bold; }
.scroll { overflow-x: auto; } table { border-collapse: collapse; font-size: 13px; margin: 0.4em 0; }
th, td { border: 1px solid #ddd; padding: 2px 6px; text-align: left; } th { background: #f3f3f3; }
table.data td { font-variant-numeric: tabular-nums; } .hash { font-family: monospace; font-size: 12px; }
figure { margin: 1.2em 0; } .figure { width: 100%; } img { max-width: 100%; } .src { font-size: 12px; }
details { margin: 0.5em 0; } summary { cursor: pointer; } pre { background: #f7f7f7; padding: 8px; overflow-x: auto; }
"""


def build_report(root: str | Path, output: str | Path | None = None) -> Report:
    """Write one self-contained HTML page of the outputs under ``root`` (default
    ``root/report.html``) and return what it holds.

    Raises
    ------
    ReportError
        ``root`` missing, holding no outputs, or holding a file that cannot be read.
    """
    import plotly
    from plotly.offline import get_plotlyjs

    from ._version import __version__

    root = Path(root)
    outputs = find_outputs(root)
    out = Path(output) if output is not None else root / "report.html"
    reader = _Reader(root)
    page = _Page(root, reader)
    build = {"study": _study_section, "campaign": _campaign_section, "contest": _contest_section,
             "tables": _tables_section}
    sections = [build[kind](page, folder) for kind, folder in outputs]

    nav = "".join(f'<li><a href="#s{i}">{_esc(s.title)}</a></li>' for i, s in enumerate(sections))
    files = "".join(f"<tr><td>{_esc(_rel(p, root))}</td><td>{size}</td><td class=\"hash\">{digest}</td></tr>"
                    for p, (size, digest) in sorted(reader.read.items()))
    body = "".join(f'<section id="s{i}" data-kind="{s.kind}"><h2>{_esc(s.title)}</h2>{"".join(s.body)}</section>'
                   for i, s in enumerate(sections))
    doc = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="tiltri {_esc(__version__)}">
<link rel="icon" href="data:,">
<title>tiltri report: {_esc(root.resolve().name)}</title>
<style>{_CSS}</style>
<script>{get_plotlyjs()}</script>
<script>var CONFIG = {{responsive: true, displaylogo: false}};</script>
</head><body>
<h1>tiltri report</h1>
<p class="meta">tiltri {_esc(__version__)}, plotly {_esc(plotly.__version__)}; outputs of
<code>{_esc(root.resolve())}</code>: {len(sections)} sections, {page.n_table} tables, {page.n_fig} figures.
The figures zoom (drag, double-click to reset) and show values on hover; curves longer than {MAX_POINTS} points
are decimated for drawing (each span keeps its smallest and largest value), the tables are the CSV files
as written. Nothing here was simulated again.</p>
<ul>{nav}</ul>
{body}
<h2>Files read</h2>
<details><summary>{len(reader.read)} files, with their size [bytes] and SHA-256</summary>
<table class="kv"><thead><tr><th>file</th><th>bytes</th><th>SHA-256</th></tr></thead><tbody>{files}</tbody></table>
</details>
</body></html>
"""
    write_text(out, doc)
    return Report(out, [s.title for s in sections], page.n_fig, page.n_table, out.stat().st_size)

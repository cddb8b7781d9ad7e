"""The report's interactive figures (plotly), drawn from what the studies, campaigns and contests
wrote; long series are decimated for drawing (:func:`decimate`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .reading import ReportError, _Reader

__all__ = ["decimate", "MAX_POINTS", "STUDY_FIGURES"]

MAX_POINTS = 2000  #: the most points of one drawn curve
LAW_COLOURS = {"rastc": "#1f77b4", "rastc_nocuc": "#2ca02c", "smc": "#d62728", "pid": "#9467bd",
               "stsmc": "#8c564b", "astsmc": "#e377c2", "indi": "#7f7f7f"}
SERIES_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")
AXES = ("roll", "pitch", "yaw")
_DEG = 180.0 / np.pi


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
    y_log: bool = False  # a logarithmic y axis


MODEBAR_PX = 36     #: the band at the top of a figure kept for plotly's mode bar [px]
TITLE_CHARS = 90    #: a figure title is broken into lines of at most this many characters
_TITLE_LINE_PX = 22


def _wrap(text: str, width: int = TITLE_CHARS) -> list[str]:
    """``text`` in lines of at most ``width`` characters, broken at spaces (a longer word stays whole)."""
    lines: list[str] = []
    for word in text.split():
        if lines and len(lines[-1]) + 1 + len(word) <= width:
            lines[-1] += " " + word
        else:
            lines.append(word)
    return lines or [""]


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
            if fig.mode == "box":  # c.y: the values of one box; c.t unused
                y = np.asarray(c.y, float)
                pf.add_trace(go.Box(y=np.where(np.isfinite(y), y, np.nan).astype(np.float32), name=c.name,
                                    marker_color=c.colour, boxpoints="outliers", showlegend=False), row=r, col=1)
                continue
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
    if fig.y_log:
        pf.update_yaxes(type="log")
    # the title below the band of the mode bar (top right), in lines that fit the page, the legend
    # beside the plot: neither of them under the mode bar nor under each other
    lines = _wrap(fig.title)
    pad = MODEBAR_PX + _TITLE_LINE_PX // 2 * (len(lines) - 1)  # plotly lifts each further line by half a line
    top = pad + _TITLE_LINE_PX * len(lines) + (30 if rows > 1 else 14)
    pf.update_layout(title=dict(text="<br>".join(lines), x=0, xref="container", xanchor="left", y=1,
                                yref="container", yanchor="top", pad=dict(t=pad, l=12), font=dict(size=16)),
                     height=top + 55 + 190 * rows, margin=dict(l=70, r=20, t=top, b=50),
                     hovermode="closest", template="plotly_white")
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
            try:
                names = pq.read_schema(file).names
            except Exception as exc:  # pyarrow raises several types for a damaged or foreign file
                raise ReportError(f"{file}: cannot be read as Parquet ({exc})") from None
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


def _figures_flight(runs: _Runs) -> list[_Figure]:
    """The flight study: RASTC's distance to the position set-point, passive against active
    allocation, on the true state and on the navigation filter."""
    _NED = ("north", "east", "down")

    def distance(run):
        p, sp = runs.vec(run, "position", _NED), runs.vec(run, "position_sp", _NED)
        if p is None or sp is None:
            return None
        d = np.nan_to_num(p - sp)  # a landing leaves the down axis free: horizontal distance
        return np.sqrt((d ** 2).sum(axis=1))

    figs = []
    law = "rastc" if "rastc" in runs.values("law") else (runs.values("law") or [None])[0]
    for af in runs.values("airframe"):
        panels = []
        for cond in runs.values("condition"):
            curves = []
            navs = runs.values("navigation") or [None]  # a manifest from before the filter rows has none
            combos = [(alloc, nav) for nav in navs for alloc in ("passive", "active")]
            for k, (alloc, nav) in enumerate(combos):
                keys = {"airframe": af, "law": law, "condition": cond, "allocation": alloc}
                run = runs.find(**keys, **({} if nav is None else {"navigation": nav}))
                if run is not None and runs.column(run, "t") is not None and distance(run) is not None:
                    ended = "" if run.get("status") == "completed" else f", {run.get('status')}"
                    name = alloc if nav is None else f"{alloc}, {nav}"
                    curves.append(_Curve(f"{name}{ended}", runs.column(run, "t"), distance(run),
                                         SERIES_COLOURS[k % len(SERIES_COLOURS)]))
            if curves:
                panels.append((f"{cond}: position error [m]", curves))
        if panels:
            figs.append(_Figure(f"{af}: {law}'s distance to the position set-point, passive and active, "
                                "on the truth and on the filter", panels))
    return figs


STUDY_FIGURES = {"paper": _figures_paper, "cases": _figures_cases, "vehicle": _figures_vehicle,
                 "sensing": _figures_sensing, "flight": _figures_flight}


def _campaign_figures(table) -> list[_Figure]:
    from ..controllers import CORE_CONTROLLERS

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
    """The ISE-energy fronts, the box plots and the CDFs of the test-set ISE, from the contest's test runs."""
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
    from ..contest import with_variants

    boxes = []
    named = with_variants(df)
    for name in dict.fromkeys(named["variant"]):  # in the contest's order: law, then its gains
        g = named[named["variant"] == name]
        done = g["status"] == "completed"
        failed = int((~done).sum())
        boxes.append(_Curve(name + (f" ({failed} of {len(g)} failed)" if failed else ""), np.zeros(int(done.sum())),
                            g.loc[done, "ise_deg2s"].to_numpy(float), colour[g["law"].iloc[0]]))
    return [_Figure("Median ISE against median energy over the test set: tuned at each w (solid), paper or "
                    "default gains (dotted); lower left is better", [("median ISE [deg²·s]", front)],
                    x_title="median energy [N²·m²·s]", mode="lines+markers"),
            _Figure("Test-set ISE of every law and gains: a box per law and gains over its completed runs on the "
                    "held-out scenarios (failed runs counted in its name)", [("ISE [deg²·s]", boxes)],
                    x_title="law and gains", mode="box", y_log=True),
            _Figure("Empirical CDF of the test-set ISE per law (each curve ends at the law's completion rate)",
                    panels, x_title="ISE [deg²·s]", mode="lines+markers")]

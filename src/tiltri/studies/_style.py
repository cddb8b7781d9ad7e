"""What the figures share: the laws' names and line styles, the body axes' symbols, the
steady-state window and its zoomed inset, the command steps and fault onsets of a time plot
(:func:`mark_events`), and :func:`save`. The studies draw with these, and so
do the figures of campaigns (:mod:`tiltri.campaign.figures`) and of the contest
(:mod:`tiltri.contest_figures`).

Every figure function takes :class:`~tiltri.simulate.Result` objects (or a table of results) and
returns a matplotlib Figure; nothing that draws simulates. :func:`save` writes a figure as PNG and
PDF atomically.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import patheffects  # noqa: E402
import numpy as np  # noqa: E402

from .._io import atomic_path  # noqa: E402
from ..simulate import Result  # noqa: E402

__all__ = ["AXES", "steady_window", "event_times", "mark_events", "event_legend", "save", "plt"]

AXES = (("roll", r"$\phi$"), ("pitch", r"$\theta$"), ("yaw", r"$\psi$"))
_LABELS = {"rastc": "RASTC", "rastc_nocuc": "RASTC without CUC", "smc": "SMC",
           "case1": "Case 1", "case2": "Case 2", "case3": "Case 3"}
_STYLE = {"rastc": dict(color="C0", lw=1.6), "rastc_nocuc": dict(color="C2", lw=1.2, ls="--"),
          "smc": dict(color="C3", lw=1.0, ls="-."), "case1": dict(color="C0", lw=1.6),
          "case2": dict(color="C1", lw=1.2, ls="--"), "case3": dict(color="C3", lw=1.0, ls="-.")}
_SHORT = {"rastc_nocuc": "w/o CUC"}  # where a title has room for a few characters only
# drawing order of the torque figures: the chattering law first, then RASTC as a wide line, then RASTC
# without CUC as a narrow dashed line on top, so it stays visible where it follows RASTC (or SMC's band)
_TORQUE_ORDER = ("smc", "rastc", "rastc_nocuc")
_TORQUE_STYLE = {"rastc": dict(color="C0", lw=3.4, ls="-", zorder=2.2),
                 "rastc_nocuc": dict(color="#11661f", lw=1.0, ls=(0, (3.0, 1.6)), zorder=2.4,
                                     path_effects=[patheffects.withStroke(linewidth=1.8, foreground="white")])}
# the vertical lines of mark_events: a command (set-point) step, dash-dot-dotted; a fault onset, dashed
_EVENT_STYLE = {"command": dict(color="0.3", lw=0.9, ls=(0, (6.0, 1.5, 1.0, 1.5, 1.0, 1.5))),
                "fault": dict(color="0.45", lw=0.9, ls=(0, (4.0, 2.0)))}
_EVENT_GID = {"command": "command step", "fault": "fault onset"}
_DIVERGED = dict(marker="X", ms=7, mec="k", mew=0.6, ls="none")  # where a diverged run stops


def _label(name: str) -> str:
    return _LABELS.get(name, name)


def _sym(axis: int) -> str:
    """The bare TeX symbol of a body axis (``\\phi``), for subscripts."""
    return AXES[axis][1][1:-1]


def steady_window(res: Result) -> tuple[float, float]:
    """Steady-state window of a run: the second half of the time after its last command step [s].

    Parameters
    ----------
    res : Result
        Any run; only its time ``t`` [s] and command ``y_d`` [rad] are read.

    Returns
    -------
    (t0, t1) : tuple of float
        ``t1`` is the last sample time; ``t0`` lies halfway between the last command step (or the
        start of the run, without a step) and ``t1``. For the paper scenario: (15, 20) s.
    """
    t = np.asarray(res.t)
    steps = np.flatnonzero(np.any(np.diff(res.y_d, axis=0) != 0.0, axis=1))
    t_step = float(t[steps[-1]]) if len(steps) else float(t[0])  # the last sample of the old command
    t_end = float(t[-1])
    return 0.5 * (t_step + t_end), t_end


def _runs(results) -> list[Result]:
    if isinstance(results, Result):
        return [results]
    return list(results.values()) if hasattr(results, "values") else list(results)


def event_times(results, t_end: float | None = None) -> dict[str, list[float]]:
    """The command steps and fault onsets of runs, as their scenarios give them [s].

    Parameters
    ----------
    results : Result, mapping of key -> Result, or sequence of Result
        The runs of one plot; the times are those of every run (``Result.setpoints``, the
        scenario's ``command.step_times_s``, none with a trajectory file; ``Result.fault_onsets``,
        the in-flight faults of ``actuator_fault.events`` and ``vehicle.faults``).
    t_end : float, optional
        The end of the plot's time axis [s]; default the end of the longest run.

    Returns
    -------
    dict
        ``{"command": [...], "fault": [...]}``: distinct times, sorted, after the first sample and
        up to ``t_end`` (a fault present from t = 0 has no onset to mark).
    """
    runs = [r for r in _runs(results) if len(r.t)]
    if not runs:
        return {"command": [], "fault": []}
    t0 = min(float(r.t[0]) for r in runs)
    t1 = max(float(r.t[-1]) for r in runs) if t_end is None else float(t_end)
    steps = {float(x) for r in runs if r.setpoints is not None for x in np.asarray(r.setpoints[0]).ravel()}
    faults = {float(x) for r in runs for x in r.fault_onsets}
    keep = (lambda times: sorted(x for x in times if t0 < x <= t1))
    return {"command": keep(steps), "fault": keep(faults)}


def mark_events(ax, results, t_end: float | None = None) -> dict[str, list[float]]:
    """Thin vertical lines on a time plot at the command steps and fault onsets of runs
    (:func:`event_times`): dash-dot-dotted for a step, dashed for an onset, under the curves. Each line's
    gid is ``"command step"`` or ``"fault onset"``; they have no legend entry of their own
    (:func:`event_legend` gives one per kind). Returns the times marked."""
    times = event_times(results, t_end)
    for kind, xs in times.items():
        for x in xs:
            ax.axvline(x, zorder=1, gid=_EVENT_GID[kind], label="_nolegend_", **_EVENT_STYLE[kind])
    return times


def event_legend(results, t_end: float | None = None) -> list[tuple]:
    """Legend entries (handle, text) for the lines of :func:`mark_events`, one per kind present,
    e.g. ``command step, t = 10 s`` and ``fault onset, t = 8 s``."""
    from matplotlib.lines import Line2D

    out = []
    for kind, xs in event_times(results, t_end).items():
        if xs:
            name = _EVENT_GID[kind] + ("s" if len(xs) > 1 else "")
            out.append((Line2D([], [], **_EVENT_STYLE[kind]), f"{name}, t = {', '.join(f'{x:g}' for x in xs)} s"))
    return out


def _zoom_inset(ax, series, window: tuple[float, float], width: float = 0.42, height: float = 0.38,
                steps: bool = False):
    """A zoomed inset of ``ax`` on a time window, placed where it covers none of ax's data.

    Parameters
    ----------
    ax : matplotlib Axes
        The main panel, already drawn (its autoscaled y-limits are the starting point).
    series : sequence of (t, y, style, label)
        The curves to repeat in the inset: times [s], values [the panel's unit], Line2D keywords
        and a label.
    window : (t0, t1)
        The zoomed time window [s]; the inset's y-limits come from the data inside it.
    width, height : float
        Size of the inset as fractions of the panel (its tick labels take about 0.13 more).
    steps : bool
        Draw the curves as zero-order holds (``steps-post``), as a sampled controller outputs them.

    Returns
    -------
    Axes
        The inset (a child of ``ax``). It sits at the right of the panel, at the top or the bottom,
        whichever needs the smaller widening of the panel's y-range for the curves under it to
        stay clear of it; a grey frame on the panel marks the zoomed region.
    """
    from matplotlib.patches import Rectangle
    from matplotlib.ticker import MaxNLocator

    t0, t1 = window
    x_lo, x_hi = ax.get_xlim()
    y_lo, y_hi = ax.get_ylim()
    left, margin, labels = 1.0 - width - 0.035, 0.03, 0.13
    span = x_lo + left * (x_hi - x_lo)
    under = [np.asarray(y)[(np.asarray(t) >= span) & np.isfinite(y)] for t, y, _, _ in series]
    under = np.concatenate(under) if under else np.empty(0)
    free = 1.0 - height - labels - 2.0 * margin  # the fraction of the panel left to the data beside the inset
    top = bottom = 0.0
    if len(under):
        d_lo, d_hi = float(under.min()), float(under.max())
        top = max(0.0, y_lo + (d_hi - y_lo) / free - y_hi)        # widen upwards, inset at the top
        bottom = max(0.0, y_lo - (y_hi - (y_hi - d_lo) / free))   # widen downwards, inset at the bottom
    if top <= bottom:
        ax.set_ylim(y_lo, y_hi + top)
        box = (left, 1.0 - margin - height, width, height)
    else:
        ax.set_ylim(y_lo - bottom, y_hi)
        box = (left, margin + labels, width, height)
    ins = ax.inset_axes(box)
    inside = []
    for t, y, style, label in series:
        t, y = np.asarray(t), np.asarray(y)
        k = (t >= t0) & (t <= t1)
        ins.plot(t[k], y[k], label=label, drawstyle="steps-post" if steps else "default", **style)
        inside.append(y[k][np.isfinite(y[k])])
    vals = np.concatenate(inside) if inside else np.empty(0)
    if len(vals):
        lo, hi = float(vals.min()), float(vals.max())
        pad = 0.1 * (hi - lo) if hi > lo else max(abs(hi), 1e-12) * 0.5
        ins.set_ylim(lo - pad, hi + pad)
        ax.add_patch(Rectangle((t0, lo - pad), t1 - t0, hi - lo + 2 * pad, fill=False, ec="0.35", lw=0.8, zorder=5))
    ins.set_xlim(t0, t1)
    ins.set_xticks(np.linspace(t0, t1, 3), [f"{x:.10g}" for x in np.linspace(t0, t1, 3)])
    ins.yaxis.set_major_locator(MaxNLocator(4))
    ins.tick_params(labelsize=7, pad=1.5)
    ins.grid(alpha=0.3)
    return ins


def save(fig, out_dir: str | Path, stem: str, dpi: int = 150) -> list[Path]:
    """Write ``stem.png`` and ``stem.pdf`` in out_dir atomically and close the figure."""
    paths = []
    for ext in ("png", "pdf"):
        path = Path(out_dir) / f"{stem}.{ext}"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=ext, dpi=dpi)
        paths.append(path)
    plt.close(fig)
    return paths

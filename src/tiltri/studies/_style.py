"""What the figures share: the laws' names and line styles, the body axes' symbols, the
steady-state window and its zoomed inset, and :func:`save`. The studies draw with these, and so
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
import numpy as np  # noqa: E402

from .._io import atomic_path  # noqa: E402
from ..simulate import Result  # noqa: E402

__all__ = ["AXES", "steady_window", "save", "plt"]

AXES = (("roll", r"$\phi$"), ("pitch", r"$\theta$"), ("yaw", r"$\psi$"))
_LABELS = {"rastc": "RASTC", "rastc_nocuc": "RASTC without CUC", "smc": "SMC",
           "case1": "Case 1", "case2": "Case 2", "case3": "Case 3"}
_STYLE = {"rastc": dict(color="C0", lw=1.6), "rastc_nocuc": dict(color="C2", lw=1.2, ls="--"),
          "smc": dict(color="C3", lw=1.0, ls="-."), "case1": dict(color="C0", lw=1.6),
          "case2": dict(color="C1", lw=1.2, ls="--"), "case3": dict(color="C3", lw=1.0, ls="-.")}
_SHORT = {"rastc_nocuc": "w/o CUC"}  # where a title has room for a few characters only
# drawing order of the torque figure: the chattering law first, so the smooth laws stay visible on top
_TORQUE_ORDER = ("smc", "rastc_nocuc", "rastc")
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

"""The figures of a campaign (``ise_cdf``, ``ise_vs_min_effectiveness``), drawn from its results
table (:func:`tiltri.campaign.read_results`); written by :func:`tiltri.campaign.run_campaign`. ISE is
drawn in deg^2 s (the rows' ``ise_deg2s``), as in summary.csv and the study tables."""

from __future__ import annotations

import numpy as np

from ..studies._style import _STYLE, _label, plt, save

__all__ = ["campaign_cdf_figure", "campaign_min_effectiveness_figure", "save"]


def _campaign_arrays(table):
    ctrl = np.asarray(table.column("controller").to_pylist())
    ok = np.asarray(table.column("status").to_pylist()) == "completed"
    return ctrl, ok, table.column("ise_deg2s").to_numpy(), table.column("min_effectiveness").to_numpy()


_STRIP_ROWS = 5  # a diverged band's strip: the runs, by min K_u, spread over this many levels


def _strip(x: np.ndarray) -> np.ndarray:
    """Heights in (-1, 1) for the diverged runs at ``x``: by rank of x, over :data:`_STRIP_ROWS`
    levels in turn, so runs at one min K_u (a campaign's grid) lie side by side, not on one
    another (deterministic: the same table draws the same figure)."""
    levels = np.linspace(-0.7, 0.7, _STRIP_ROWS)
    y = np.empty(len(x))
    y[np.argsort(x, kind="stable")] = levels[np.arange(len(x)) % _STRIP_ROWS]
    return y


def campaign_cdf_figure(table):
    """Empirical CDF of ISE per controller over a campaign's completed runs.

    Each curve is normalised by all the controller's runs, so it ends at the controller's success
    rate (marked at the right edge); diverged runs keep it below the dotted line at 1.
    """
    ctrl, ok, ise, _ = _campaign_arrays(table)
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    finite = ise[ok & np.isfinite(ise)]
    for name in dict.fromkeys(ctrl):
        x = np.sort(ise[(ctrl == name) & ok])
        n = int(np.sum(ctrl == name))
        style = {k: v for k, v in _STYLE.get(name, {}).items() if k != "lw"}
        label = f"{_label(name)} ({len(x)}/{n} completed)"
        if len(x):
            x = np.append(x, finite.max())  # hold the final fraction to the right edge
            y = np.append(np.arange(1, len(x)) / n, (len(x) - 1) / n)
            ax.step(x, y, where="post", label=label, **style)
        else:
            ax.plot([], [], label=label, **style)
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.set_ylim(0.0, 1.05)
    if len(finite):
        ax.set_xscale("log")
    ax.set_xlabel(r"ISE [deg$^2$ s]")
    ax.set_ylabel(r"fraction of runs with ISE $\leq$ x")
    ax.set_title("ISE over the campaign (diverged runs keep a curve below 1)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(0.0, 0.93))
    fig.tight_layout()
    return fig


def campaign_min_effectiveness_figure(table):
    """ISE of each run against the smallest actuator effectiveness of its sample, per controller.

    Parameters
    ----------
    table : pyarrow Table
        A campaign's results (:func:`tiltri.campaign.read_results`); the columns ``controller``,
        ``status``, ``ise_deg2s`` [deg^2 s] and ``min_effectiveness`` [-] are read.

    Returns
    -------
    Figure
        One column per controller. The lower panel holds the completed runs (ISE, log scale,
        shared by all columns); the band above it, labelled "diverged", holds the diverged runs at
        their min K_u, as a strip spread over five levels so runs at one min K_u stay countable,
        with the count of diverged runs at each min K_u written above its marks where there are
        several; the column title counts both. All panels share the x-axis.
    """
    ctrl, ok, ise, kmin = _campaign_arrays(table)
    names = list(dict.fromkeys(ctrl))
    fig, axes = plt.subplots(2, len(names), figsize=(3.3 * len(names) + 0.8, 4.6), sharex=True, sharey="row",
                             squeeze=False, height_ratios=(1.0, 4.0), layout="constrained")
    for c, name in enumerate(names):
        band, ax = axes[0, c], axes[1, c]
        color = _STYLE.get(name, {}).get("color")
        m = (ctrl == name) & ok & np.isfinite(ise)
        bad = (ctrl == name) & ~ok
        ax.scatter(kmin[m], ise[m], s=10, alpha=0.7, color=color, label=f"{_label(name)} completed")
        band.scatter(kmin[bad], _strip(kmin[bad]), marker="x", s=18, lw=0.9, color=color,
                     label=f"{_label(name)} diverged")
        at, count = np.unique(kmin[bad], return_counts=True)
        for x, n in zip(at, count):
            if n > 1:
                band.annotate(f"{n}", (x, 0.85), xytext=(0, 1), textcoords="offset points", ha="center", va="bottom",
                              fontsize=7, gid="diverged count")
        band.set_ylim(-1.0, 1.8)
        band.set_yticks([])
        band.grid(alpha=0.3, axis="x")
        band.set_title(f"{_label(name)}\n{int(m.sum())} completed, {int(bad.sum())} diverged "
                       f"of {int((ctrl == name).sum())} runs", fontsize=9)
        band.set_label(f"diverged:{name}")
        ax.set_label(f"ise:{name}")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
        ax.set_xlabel(r"smallest effectiveness, min $K_u$ or rotor $\eta$ [-]")
    axes[0, 0].set_ylabel("diverged", rotation=0, ha="right", va="center", fontsize=8)
    axes[1, 0].set_ylabel(r"ISE [deg$^2$ s]")
    fig.suptitle("ISE against the smallest actuator effectiveness of each sample")
    return fig

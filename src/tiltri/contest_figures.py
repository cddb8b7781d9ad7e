"""The figures of the contest (``fig_contest_front``, ``fig_contest_box``, ``fig_contest_cdf``),
drawn from its leaderboard and test runs; written by :func:`tiltri.contest.run_contest`."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .studies._style import _STYLE, _label, plt, save

__all__ = ["contest_front_figure", "contest_box_figure", "contest_cdf_figure", "save"]


def _law_colors(laws) -> dict[str, str]:
    return {law: _STYLE.get(law, {}).get("color", f"C{3 + k}") for k, law in enumerate(dict.fromkeys(laws))}


def contest_front_figure(board: list[dict]):
    """ISE-energy fronts: per law, the median ISE against the median energy over the test set of
    its gains tuned at each effort weight (a line, w on each point), and of its paper or default
    gains (a square). Lower left is better; a front left of and below another dominates it."""
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    colors = _law_colors(r["law"] for r in board)
    for law, color in colors.items():
        tuned = sorted((r for r in board if r["law"] == law and r["gains"] == "tuned"), key=lambda r: r["effort_weight"])
        if tuned:
            ax.plot([r["energy_median"] for r in tuned], [r["ise_median_deg2s"] for r in tuned], "o-", color=color,
                    label=f"{_label(law)} tuned")
            for r in tuned:
                ax.annotate(f"w={r['effort_weight']:g}", (r["energy_median"], r["ise_median_deg2s"]), fontsize=6.5,
                            xytext=(3, 3), textcoords="offset points", color=color)
        for r in (r for r in board if r["law"] == law and r["gains"] != "tuned"):
            ax.plot([r["energy_median"]], [r["ise_median_deg2s"]], "s", mfc="none", color=color, ms=8,
                    label=f"{_label(law)} {r['gains']} gains")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"median control energy over the test set [N$^2$ m$^2$ s]")
    ax.set_ylabel(r"median ISE over the test set [deg$^2$ s]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("ISE-energy fronts on the held-out test scenarios")
    fig.tight_layout()
    return fig


def contest_box_figure(df, order: Sequence[str]):
    """Box plots of the test-set ISE of every law and gains (completed runs; failures counted
    under each box); ``df`` has the ``variant`` column of :func:`tiltri.contest.with_variants`."""
    names = [n for n in order if n in set(df["variant"])]
    colors = _law_colors(n.split(" ")[0] for n in names)
    fig, ax = plt.subplots(figsize=(max(7.0, 0.45 * len(names) + 2), 4.8))
    data, fails = [], []
    for n in names:
        g = df[df["variant"] == n]
        ok = g["status"] == "completed"
        data.append(g.loc[ok, "ise_deg2s"].to_numpy(float))
        fails.append(int((~ok).sum()))
    box = ax.boxplot([d if len(d) else [np.nan] for d in data], patch_artist=True, showfliers=True,
                     flierprops=dict(ms=2.5))
    for patch, n in zip(box["boxes"], names):
        patch.set_facecolor(colors[n.split(" ")[0]])
        patch.set_alpha(0.55)
    ax.set_xticks(range(1, len(names) + 1), [n.replace(" ", "\n", 1) + (f"\n({f} failed)" if f else "")
                                             for n, f in zip(names, fails)], fontsize=6.5)
    ax.set_yscale("log")
    ax.set_ylabel(r"ISE over the test scenario [deg$^2$ s]")
    ax.grid(alpha=0.3, axis="y", which="both")
    ax.set_title("Test-set ISE of every law and gains")
    fig.tight_layout()
    return fig


def contest_cdf_figure(df, weights: Sequence[float]):
    """Empirical CDFs of the test-set ISE: one panel for the paper and default gains, one per
    effort weight for the tuned gains; each curve ends at the law's completion rate."""
    panels = [("paper / default gains", df["gains"] != "tuned")]
    panels += [(f"tuned, w = {w:g}", (df["gains"] == "tuned") & (df["effort_weight"] == w)) for w in weights]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 3.8), sharey=True, squeeze=False)
    colors = _law_colors(df["law"])
    for ax, (title, mask) in zip(axes[0], panels):
        sub = df[mask]
        for law in dict.fromkeys(sub["law"]):
            g = sub[sub["law"] == law]
            x = np.sort(g.loc[g["status"] == "completed", "ise_deg2s"].to_numpy(float))
            if len(x):
                ax.step(x, np.arange(1, len(x) + 1) / len(g), where="post", color=colors[law], label=_label(law))
        ax.set_xscale("log")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(r"ISE [deg$^2$ s]")
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].set_ylabel(r"fraction of test runs with ISE $\leq$ x")
    axes[0, 0].set_ylim(0, 1.05)
    axes[0, -1].legend(fontsize=7)
    fig.tight_layout()
    return fig

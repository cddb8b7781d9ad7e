"""Figures of the paper (Figs 3-9) drawn from results; nothing here simulates.

Every function takes :class:`~tiltri.simulate.Result` objects and returns a
matplotlib Figure; :func:`save` writes it as PNG and PDF atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ._io import atomic_path  # noqa: E402
from .simulate import Result  # noqa: E402

__all__ = ["attitude_figure", "torque_figure", "weights_figure", "r_zeta_figure", "gains_figure",
           "cases_figure", "save", "AXES"]

AXES = (("roll", r"$\phi$"), ("pitch", r"$\theta$"), ("yaw", r"$\psi$"))
_LABELS = {"rastc": "RASTC", "rastc_nocuc": "RASTC without CUC", "smc": "SMC",
           "case1": "Case 1", "case2": "Case 2", "case3": "Case 3"}
_STYLE = {"rastc": dict(color="C0", lw=1.6), "rastc_nocuc": dict(color="C2", lw=1.2, ls="--"),
          "smc": dict(color="C3", lw=1.0, ls="-."), "case1": dict(color="C0", lw=1.6),
          "case2": dict(color="C1", lw=1.2, ls="--"), "case3": dict(color="C3", lw=1.0, ls="-.")}


def _label(name: str) -> str:
    return _LABELS.get(name, name)


def attitude_figure(results: Mapping[str, Result], axis: int, title: str | None = None):
    """One attitude angle of several runs against the command, in degrees (Figs 3-5, 10-12)."""
    name, sym = AXES[axis]
    fig, (ax, ax_err) = plt.subplots(2, 1, figsize=(7.0, 5.2), sharex=True, height_ratios=(2.2, 1))
    first = next(iter(results.values()))
    ax.plot(first.t, np.rad2deg(first.y_d[:, axis]), color="k", lw=1.0, ls=":", label="command")
    for key, res in results.items():
        style = _STYLE.get(key, {})
        ax.plot(res.t, np.rad2deg(res.Z[:, axis]), label=_label(key), **style)
        ax_err.plot(res.t, np.rad2deg(res.e1[:, axis]), **style)
    ax.set_ylabel(f"{name} {sym} [deg]")
    ax_err.set_ylabel(f"error $e_{{1{sym[1:-1]}}}$ [deg]")
    ax_err.set_xlabel("time [s]")
    ax.set_title(title or f"{name.capitalize()} angle {sym}")
    ax.legend(loc="best", fontsize=8)
    for a in (ax, ax_err):
        a.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def cases_figure(results: Mapping[str, Result], axis: int):
    """One angle of RASTC under several cases (Figs 10-12)."""
    return attitude_figure(results, axis, title=f"RASTC: {AXES[axis][0]} angle {AXES[axis][1]} under the cases")


def _per_axis(res: Result, title: str, ylabel: str, draw):
    """Three stacked panels, one per body axis; draw(ax, i) plots axis i."""
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 5.5), sharex=True)
    for i, ax in enumerate(axes):
        draw(ax, i)
        ax.set_ylabel(ylabel.format(axis=AXES[i][1][1:-1]))
        ax.grid(alpha=0.3)
    axes[0].set_title(f"{_label(res.controller)}: {title}")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def torque_figure(res: Result):
    """Commanded torques u (Fig 6)."""
    return _per_axis(res, "control torques", "$u_{{{axis}}}$ [N m]",
                     lambda ax, i: ax.plot(res.t, res.u[:, i], color=f"C{i}", lw=1.0))


def weights_figure(res: Result):
    """NN weights Theta_hat, one line per weight, one panel per output axis (Fig 7)."""
    if res.Theta_hat is None:
        raise ValueError(f"{res.controller}: no weights in this result; simulate with record_weights=True")
    theta = res.Theta_hat
    return _per_axis(res, f"NN weights ({theta.shape[1]} nodes per axis)", r"$\hat\Theta_{{\cdot,{axis}}}$ [N m]",
                     lambda ax, i: ax.plot(res.t, theta[:, :, i], lw=0.9))


def r_zeta_figure(res: Result):
    """Dynamic signal r and unmodeled dynamics zeta (Fig 8)."""
    fig, (a, b) = plt.subplots(2, 1, figsize=(7.0, 4.5), sharex=True)
    a.plot(res.t, res.r, color="C0")
    a.set_ylabel("dynamic signal $r$ [-]")
    b.plot(res.t, res.zeta, color="C1")
    b.set_ylabel(r"unmodeled dynamics $\zeta$ [-]")
    b.set_xlabel("time [s]")
    a.set_title(f"{_label(res.controller)}: dynamic signal and unmodeled dynamics")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def gains_figure(res: Result):
    """Super-twisting gains th1_hat, th2_hat and the super-twisting term v (Fig 9)."""
    fig, (a, b) = plt.subplots(2, 1, figsize=(7.0, 4.8), sharex=True)
    a.plot(res.t, res.th1_hat, label=r"$\hat\vartheta_1$")
    a.plot(res.t, res.th2_hat, label=r"$\hat\vartheta_2$")
    a.set_ylabel("adaptive gains [-]")
    a.legend(fontsize=8)
    for i in range(3):
        b.plot(res.t, res.v[:, i], lw=0.9, label=f"$v_{{{AXES[i][1][1:-1]}}}$")
    b.set_ylabel(r"super-twisting term $v$ [rad/s$^2$]")
    b.set_xlabel("time [s]")
    b.legend(fontsize=8)
    a.set_title(f"{_label(res.controller)}: super-twisting design parameters")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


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


def _campaign_arrays(table):
    ctrl = np.asarray(table.column("controller").to_pylist())
    ok = np.asarray(table.column("status").to_pylist()) == "completed"
    return ctrl, ok, table.column("ise_rad2s").to_numpy(), table.column("min_effectiveness").to_numpy()


def campaign_cdf_figure(table):
    """Empirical CDF of ISE per controller over a campaign's completed runs."""
    ctrl, ok, ise, _ = _campaign_arrays(table)
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    for name in dict.fromkeys(ctrl):
        x = np.sort(ise[(ctrl == name) & ok])
        n = int(np.sum(ctrl == name))
        if len(x):
            ax.step(x, np.arange(1, len(x) + 1) / n, where="post", label=f"{_label(name)} ({len(x)}/{n} completed)",
                    **{k: v for k, v in _STYLE.get(name, {}).items() if k != "lw"})
    ax.set_xscale("log")
    ax.set_xlabel(r"ISE [rad$^2$ s]")
    ax.set_ylabel("fraction of runs")
    ax.set_title("ISE over the campaign (diverged runs never reach 1)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def campaign_min_effectiveness_figure(table):
    """ISE of each run against the smallest actuator effectiveness of its sample."""
    ctrl, ok, ise, kmin = _campaign_arrays(table)
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    for name in dict.fromkeys(ctrl):
        m = (ctrl == name) & ok
        ax.scatter(kmin[m], ise[m], s=8, alpha=0.6, label=_label(name), color=_STYLE.get(name, {}).get("color"))
        bad = (ctrl == name) & ~ok
        if bad.any():
            ax.scatter(kmin[bad], np.full(bad.sum(), np.nanmax(ise[ok]) if ok.any() else 1.0), marker="x",
                       color=_STYLE.get(name, {}).get("color"), label=f"{_label(name)} diverged")
    ax.set_yscale("log")
    ax.set_xlabel(r"smallest actuator effectiveness min $K_u$ [-]")
    ax.set_ylabel(r"ISE [rad$^2$ s]")
    ax.set_title("ISE against the worst actuator")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig

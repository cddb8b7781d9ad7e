"""The paper's simulation study (Section 4): the three laws on the paper scenario, Table 1 and
Figs 3-9 (``tiltri paper``).

The attitude figure (Figs 3-5) is also that of the robustness cases (Figs 10-12,
:mod:`tiltri.studies.cases`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .._io import write_text
from ..controllers import PAPER_CONTROLLERS
from ..scenario import Scenario, load_scenario, recording_reads
from ..simulate import Result, simulate
from ._common import (RESPONSE_COLUMNS, begin_study, bundled_scenario, metrics_table_csv, metrics_table_md, sha256_file,
                      write_manifest)
from ._style import (AXES, _STYLE, _TORQUE_ORDER, _TORQUE_STYLE, _label, _sym, _zoom_inset, event_legend, mark_events,
                     plt, save, steady_window)

__all__ = ["run_paper", "attitude_figure", "torque_figure", "weights_figure", "r_zeta_figure", "gains_figure",
           "active_nodes", "ACTIVE_NODE_THRESHOLD"]

ACTIVE_NODE_THRESHOLD = 1e-3  # a node is active when its max |weight| exceeds this fraction of the largest


def run_paper(scenario: Scenario | str | Path | None = None, out_dir: str | Path = "out/paper", series: bool = True):
    """Run the three controllers on the paper scenario; write Table 1 and Figs 3-9, then the
    series and the manifest (:func:`write_manifest`; ``series=False``: the manifest only).

    Returns
    -------
    results : dict[str, Result]
    rows : list[dict]
        Table 1 rows (controller and metrics, those of table1_response.csv included).
    """
    if scenario is None:
        scenario = bundled_scenario("paper")
    with recording_reads() as inputs:
        if not isinstance(scenario, Scenario):
            scenario = load_scenario(scenario)
    if not inputs and Path(scenario.source).is_file():  # given as a Scenario read earlier
        inputs[str(Path(scenario.source).resolve())] = sha256_file(scenario.source)
    out = begin_study(out_dir)
    results = {name: simulate(scenario, name, record_weights=(name == "rastc")) for name in PAPER_CONTROLLERS}
    rows = [{"controller": name, **res.metrics.as_dict()} for name, res in results.items()]
    write_text(out / "table1.csv", metrics_table_csv(rows))
    write_text(out / "table1.md", metrics_table_md(rows, title="Table 1: performance of the three controllers"))
    write_text(out / "table1_response.csv", metrics_table_csv(rows, RESPONSE_COLUMNS))
    write_text(out / "table1_response.md", metrics_table_md(
        rows, RESPONSE_COLUMNS, title="Table 1, response: per-axis ISE, overshoot and 2 % settling of the step at "
        "10 s (docs/metrics.md)"))
    figures = []
    for i, stem in enumerate(("fig03_roll", "fig04_pitch", "fig05_yaw")):
        figures += save(attitude_figure(results, i), out, stem)
    rastc = results["rastc"]
    figures += save(torque_figure(results), out, "fig06_torque")
    figures += save(weights_figure(rastc, centers=scenario.control.rbf.centers), out, "fig07_nn_weights")
    figures += save(r_zeta_figure(rastc), out, "fig08_r_zeta")
    figures += save(gains_figure(rastc), out, "fig09_st_gains")
    write_manifest(out, "paper", ("controller",), results, [scenario], inputs, ["table1", "table1_response"], figures,
                   series)
    return results, rows


# --- figures (Figs 3-9) ---------------------------------------------------------------------------


def attitude_figure(results: Mapping[str, Result], axis: int, title: str | None = None,
                    labels: Mapping[str, str] | None = None, zoom: tuple[float, float] | None = None,
                    legend_below: bool = False):
    """One attitude angle of several runs against the command, in degrees (Figs 3-5, 10-12).

    Parameters
    ----------
    results : mapping of name -> Result
        The runs, drawn in this order; the command is taken from the first.
    axis : int
        Body axis: 0 roll, 1 pitch, 2 yaw.
    title : str, optional
        Figure title; default names the angle.
    labels : mapping of name -> str, optional
        Legend text per run (default: the controller or case name).
    zoom : (t0, t1), optional
        Window [s] of the error panel's inset; default :func:`steady_window` of the first run.
    legend_below : bool
        Put the legend under the panels, one entry a line (for long labels), instead of inside
        the angle panel.

    Returns
    -------
    Figure
        Upper panel: angle [deg]; lower panel: tracking error ``e1`` [deg] with a zoomed inset on
        the steady-state window, whose y-limits come from the data in it. Both panels mark the
        command steps and fault onsets of the runs (:func:`~tiltri.studies._style.mark_events`).
    """
    name, sym = AXES[axis]
    labels = labels or {}
    fig, (ax, ax_err) = plt.subplots(2, 1, figsize=(7.0, 6.8 if legend_below else 6.0), sharex=True,
                                     height_ratios=(2.0, 1.4), layout="constrained")
    first = next(iter(results.values()))
    ax.plot(first.t, np.rad2deg(first.y_d[:, axis]), color="k", lw=1.0, ls=":", label="command")
    series = []
    for key, res in results.items():
        style = _STYLE.get(key, {})
        label = labels.get(key, _label(key))
        ax.plot(res.t, np.rad2deg(res.Z[:, axis]), label=label, **style)
        err = np.rad2deg(res.e1[:, axis])
        ax_err.plot(res.t, err, **style)
        series.append((res.t, err, style, label))
    ax.set_ylabel(f"{name} {sym} [deg]")
    ax_err.set_ylabel(f"error $e_{{1{_sym(axis)}}}$ [deg]")
    ax_err.set_xlabel("time [s]")
    ax.set_title(title or f"{name.capitalize()} angle {sym}")
    for a in (ax, ax_err):
        mark_events(a, results)
    handles, names = ax.get_legend_handles_labels()
    events = event_legend(results)
    handles, names = handles + [h for h, _ in events], names + [t for _, t in events]
    if legend_below:
        fig.legend(handles, names, loc="outside lower center", ncol=1, fontsize=8)
    else:
        ax.legend(handles, names, loc="best", fontsize=8)
    for a in (ax, ax_err):
        a.grid(alpha=0.3)
    window = zoom or steady_window(first)
    _zoom_inset(ax_err, series, window)
    return fig


def _per_axis(res: Result, title: str, ylabel: str, draw):
    """Three stacked panels, one per body axis; draw(ax, i) plots axis i; each marks the run's
    command steps and fault onsets."""
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 6.0), sharex=True, layout="constrained")
    for i, ax in enumerate(axes):
        draw(ax, i)
        mark_events(ax, res)
        ax.set_ylabel(ylabel.format(axis=_sym(i)))
        ax.grid(alpha=0.3)
    axes[0].set_title(f"{_label(res.controller)}: {title}")
    axes[-1].set_xlabel("time [s]")
    return fig


def torque_figure(results: Mapping[str, Result] | Result, zoom: tuple[float, float] | None = None):
    """Commanded torques u of every law, one panel per body axis (Fig 6).

    Parameters
    ----------
    results : mapping of controller -> Result, or one Result
        The runs; SMC is drawn first so the smooth laws stay visible over its chattering, then
        RASTC as a wide line and RASTC without CUC as a narrow dashed line on top of it, so that
        it stays visible where the two coincide.
    zoom : (t0, t1), optional
        Window [s] of each panel's inset; default the first 40 ms of :func:`steady_window`,
        short enough to show each switching of SMC at the controller rate.

    Returns
    -------
    Figure
        Three panels of u [N m] against time [s], the command steps and fault onsets marked;
        each holds an inset on the zoom window where the torques are drawn as the zero-order hold
        the plant receives.
    """
    if isinstance(results, Result):
        results = {results.controller: results}
    order = [k for k in _TORQUE_ORDER if k in results] + [k for k in results if k not in _TORQUE_ORDER]
    first = next(iter(results.values()))
    if zoom is None:
        t0 = steady_window(first)[0]
        zoom = (t0, t0 + 0.04)
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 8.0), sharex=True, layout="constrained")
    for i, ax in enumerate(axes):
        series = []
        for key in order:
            res = results[key]
            style = {**_STYLE.get(key, {}), **_TORQUE_STYLE.get(key, {})}
            if key == "smc":  # a band at the scale of the run; the inset resolves it
                style.update(lw=0.5, ls="-")
            ax.plot(res.t, res.u[:, i], label=_label(key), alpha=0.55 if key == "smc" else 1.0, **style)
            series.append((res.t, res.u[:, i], style, _label(key)))
        ax.set_ylabel(f"$u_{{{_sym(i)}}}$ [N m]")
        ax.grid(alpha=0.3)
        mark_events(ax, results)
        _zoom_inset(ax, series, zoom, steps=True)
    axes[-1].set_xlabel("time [s]")
    lines = dict(zip(order, axes[0].get_lines()))
    names = [f"{_label(k)} (chattering {results[k].metrics.chattering:.4g} N m/s)" for k in results]
    events = event_legend(results)
    fig.legend([lines[k] for k in results] + [h for h, _ in events], names + [t for _, t in events],
               loc="outside lower center", ncol=min(len(names) + len(events), 3), fontsize=8)
    fig.suptitle(f"Control torques; insets: t in [{zoom[0]:g}, {zoom[1]:g}] s "
                 f"({1e3 * (zoom[1] - zoom[0]):.0f} ms, zero-order hold)", fontsize=11)
    return fig


def active_nodes(theta: np.ndarray, threshold: float = ACTIVE_NODE_THRESHOLD) -> np.ndarray:
    """Indices (0-based) of the NN nodes whose weights are not negligible.

    Parameters
    ----------
    theta : (n, nodes, 3) array [N m]
        Recorded weights ``Theta_hat``.
    threshold : float
        A node is active when its largest |weight| over time and axes exceeds this fraction of the
        largest |weight| of all nodes.
    """
    peak = np.nanmax(np.abs(theta), axis=(0, 2))
    top = float(peak.max()) if peak.size else 0.0
    return np.flatnonzero(peak > threshold * top) if top > 0 else np.empty(0, dtype=int)


def weights_figure(res: Result, centers: Sequence[float] | None = None, threshold: float = ACTIVE_NODE_THRESHOLD):
    """NN weights Theta_hat, one line per node, one panel per output axis (Fig 7).

    Parameters
    ----------
    res : Result
        A run recorded with ``record_weights=True``.
    centers : sequence of float, optional
        The RBF centres ``mu_j`` (``scenario.control.rbf.centers``), named in the legend.
    threshold : float
        Active-node threshold of :func:`active_nodes`.

    Returns
    -------
    Figure
        Weights [N m] against time [s]. The active nodes have their own colour and a legend entry
        (node j, 1-based, and its centre); the others share one grey entry that gives their count
        and their largest |weight|.
    """
    if res.Theta_hat is None:
        raise ValueError(f"{res.controller}: no weights in this result; simulate with record_weights=True")
    theta = res.Theta_hat
    nodes = theta.shape[1]
    active = set(active_nodes(theta, threshold).tolist())
    quiet = [j for j in range(nodes) if j not in active]
    peak_quiet = float(np.nanmax(np.abs(theta[:, quiet, :]))) if quiet else 0.0

    def node_label(j: int) -> str:
        return f"node {j + 1}" + (rf", $\mu_{{{j + 1}}}$ = {centers[j]:g}" if centers is not None else "")

    handles: list = []

    def draw(ax, i):
        quiet_lines = [ax.plot(res.t, theta[:, j, i], color="0.6", lw=0.8)[0] for j in quiet]
        active_lines = [ax.plot(res.t, theta[:, j, i], color=f"C{n}", lw=1.2, label=node_label(j))[0]
                        for n, j in enumerate(sorted(active))]
        if i == 0:
            handles.extend(active_lines)
            if quiet_lines:
                quiet_lines[0].set_label(f"{len(quiet)} other nodes (max |weight| {peak_quiet:.1e} N m)")
                handles.append(quiet_lines[0])

    title = (f"NN weights, {len(active)} of {nodes} nodes active\n"
             f"({len(quiet)} nodes stay below {100 * threshold:g} % of the largest |weight|)")
    fig = _per_axis(res, title, r"$\hat\Theta_{{\cdot,{axis}}}$ [N m]", draw)
    events = event_legend(res)
    fig.legend(handles + [h for h, _ in events], [h.get_label() for h in handles] + [t for _, t in events],
               loc="outside lower center", ncol=min(len(handles) + len(events), 3), fontsize=8)
    return fig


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
        mark_events(ax, res)
    events = event_legend(res)
    if events:
        a.legend(*zip(*events), fontsize=8)
    fig.tight_layout()
    return fig


def gains_figure(res: Result):
    """Super-twisting gains th1_hat, th2_hat and the super-twisting term v (Fig 9)."""
    fig, (a, b) = plt.subplots(2, 1, figsize=(7.0, 4.8), sharex=True)
    a.plot(res.t, res.th1_hat, label=r"$\hat\vartheta_1$")
    a.plot(res.t, res.th2_hat, label=r"$\hat\vartheta_2$")
    a.set_ylabel("adaptive gains [-]")
    for i in range(3):
        b.plot(res.t, res.v[:, i], lw=0.9, label=f"$v_{{{_sym(i)}}}$")
    b.set_ylabel(r"super-twisting term $v$ [rad/s$^2$]")
    b.set_xlabel("time [s]")
    b.legend(fontsize=8)
    a.set_title(f"{_label(res.controller)}: super-twisting design parameters")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        mark_events(ax, res)
    handles, names = a.get_legend_handles_labels()
    events = event_legend(res)
    a.legend(handles + [h for h, _ in events], names + [t for _, t in events], fontsize=8)
    fig.tight_layout()
    return fig

"""Figures of the paper (Figs 3-13), of the vehicle and sensing studies (Figs 14-22) and of the
contest, drawn from results; nothing here simulates (a campaign's are in tiltri.campaign.figures).

Every function takes :class:`~tiltri.simulate.Result` objects (or a table of results)
and returns a matplotlib Figure; :func:`save` writes it as PNG and PDF atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from matplotlib.lines import Line2D  # noqa: E402

from ._io import atomic_path  # noqa: E402
from .scenario import Scenario  # noqa: E402
from .simulate import Result  # noqa: E402

__all__ = ["attitude_figure", "torque_figure", "weights_figure", "r_zeta_figure", "gains_figure",
           "cases_figure", "cases_laws_figure", "case_parameters", "active_nodes", "steady_window",
           "vehicle_errors_figure",
           "vehicle_actuators_figure", "vehicle_alloc_error_figure", "sensing_torque_figure", "sensing_indices_figure",
           "save", "AXES", "VEHICLE_FIGURE_CONDITIONS"]

AXES = (("roll", r"$\phi$"), ("pitch", r"$\theta$"), ("yaw", r"$\psi$"))
_LABELS = {"rastc": "RASTC", "rastc_nocuc": "RASTC without CUC", "smc": "SMC",
           "case1": "Case 1", "case2": "Case 2", "case3": "Case 3"}
_STYLE = {"rastc": dict(color="C0", lw=1.6), "rastc_nocuc": dict(color="C2", lw=1.2, ls="--"),
          "smc": dict(color="C3", lw=1.0, ls="-."), "case1": dict(color="C0", lw=1.6),
          "case2": dict(color="C1", lw=1.2, ls="--"), "case3": dict(color="C3", lw=1.0, ls="-.")}
_SHORT = {"rastc_nocuc": "w/o CUC"}  # where a title has room for a few characters only
# drawing order of the torque figure: the chattering law first, so the smooth laws stay visible on top
_TORQUE_ORDER = ("smc", "rastc_nocuc", "rastc")
ACTIVE_NODE_THRESHOLD = 1e-3  # a node is active when its max |weight| exceeds this fraction of the largest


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


def case_parameters(scenario: Scenario) -> str:
    """The robustness-case parameters of a scenario as legend text (docs/model.md, Table 2).

    Returns
    -------
    str
        Disturbance amplitude ``|d_tau|`` [N m], effectiveness ``K_u`` [-], additive fault
        ``tau_f`` [N m] and uncertainty coefficient ``c_Lambda``, each one number when equal on
        the three axes, else the three values; e.g. ``|d| = 1 N m, K_u = 0.7, tau_f = 0.35 N m,
        c_Lambda = 3`` (in TeX). In-flight fault changes are mentioned, not listed.
    """
    def vec(v, unit: str = "") -> str:
        v = tuple(v)
        s = f"{v[0]:g}" if len(set(v)) == 1 else "(" + ", ".join(f"{x:g}" for x in v) + ")"
        return f"{s} {unit}" if unit else s

    f = scenario.actuator_fault
    text = (rf"$|d_\tau|$ = {vec(scenario.disturbance.amplitude_n_m, 'N m')}, $K_u$ = {vec(f.effectiveness)}, "
            rf"$\tau_f$ = {vec(f.bias_torque_n_m, 'N m')}, $c_\Lambda$ = {scenario.uncertainty.coefficient:g}")
    return text + (", faults change in flight" if f.events else "")


def _case_label(key: str, scenarios: Mapping[str, Scenario] | None) -> str:
    if scenarios is None or key not in scenarios:
        return _label(key)
    return f"{_label(key)}: {case_parameters(scenarios[key])}"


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
        the steady-state window, whose y-limits come from the data in it.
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
    if legend_below:
        fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=1, fontsize=8)
    else:
        ax.legend(loc="best", fontsize=8)
    for a in (ax, ax_err):
        a.grid(alpha=0.3)
    window = zoom or steady_window(first)
    _zoom_inset(ax_err, series, window)
    return fig


def cases_figure(results: Mapping[str, Result], axis: int, scenarios: Mapping[str, Scenario] | None = None):
    """One angle of RASTC under several cases (Figs 10-12).

    Parameters
    ----------
    results : mapping of case name -> Result
        RASTC's run in each case.
    axis : int
        Body axis: 0 roll, 1 pitch, 2 yaw.
    scenarios : mapping of case name -> Scenario, optional
        The cases' scenarios; each legend entry then gives the case's parameters
        (:func:`case_parameters`).
    """
    labels = {key: _case_label(key, scenarios) for key in results}
    return attitude_figure(results, axis, labels=labels, legend_below=scenarios is not None,
                           title=f"RASTC: {AXES[axis][0]} angle {AXES[axis][1]} under the cases")


def cases_laws_figure(results: Mapping[tuple[str, str], Result], scenarios: Mapping[str, Scenario] | None = None):
    """The three laws' tracking errors in every case (Fig 13, the companion of Table 2).

    Parameters
    ----------
    results : mapping of (case, controller) -> Result
        Every law in every case, as returned by :func:`tiltri.study.run_cases`.
    scenarios : mapping of case name -> Scenario, optional
        The cases' scenarios; each column title then gives the case's parameters.

    Returns
    -------
    Figure
        One column per case, one row per body axis: error ``e1`` [deg] of each law; rows share
        their y-range so the cases compare at a glance. Each column title gives the case, its
        parameters and each law's ISE [deg^2 s] (Table 2).
    """
    cases = list(dict.fromkeys(case for case, _ in results))
    laws = list(dict.fromkeys(law for _, law in results))
    fig, axes = plt.subplots(3, len(cases), figsize=(3.9 * len(cases), 8.0), sharex=True, sharey="row",
                             squeeze=False, layout="constrained")
    for c, case in enumerate(cases):
        ise = []
        for law in laws:
            res = results.get((case, law))
            if res is None:
                continue
            style = _STYLE.get(law, {})
            for i in range(3):
                axes[i, c].plot(res.t, np.rad2deg(res.e1[:, i]), label=_label(law), **style)
            value = res.metrics.ise_deg2s
            short = _SHORT.get(law, _label(law))
            ise.append(f"{short} {value:.4g}" if np.isfinite(value) else f"{short} diverged")
        params = ""
        if scenarios is not None and case in scenarios:
            parts = case_parameters(scenarios[case]).split(", ")
            params = ", ".join(parts[:2]) + "\n" + ", ".join(parts[2:])
        axes[0, c].set_title("\n".join(filter(None, [_label(case), params, "ISE [deg$^2$ s]: " + ", ".join(ise)])),
                             fontsize=8)
        axes[-1, c].set_xlabel("time [s]")
    for i in range(3):
        axes[i, 0].set_ylabel(f"{AXES[i][0]} error $e_{{1{_sym(i)}}}$ [deg]")
        for a in axes[i]:
            a.grid(alpha=0.3)
    handles, names = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=len(laws), fontsize=9)
    fig.suptitle("Tracking errors of the three laws under the cases (Table 2)")
    return fig


def _per_axis(res: Result, title: str, ylabel: str, draw):
    """Three stacked panels, one per body axis; draw(ax, i) plots axis i."""
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 6.0), sharex=True, layout="constrained")
    for i, ax in enumerate(axes):
        draw(ax, i)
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
        The runs; SMC is drawn first so the smooth laws stay visible over its chattering.
    zoom : (t0, t1), optional
        Window [s] of each panel's inset; default the first 40 ms of :func:`steady_window`,
        short enough to show each switching of SMC at the controller rate.

    Returns
    -------
    Figure
        Three panels of u [N m] against time [s]; each holds an inset on the zoom window where the
        torques are drawn as the zero-order hold the plant receives.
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
            style = dict(_STYLE.get(key, {}))
            if key == "smc":  # a band at the scale of the run; the inset resolves it
                style.update(lw=0.5, ls="-")
            ax.plot(res.t, res.u[:, i], label=_label(key), alpha=0.55 if key == "smc" else 1.0, **style)
            series.append((res.t, res.u[:, i], style, _label(key)))
        ax.set_ylabel(f"$u_{{{_sym(i)}}}$ [N m]")
        ax.grid(alpha=0.3)
        _zoom_inset(ax, series, zoom, steps=True)
    axes[-1].set_xlabel("time [s]")
    lines = dict(zip(order, axes[0].get_lines()))
    names = [f"{_label(k)} (chattering {results[k].metrics.chattering:.4g} N m/s)" for k in results]
    fig.legend([lines[k] for k in results], names, loc="outside lower center", ncol=len(names), fontsize=8)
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
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 3), fontsize=8)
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
        b.plot(res.t, res.v[:, i], lw=0.9, label=f"$v_{{{_sym(i)}}}$")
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


# --- the rotor-level vehicle (Table 3, Figs 14-20) ----------------------------------------------------

#: the Table 3 conditions the vehicle figures show: healthy, a rotor fault and a servo fault
VEHICLE_FIGURE_CONDITIONS = ("healthy", "tail_rotor_eta0.6", "servo_stuck")
ROTOR_NAMES = ("front left", "front right", "tail")
_ROTOR_STYLE = (dict(color="C0", lw=1.1), dict(color="C1", lw=1.1, ls="--"), dict(color="C2", lw=1.1, ls="-."))
_ERROR_CAP_DEG = 30.0  # with no completed run in a row, its y-range ends where the first error passes this [deg]
_ALLOC_FLOOR_N_M = 1e-9  # allocation errors below this (exact to rounding) are drawn at it [N m]
_DIVERGED = dict(marker="X", ms=7, mec="k", mew=0.6, ls="none")


def _run_label(res: Result) -> str:
    """A law's legend text: its name, and where the run diverged (its curves stop there)."""
    if res.status == "completed":
        return _label(res.controller)
    return f"{_label(res.controller)}: diverged at t = {res.t_stop:.2f} s (curve stops)"


def _mark_divergence(ax, res: Result, y: float, color) -> None:
    """An X where a diverged run's curve stops; at the panel's edge where that point is off the panel."""
    if res.status == "completed" or not len(res.t):
        return
    lo, hi = ax.get_ylim()
    if np.isfinite(y) and lo <= y <= hi:
        ax.plot([res.t[-1]], [y], color=color, zorder=6, **_DIVERGED)
    else:  # off the panel: at its top or bottom edge, just inside
        ax.plot([res.t[-1]], [0.04 if np.isfinite(y) and y < lo else 0.96], color=color, zorder=6,
                transform=ax.get_xaxis_transform(), **_DIVERGED)


def _onset_line(ax, onset: float | None) -> None:
    if onset is not None:
        ax.axvline(onset, color="0.45", lw=0.9, ls=(0, (4, 2)), zorder=1)


def _time_ticks(ax) -> None:
    """At most five time ticks, so that neighbouring columns' labels do not collide."""
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(5, steps=[1, 2, 5, 10]))


def _vehicle_runs(results, airframe: str, condition: str) -> dict[str, Result]:
    return {law: res for (af, law, cond), res in results.items() if af == airframe and cond == condition}


def _bounded(y: np.ndarray, cap: float) -> np.ndarray:
    """The samples of y before the first whose magnitude passes cap (all of them if none does)."""
    big = np.flatnonzero(~(np.abs(y) <= cap))
    return y[: big[0]] if len(big) else y


def _preset(airframe: str) -> dict | None:
    """The parsed airframe preset of that name, or None."""
    from .scenario import airframe_presets, read_toml

    presets = airframe_presets()
    return read_toml(presets[airframe]) if airframe in presets else None


def _servo_rotors(airframe: str, tilt: np.ndarray | None) -> list[int]:
    """Rotors with a tilt servo: from the airframe preset, else those whose tilt ever moves."""
    preset = _preset(airframe)
    if preset is not None:
        return [k for k, r in enumerate(preset["rotors"]) if any(r.get("hinge", (0, 0, 0)))]
    return [] if tilt is None else [k for k in range(tilt.shape[1]) if np.any(tilt[:, k] != 0.0)]


def _t_end(results) -> float:
    """The end of the longest run [s]: the common time axis of a figure, also where every run diverged."""
    return max((float(res.t[-1]) for res in results.values() if len(res.t)), default=1.0)


def vehicle_errors_figure(results: Mapping[tuple[str, str, str], Result], airframe: str,
                          conditions: Sequence[str] = VEHICLE_FIGURE_CONDITIONS,
                          titles: Mapping[str, str] | None = None, onset: float = 8.0, t_end: float | None = None):
    """Attitude errors of every law on one airframe, healthy and under faults (Figs 14-16).

    Parameters
    ----------
    results : mapping of (airframe, controller, condition) -> Result
        As returned by :func:`tiltri.study.run_vehicle`.
    airframe : str
        The airframe drawn.
    conditions : sequence of str
        The columns, in order ("healthy" draws no onset line).
    titles : mapping of condition -> str, optional
        Column titles (default: the condition names).
    onset : float
        Fault onset [s], marked by a grey dashed line in the fault columns.
    t_end : float, optional
        End of the time axis [s], shared by every column; default the end of the longest run.

    Returns
    -------
    Figure
        One column per condition (a subfigure with its own legend), one row per body axis: error
        ``e1`` [deg] of each law against time [s]. Rows share their y-range, that of the runs that
        completed (of all runs up to an error of 30 deg where none did), so a diverging run leaves
        the panel; its curve stops where the run did, at an X, and its legend entry gives the time.
    """
    titles = titles or {}
    t_end = _t_end(results) if t_end is None else t_end
    fig = plt.figure(figsize=(4.3 * len(conditions), 8.6), layout="constrained")
    subs = np.atleast_1d(fig.subfigures(1, len(conditions), wspace=0.02))
    grids = [sub.subplots(3, 1, sharex=True) for sub in subs]
    done = [[np.inf, -np.inf] for _ in range(3)]  # y-range of the completed runs, per axis
    capped = [[np.inf, -np.inf] for _ in range(3)]  # of every run up to the cap, where none completed
    for c, cond in enumerate(conditions):
        runs = _vehicle_runs(results, airframe, cond)
        for law, res in runs.items():
            style = _STYLE.get(law, {})
            for i, ax in enumerate(grids[c]):
                err = np.rad2deg(res.e1[:, i])
                ax.plot(res.t, err, label=_run_label(res), **style)
                kept = err if res.status == "completed" else _bounded(err, _ERROR_CAP_DEG)
                box = done[i] if res.status == "completed" else capped[i]
                if len(kept):
                    box[:] = [min(box[0], float(kept.min())), max(box[1], float(kept.max()))]
        ise = [f"{_SHORT.get(law, _label(law))} {res.metrics.ise_deg2s:.4g}" if res.status == "completed"
               else f"{_SHORT.get(law, _label(law))} diverged" for law, res in runs.items()]
        grids[c][0].set_title(f"{titles.get(cond, cond)}\nISE [deg$^2$ s]: " + ", ".join(ise), fontsize=8.5)
        grids[c][-1].set_xlabel("time [s]")
    for c, cond in enumerate(conditions):
        runs = _vehicle_runs(results, airframe, cond)
        for i, ax in enumerate(grids[c]):
            lo, hi = done[i] if np.isfinite(done[i][0]) else capped[i]
            if not np.isfinite(lo):
                lo, hi = -_ERROR_CAP_DEG, _ERROR_CAP_DEG
            pad = 0.1 * (hi - lo) if hi > lo else 1.0
            ax.set_ylim(lo - pad, hi + pad)
            ax.set_xlim(0.0, t_end)
            _time_ticks(ax)
            ax.set_ylabel(f"{AXES[i][0]} error $e_{{1{_sym(i)}}}$ [deg]")
            ax.grid(alpha=0.3)
            _onset_line(ax, onset if cond != "healthy" else None)
            for law, res in runs.items():
                _mark_divergence(ax, res, float(np.rad2deg(res.e1[-1, i])) if len(res.t) else np.nan,
                                 _STYLE.get(law, {}).get("color"))
        handles, labels = grids[c][0].get_legend_handles_labels()
        if any(res.status != "completed" for res in runs.values()):
            handles.append(Line2D([], [], color="0.5", **_DIVERGED))
            labels.append("X: the run diverged, its curve stops")
        if cond != "healthy":
            handles.append(Line2D([], [], color="0.45", lw=0.9, ls=(0, (4, 2))))
            labels.append(f"fault onset, t = {onset:g} s")
        subs[c].legend(handles, labels, loc="outside lower center", ncol=1, fontsize=8)
    fig.suptitle(f"{airframe}: attitude errors of the three laws on the rotor-level vehicle (Table 3)")
    return fig


def vehicle_actuators_figure(results: Mapping[tuple[str, str, str], Result], airframe: str,
                             conditions: Sequence[str] = VEHICLE_FIGURE_CONDITIONS, controller: str = "rastc",
                             titles: Mapping[str, str] | None = None, onset: float = 8.0):
    """Rotor speeds and tilt angles of one law on one airframe, per condition (Figs 17-19).

    Returns
    -------
    Figure
        One column per condition; upper panel: the three rotor speeds [rad/s], lower panel: the
        tilt angles [deg] of the rotors that have a servo (the others are fixed and not drawn);
        dotted lines mark the speed limits. A diverged run's curves stop at its last finite state,
        each at an X, and the column title gives the time.
    """
    titles = titles or {}
    fig, axes = plt.subplots(2, len(conditions), figsize=(3.9 * len(conditions), 6.2), sharex=True, sharey="row",
                             squeeze=False, layout="constrained")
    axes[0, 0].set_xlim(0.0, _t_end(results))
    _time_ticks(axes[0, 0])
    servos: list[int] = []
    for c, cond in enumerate(conditions):
        res = results.get((airframe, controller, cond))
        ax_w, ax_a = axes[:, c]
        if res is None:
            continue
        servos = _servo_rotors(airframe, res.tilt)
        for k in range(res.rotor_speed.shape[1]):
            ax_w.plot(res.t, res.rotor_speed[:, k], label=f"rotor {k} ({ROTOR_NAMES[k]})", **_ROTOR_STYLE[k])
        for k in servos:
            ax_a.plot(res.t, np.rad2deg(res.tilt[:, k]), label=f"rotor {k} ({ROTOR_NAMES[k]})", **_ROTOR_STYLE[k])
        state = "completed" if res.status == "completed" else f"diverged at t = {res.t_stop:.2f} s"
        ax_w.set_title(f"{titles.get(cond, cond)}\n{_label(controller)}: {state}", fontsize=9)
        for ax in (ax_w, ax_a):
            ax.grid(alpha=0.3)
            _onset_line(ax, onset if cond != "healthy" else None)
        if res.status != "completed" and len(res.t):
            for k in range(res.rotor_speed.shape[1]):
                ax_w.plot([res.t[-1]], [res.rotor_speed[-1, k]], color=_ROTOR_STYLE[k]["color"], zorder=6, **_DIVERGED)
            for k in servos:
                ax_a.plot([res.t[-1]], [np.rad2deg(res.tilt[-1, k])], color=_ROTOR_STYLE[k]["color"], zorder=6,
                          **_DIVERGED)
        ax_a.set_xlabel("time [s]")
    axes[0, 0].set_ylabel(r"rotor speed $\omega_i$ [rad/s]")
    axes[1, 0].set_ylabel(r"tilt angle $\alpha_i$ [deg]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    extra = [(Line2D([], [], color="0.45", lw=0.9, ls=(0, (4, 2))), f"fault onset, t = {onset:g} s")]
    if any(r.status != "completed" for r in (results.get((airframe, controller, c)) for c in conditions) if r):
        extra.append((Line2D([], [], color="0.5", **_DIVERGED), "X: the run diverged, its curves stop"))
    preset = _preset(airframe)
    if preset is not None:
        for ax in axes[0]:
            for key in ("rotor_speed_min_rad_s", "rotor_speed_max_rad_s"):
                ax.axhline(preset[key], color="0.3", lw=1.0, ls=(0, (1, 1.5)))
        extra.append((Line2D([], [], color="0.3", lw=1.0, ls=(0, (1, 1.5))),
                      f"speed limits {preset['rotor_speed_min_rad_s']:g}, {preset['rotor_speed_max_rad_s']:g} rad/s"))
    fixed = [ROTOR_NAMES[k] for k in range(len(ROTOR_NAMES)) if k not in servos]
    fig.legend(handles + [h for h, _ in extra], labels + [t for _, t in extra], loc="outside lower center",
               ncol=3, fontsize=8)
    note = f" ({' and '.join(fixed)} rotor{'s' if len(fixed) > 1 else ''} without servo: no tilt drawn)" \
        if fixed and servos else ""
    fig.suptitle(f"{airframe}: rotor speeds and tilt angles of {_label(controller)}{note}")
    return fig


def vehicle_alloc_error_figure(results: Mapping[tuple[str, str, str], Result],
                               conditions: Sequence[str] = VEHICLE_FIGURE_CONDITIONS,
                               titles: Mapping[tuple[str, str], str] | None = None, top_n_m: float = 100.0,
                               onset: float = 8.0):
    """Norm of the allocator's torque error over time, every airframe and law (Fig 20).

    Parameters
    ----------
    results : mapping of (airframe, controller, condition) -> Result
    conditions : sequence of str
        The columns.
    titles : mapping of (airframe, condition) -> str, optional
        Panel titles (default: the condition names).
    top_n_m : float
        Upper end of the log axis [N m]; a diverging run's error leaves the panel there.
    onset : float
        Fault onset [s], marked by a grey dashed line in the fault columns.

    Returns
    -------
    Figure
        One row per airframe, one column per condition: ``|M_achieved - M_demanded|`` [N m] on a
        log axis; errors below 1e-9 N m (an exact allocation: its error is at rounding, near
        1e-15 N m) are drawn at 1e-9, so an exact allocation is a flat line at the bottom.
        A diverged run's curve stops at an X.
    """
    titles = titles or {}
    t_end = _t_end(results)
    airframes = list(dict.fromkeys(af for af, _, _ in results))
    laws = list(dict.fromkeys(law for _, law, _ in results))
    fig, axes = plt.subplots(len(airframes), len(conditions), sharex=True, sharey=True, squeeze=False,
                             figsize=(3.9 * len(conditions), 2.6 * len(airframes) + 1.2), layout="constrained")
    for r, af in enumerate(airframes):
        for c, cond in enumerate(conditions):
            ax = axes[r, c]
            ax.set_yscale("log")
            ax.set_ylim(_ALLOC_FLOOR_N_M / 3.0, top_n_m)
            ax.set_xlim(0.0, t_end)
            _time_ticks(ax)
            gone = []
            for law in laws:
                res = results.get((af, law, cond))
                if res is None:
                    continue
                style = dict(_STYLE.get(law, {}))
                err = res.alloc_error[:, 1:]
                norm = np.maximum(np.sqrt(np.einsum("ij,ij->i", err, err)), _ALLOC_FLOOR_N_M)
                ax.plot(res.t, norm, label=_label(law), **style)
                if res.status != "completed":
                    _mark_divergence(ax, res, float(norm[-1]), style.get("color"))
                    gone.append(f"{_SHORT.get(law, _label(law))} {res.t_stop:.2f} s")
            ax.grid(alpha=0.3, which="major")
            _onset_line(ax, onset if cond != "healthy" else None)
            head = titles.get((af, cond), f"{af}, {cond}")
            ax.set_title(head + ("\ndiverged: " + ", ".join(gone) if gone else "\nall laws completed"), fontsize=8)
        axes[r, 0].set_ylabel("torque alloc. error [N m]")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if any(res.status != "completed" for (_, _, cond), res in results.items() if cond in conditions):
        handles.append(Line2D([], [], color="0.5", **_DIVERGED))
        labels.append("X: the run diverged, its curve stops")
    handles.append(Line2D([], [], color="0.45", lw=0.9, ls=(0, (4, 2))))
    labels.append(f"fault onset, t = {onset:g} s")
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    fig.suptitle("Allocation error: norm of the torque achieved minus the torque demanded\n"
                 f"(exact to rounding below 1e{round(np.log10(_ALLOC_FLOOR_N_M))} N m, drawn at the bottom line)",
                 fontsize=11)
    return fig


# --- sensing in the loop (Table 4, Figs 21-22) ---------------------------------------------------------

_SMOOTH_LAWS = ("rastc", "rastc_nocuc")  # the laws whose torque shows the sensor noise at its own scale


def _room_above(ax, curves, width: float = 0.42, height: float = 0.38) -> None:
    """Widen ax's y-range upwards so that an inset of :func:`_zoom_inset`'s size at the top right
    covers none of ``curves`` ((t, y) pairs), whichever of them the inset repeats."""
    x_lo, x_hi = ax.get_xlim()
    y_lo, y_hi = ax.get_ylim()
    span = x_lo + (1.0 - width - 0.035) * (x_hi - x_lo)
    under = [np.asarray(y)[(np.asarray(t) >= span) & np.isfinite(y)] for t, y in curves]
    under = np.concatenate(under) if under else np.empty(0)
    if len(under):
        free = 1.0 - height - 0.13 - 2.0 * 0.03  # as in _zoom_inset: the panel beside the inset and its labels
        ax.set_ylim(y_lo, y_hi + max(0.0, y_lo + (float(under.max()) - y_lo) / free - y_hi))


def sensing_torque_figure(results: Mapping[str, Result], reference: Mapping[str, Result] | None = None,
                          zoom: tuple[float, float] | None = None,
                          title: str = "Control torques with simulated sensors"):
    """Commanded torques u of every law with sensors in the loop, one panel per body axis (Fig 21).

    Parameters
    ----------
    results : mapping of controller -> Result
        The runs with sensors; SMC is drawn first, as a band, so the smooth laws stay visible.
    reference : mapping of controller -> Result, optional
        The same laws with perfect sensing: their torques are drawn in the insets as thin black
        lines, and their chattering is given in the legend.
    zoom : (t0, t1), optional
        Window [s] of each panel's inset; default the first 100 ms of :func:`steady_window`.
    title : str
        The first line of the figure title.

    Returns
    -------
    Figure
        Three panels of u [N m] against time [s]. Each inset zooms on the window with the torques
        of RASTC and RASTC without CUC as the zero-order hold the plant receives, with the
        y-limits of their data, so the sensor noise in the torque shows; SMC's switching (a band
        of +-eta J through the window) is left out of the insets, and each panel's y-range is
        widened upwards so that the inset, at its top right, covers no law's curve.
    """
    order = [k for k in _TORQUE_ORDER if k in results] + [k for k in results if k not in _TORQUE_ORDER]
    first = next(iter(results.values()))
    if zoom is None:
        t0 = steady_window(first)[0]
        zoom = (t0, t0 + 0.1)
    reference = reference or {}
    smooth = [k for k in results if k in _SMOOTH_LAWS] or list(results)
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 8.4), sharex=True, layout="constrained")
    for i, ax in enumerate(axes):
        for key in order:
            res = results[key]
            style = dict(_STYLE.get(key, {}))
            if key == "smc":  # a band at the scale of the run
                style.update(lw=0.5, ls="-")
            ax.plot(res.t, res.u[:, i], label=_label(key), alpha=0.55 if key == "smc" else 1.0, **style)
        ax.set_ylabel(f"$u_{{{_sym(i)}}}$ [N m]")
        ax.grid(alpha=0.3)
        _room_above(ax, [(results[k].t, results[k].u[:, i]) for k in order])
        series = [(results[k].t, results[k].u[:, i], {**_STYLE.get(k, {}), "lw": 0.9, "ls": "-"}, _label(k))
                  for k in smooth]
        ins = _zoom_inset(ax, series, zoom, steps=True)
        for k in smooth:
            ref = reference.get(k)
            if ref is not None:
                m = (ref.t >= zoom[0]) & (ref.t <= zoom[1])
                ins.plot(ref.t[m], ref.u[m, i], color="k", lw=0.8, ls=(0, (2, 1.5)), zorder=4)
    axes[-1].set_xlabel("time [s]")
    lines = dict(zip(order, axes[0].get_lines()))
    names = []
    for k in results:
        text = f"{_label(k)}: chattering {results[k].metrics.chattering:.4g} N m/s"
        if k in reference:
            text += f" ({reference[k].metrics.chattering:.4g} with perfect sensing)"
        names.append(text)
    handles = [lines[k] for k in results]
    if any(k in reference for k in smooth):
        handles.append(Line2D([], [], color="k", lw=0.8, ls=(0, (2, 1.5))))
        names.append("insets, dotted: the same law with perfect sensing")
    fig.legend(handles, names, loc="outside lower center", ncol=1, fontsize=8)
    shown = " and ".join(_label(k) for k in smooth)
    fig.suptitle(f"{title}\ninsets: t in [{zoom[0]:g}, {zoom[1]:g}] s ({1e3 * (zoom[1] - zoom[0]):.0f} ms, "
                 f"zero-order hold), {shown} only", fontsize=10)
    return fig


def sensing_indices_figure(results: Mapping[tuple[str, str, str], Result], titles: Mapping[str, str] | None = None,
                           plant_titles: Mapping[str, str] | None = None):
    """Chattering and ISE of every law under every sensing condition, per plant (Fig 22).

    Parameters
    ----------
    results : mapping of (plant, controller, sensing) -> Result
        As returned by :func:`tiltri.study.run_sensing`.
    titles : mapping of sensing -> str, optional
        The conditions in words (default their names).
    plant_titles : mapping of plant -> str, optional
        Column titles (default the plant names).

    Returns
    -------
    Figure
        One column per plant; upper row: chattering [N m/s], lower row: ISE of the true tracking
        error Z - y_d [deg^2 s], both on log axes, one group of bars per sensing condition, one
        bar per law, its value above it. A short black bar on an ISE bar marks the ISE of the
        error the law received (from the attitude estimate) where it differs by more than 1 %. A
        diverged run has no bar, an X at the bottom.
    """
    titles = titles or {}
    plant_titles = plant_titles or {}
    plants = list(dict.fromkeys(p for p, _, _ in results))
    laws = list(dict.fromkeys(law for _, law, _ in results))
    conds = list(dict.fromkeys(c for _, _, c in results))
    fig, axes = plt.subplots(2, len(plants), figsize=(6.4 * len(plants), 8.0), sharex=True, sharey="row",
                             squeeze=False, layout="constrained")
    width = 0.8 / max(len(laws), 1)
    x = np.arange(len(conds))
    seen_marker = diverged = False
    for c, plant in enumerate(plants):
        for j, law in enumerate(laws):
            color = _STYLE.get(law, {}).get("color")
            pos = x - 0.4 + (j + 0.5) * width
            for r, key in enumerate(("chattering", "ise")):
                ax = axes[r, c]
                for k, cond in enumerate(conds):
                    res = results.get((plant, law, cond))
                    if res is None:
                        continue
                    if res.status != "completed":
                        ax.plot([pos[k]], [0.04], color=color, transform=ax.get_xaxis_transform(), **_DIVERGED)
                        diverged = True
                        continue
                    if key == "chattering":
                        value = res.metrics.chattering
                    else:
                        value = float(np.trapezoid(np.einsum("ij,ij->i", res.Z - res.y_d, res.Z - res.y_d), res.t))
                        value *= (180.0 / np.pi) ** 2
                        law_value = res.metrics.ise_deg2s
                        if abs(law_value - value) > 0.01 * value:
                            ax.plot([pos[k] - 0.42 * width, pos[k] + 0.42 * width], [law_value] * 2, color="k", lw=2.0,
                                    zorder=4, solid_capstyle="butt")
                            seen_marker = True
                    ax.bar(pos[k], value, width * 0.92, color=color, label=_label(law) if k == 0 else None)
                    ax.text(pos[k], value * 1.08, f"{value:.3g}" if value < 1e3 else f"{value:.0f}", ha="center",
                            va="bottom", rotation=90, fontsize=6.5)
        for r in range(2):
            ax = axes[r, c]
            ax.set_yscale("log")
            ax.set_axisbelow(True)
            ax.grid(alpha=0.3, axis="y", which="both")
        axes[1, c].set_xticks(x, [titles.get(cond, cond) for cond in conds], fontsize=7.5, rotation=20, ha="right")
        axes[0, c].set_title(plant_titles.get(plant, plant), fontsize=10)
    for r in range(2):
        lo, hi = axes[r, 0].get_ylim()
        axes[r, 0].set_ylim(lo, hi * 6.0)  # room for the values above the bars
    axes[0, 0].set_ylabel("chattering [N m/s]")
    axes[1, 0].set_ylabel(r"ISE of $Z - y_d$ [deg$^2$ s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if seen_marker:
        handles.append(Line2D([], [], color="k", lw=2.0))
        labels.append("ISE of the error the law received (from the attitude estimate)")
    if diverged:
        handles.append(Line2D([], [], color="0.5", **_DIVERGED))
        labels.append("X: the run diverged")
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    fig.suptitle("Chattering and tracking of the three laws with simulated sensors (Table 4)")
    return fig


# ---- the contest (tiltri contest) -------------------------------------------------------------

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

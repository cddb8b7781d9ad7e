"""The paper's study on the rotor-level vehicle (docs/vehicle.md): the three laws on three
airframes, healthy and under rotor and servo faults, Table 3 and Figs 14-20 (``tiltri vehicle``)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib.lines import Line2D

from .._io import write_text
from ..controllers import PAPER_CONTROLLERS
from ..scenario import Scenario, parse_scenario, read_toml, recording_reads
from ..simulate import Result, simulate
from ._common import begin_study, bundled_scenario, metrics_table_csv, metrics_table_md, write_manifest
from ._style import AXES, _DIVERGED, _SHORT, _STYLE, _label, _sym, event_legend, mark_events, plt, save

__all__ = ["run_vehicle", "vehicle_variant", "vehicle_row", "vehicle_condition_title", "vehicle_errors_figure",
           "vehicle_actuators_figure", "vehicle_alloc_error_figure", "VEHICLE_AIRFRAMES", "VEHICLE_CONDITIONS",
           "VEHICLE_COLUMNS", "VEHICLE_ONSET_S", "VEHICLE_SERVO", "VEHICLE_FIGURE_CONDITIONS", "ROTOR_NAMES"]

VEHICLE_AIRFRAMES = ("tricopter_tail", "tilt_front", "tilt_all")
#: onset of every fault condition [s]: 2 s after the command step at 10 s, so that the window after
#: it (to the end, 20 s) holds the fault's effect alone (docs/metrics.md)
VEHICLE_ONSET_S = 12.0
VEHICLE_CONDITIONS = ("healthy", "tail_rotor_eta0.6", "front_left_rotor_eta0.6", "servo_stuck", "servo_rate_10deg_s")
#: "the servo" of the servo conditions: the tail's on tricopter_tail and tilt_all, the front left's on
#: tilt_front (whose tail is fixed); rotor 0 front left, 1 front right, 2 tail
VEHICLE_SERVO = {"tricopter_tail": 2, "tilt_front": 0, "tilt_all": 2}
VEHICLE_COLUMNS = ("airframe", "controller", "condition", "status", "ise_deg2s", "e1_max_after_onset_deg",
                   "recovery_s", "saturated_fraction", "alloc_error_max_n_m", "altitude_lost_m", "crashed")
#: the Table 3 conditions the vehicle figures show: healthy, a rotor fault and a servo fault
VEHICLE_FIGURE_CONDITIONS = ("healthy", "tail_rotor_eta0.6", "servo_stuck")
ROTOR_NAMES = ("front left", "front right", "tail")
_ROTOR_STYLE = (dict(color="C0", lw=1.1), dict(color="C1", lw=1.1, ls="--"), dict(color="C2", lw=1.1, ls="-."))
_ERROR_CAP_DEG = 30.0  # with no completed run in a row, its y-range ends where the first error passes this [deg]
_ALLOC_FLOOR_N_M = 1e-9  # allocation errors below this (exact to rounding) are drawn at it [N m]


def vehicle_condition_title(airframe: str, condition: str) -> str:
    """A condition in words, for figure titles: which rotor or servo, what fault, from when."""
    servo = "tail" if VEHICLE_SERVO[airframe] == 2 else "front-left"
    return {"healthy": "healthy",
            "tail_rotor_eta0.6": rf"tail rotor $\eta$ = 0.6 from {VEHICLE_ONSET_S:g} s",
            "front_left_rotor_eta0.6": rf"front-left rotor $\eta$ = 0.6 from {VEHICLE_ONSET_S:g} s",
            "servo_stuck": f"{servo} servo stuck from {VEHICLE_ONSET_S:g} s",
            "servo_rate_10deg_s": f"{servo} servo at 10 deg/s from {VEHICLE_ONSET_S:g} s"}[condition]


def _vehicle_faults(airframe: str, condition: str) -> list[dict]:
    """The ``[[vehicle.faults]]`` tables of a Table 3 condition."""
    onset, servo = VEHICLE_ONSET_S, VEHICLE_SERVO[airframe]
    faults = {
        "healthy": [],
        "tail_rotor_eta0.6": [{"time_s": onset, "rotor": 2, "effectiveness": 0.6}],
        "front_left_rotor_eta0.6": [{"time_s": onset, "rotor": 0, "effectiveness": 0.6}],
        "servo_stuck": [{"time_s": onset, "servo": servo, "stuck": True}],
        "servo_rate_10deg_s": [{"time_s": onset, "servo": servo, "rate_deg_s": 10.0}],
    }
    if condition not in faults:
        raise ValueError(f"unknown vehicle condition {condition!r} (allowed: {', '.join(VEHICLE_CONDITIONS)})")
    return faults[condition]


def vehicle_variant(airframe: str, condition: str, base: dict | None = None) -> Scenario:
    """A Table 3 scenario: vehicle_paper.toml on ``airframe`` under ``condition`` (built as data,
    no file per variant).

    Parameters
    ----------
    airframe : str
        One of :data:`VEHICLE_AIRFRAMES`.
    condition : str
        One of :data:`VEHICLE_CONDITIONS`; every fault starts at :data:`VEHICLE_ONSET_S`.
    base : dict, optional
        The parsed vehicle_paper.toml (``tiltri.scenario.read_toml``), to read it once for many variants.
    """
    data = copy.deepcopy(base if base is not None else read_toml(bundled_scenario("vehicle_paper")))
    data["name"] = f"vehicle_paper/{airframe}/{condition}"
    data["vehicle"]["airframe"] = airframe
    data["vehicle"]["faults"] = _vehicle_faults(airframe, condition)
    return parse_scenario(data, f"vehicle_paper.toml [{airframe}, {condition}]")


def vehicle_row(airframe: str, condition: str, res: Result, onset: float = VEHICLE_ONSET_S) -> dict:
    """One row of Table 3 from a run.

    ``e1_max_after_onset_deg`` is the largest Euclidean norm of e1 over the samples after ``onset``
    [deg]: no set-point changes there, so in a fault row it is the fault's effect, and the healthy
    row of the same law gives the same window without the fault; ``recovery_s`` the recovery time
    after the fault's onset (``Metrics.recovery_s``, docs/metrics.md), over the window from the
    onset to the end of the run; NaN when healthy or not recovered by the end. A diverged run
    keeps its row: status "diverged", every index NaN, crashed true.
    """
    row = {"airframe": airframe, "controller": res.controller, "condition": condition, "status": res.status}
    if res.status != "completed":
        nan = float("nan")
        return {**row, "ise_deg2s": nan, "e1_max_after_onset_deg": nan, "recovery_s": nan, "saturated_fraction": nan,
                "alloc_error_max_n_m": nan, "altitude_lost_m": nan, "crashed": True}
    vm = res.vehicle_metrics
    after = res.t > onset
    e1 = np.rad2deg(np.sqrt(np.einsum("ij,ij->i", res.e1[after], res.e1[after])))
    return {**row, "ise_deg2s": res.metrics.ise_deg2s, "e1_max_after_onset_deg": float(e1.max()),
            "recovery_s": res.metrics.recovery_s,
            "saturated_fraction": vm.saturated_fraction, "alloc_error_max_n_m": vm.alloc_error_max_n_m,
            "altitude_lost_m": vm.altitude_lost_m, "crashed": vm.crashed}


def run_vehicle(out_dir: str | Path = "out/vehicle", airframes: tuple[str, ...] = VEHICLE_AIRFRAMES,
                conditions: tuple[str, ...] = VEHICLE_CONDITIONS, series: bool = True):
    """The paper's study on the rotor-level vehicle (Table 3, Figs 14-20): every airframe with every
    law under every condition, each a variant of vehicle_paper.toml; then the series and the
    manifest (:func:`write_manifest`).

    Returns
    -------
    results : dict[tuple[str, str, str], Result]
        Keyed by (airframe, controller, condition).
    rows : list[dict]
        Table 3 rows (:data:`VEHICLE_COLUMNS`), airframe by airframe, law by law, condition by condition.
    """
    out = begin_study(out_dir)
    with recording_reads() as inputs:
        base = read_toml(bundled_scenario("vehicle_paper"))
        variants = {(af, cond): vehicle_variant(af, cond, base) for af in airframes for cond in conditions}
    results = {(af, law, cond): simulate(variants[af, cond], law)
               for af in airframes for law in PAPER_CONTROLLERS for cond in conditions}
    rows = [vehicle_row(af, cond, res) for (af, _, cond), res in results.items()]
    write_text(out / "table3.csv", metrics_table_csv(rows, VEHICLE_COLUMNS))
    write_text(out / "table3.md", metrics_table_md(
        rows, VEHICLE_COLUMNS, title=f"Table 3: the three laws on the rotor-level vehicle, faults from {VEHICLE_ONSET_S:g} s"))
    shown = tuple(c for c in VEHICLE_FIGURE_CONDITIONS if c in conditions) or conditions[:1]
    figures = []
    for k, af in enumerate(airframes):
        titles = {cond: vehicle_condition_title(af, cond) for cond in shown}
        figures += save(vehicle_errors_figure(results, af, shown, titles=titles), out,
                        f"fig{14 + k}_vehicle_errors_{af}")
        figures += save(vehicle_actuators_figure(results, af, shown, titles=titles, scenario=variants[af, shown[0]]),
                        out, f"fig{17 + k}_vehicle_actuators_{af}")
    titles = {(af, cond): vehicle_condition_title(af, cond) for af in airframes for cond in shown}
    figures += save(vehicle_alloc_error_figure(results, shown, titles=titles), out, "fig20_vehicle_alloc_error")
    write_manifest(out, "vehicle", ("airframe", "controller", "condition"), results, list(variants.values()),
                   inputs, ["table3"], figures, series)
    return results, rows


# --- figures (Figs 14-20) -------------------------------------------------------------------------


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


def _airframe(airframe: str, scenario: Scenario | None = None):
    """The :class:`~tiltri.scenario.Airframe` a figure draws the limits of: the scenario's, else
    the preset of that name, else None."""
    from ..scenario import Airframe, airframe_presets

    if scenario is not None and scenario.vehicle.airframe is not None:
        return scenario.vehicle.airframe
    presets = airframe_presets()
    return Airframe.model_validate(read_toml(presets[airframe])) if airframe in presets else None


def _servo_rotors(frame, tilt: np.ndarray | None) -> list[int]:
    """Rotors with a tilt servo: from the airframe (an Airframe or None), else those whose tilt ever moves."""
    if frame is not None:
        return [k for k, r in enumerate(frame.rotors) if any(r.hinge)]
    return [] if tilt is None else [k for k in range(tilt.shape[1]) if np.any(tilt[:, k] != 0.0)]


def _limit_lines(axes, limits: Sequence[float], style: dict, name: str, unit: str) -> str:
    """Horizontal lines at ``limits`` on a row of panels that share their y-axis. A limit within
    1.5 times the data's span beyond the data is drawn (the y-range widened to it); one farther
    off is only named, so the curves keep most of the panel. Returns the legend text, e.g.
    ``"tilt limits -10 deg (90 deg: above the panels)"``, or "" where there is no limit."""
    lo, hi = axes[0].get_ylim()
    reach = 1.5 * (hi - lo)
    drawn, notes = [], []
    for x in sorted(set(float(v) for v in limits)):
        if lo - reach <= x <= hi + reach:
            drawn.append(x)
        else:
            notes.append(f"{x:g} {unit}: {'above' if x > hi else 'below'} the panels")
    for ax in axes:
        for x in drawn:
            ax.axhline(x, gid="limit", **style)
    if drawn:
        new_lo, new_hi = min([lo] + drawn), max([hi] + drawn)
        pad = 0.05 * (new_hi - new_lo)
        axes[0].set_ylim(new_lo - (pad if new_lo < lo else 0.0), new_hi + (pad if new_hi > hi else 0.0))
    if not drawn and not notes:
        return ""
    text = f"{name} {', '.join(f'{x:g}' for x in drawn)} {unit}" if drawn else name
    return text + (f" ({'; '.join(notes)})" if notes else "")


def _t_end(results) -> float:
    """The end of the longest run [s]: the common time axis of a figure, also where every run diverged."""
    return max((float(res.t[-1]) for res in results.values() if len(res.t)), default=1.0)


def vehicle_errors_figure(results: Mapping[tuple[str, str, str], Result], airframe: str,
                          conditions: Sequence[str] = VEHICLE_FIGURE_CONDITIONS,
                          titles: Mapping[str, str] | None = None, t_end: float | None = None):
    """Attitude errors of every law on one airframe, healthy and under faults (Figs 14-16).

    Parameters
    ----------
    results : mapping of (airframe, controller, condition) -> Result
        As returned by :func:`run_vehicle`.
    airframe : str
        The airframe drawn.
    conditions : sequence of str
        The columns, in order.
    titles : mapping of condition -> str, optional
        Column titles (default: the condition names).
    t_end : float, optional
        End of the time axis [s], shared by every column; default the end of the longest run.

    Returns
    -------
    Figure
        One column per condition (a subfigure with its own legend), one row per body axis: error
        ``e1`` [deg] of each law against time [s]. Rows share their y-range, that of the runs that
        completed (of all runs up to an error of 30 deg where none did), so a diverging run leaves
        the panel; its curve stops where the run did, at an X, and its legend entry gives the time.
        Every panel marks its runs' command steps and fault onsets (from their scenarios).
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
            mark_events(ax, runs, t_end)
            for law, res in runs.items():
                _mark_divergence(ax, res, float(np.rad2deg(res.e1[-1, i])) if len(res.t) else np.nan,
                                 _STYLE.get(law, {}).get("color"))
        handles, labels = grids[c][0].get_legend_handles_labels()
        if any(res.status != "completed" for res in runs.values()):
            handles.append(Line2D([], [], color="0.5", **_DIVERGED))
            labels.append("X: the run diverged, its curve stops")
        for handle, text in event_legend(runs, t_end):
            handles.append(handle)
            labels.append(text)
        subs[c].legend(handles, labels, loc="outside lower center", ncol=1, fontsize=8)
    fig.suptitle(f"{airframe}: attitude errors of the three laws on the rotor-level vehicle (Table 3)")
    return fig


def vehicle_actuators_figure(results: Mapping[tuple[str, str, str], Result], airframe: str,
                             conditions: Sequence[str] = VEHICLE_FIGURE_CONDITIONS, controller: str = "rastc",
                             titles: Mapping[str, str] | None = None, scenario: Scenario | None = None):
    """Rotor speeds and tilt angles of one law on one airframe, per condition (Figs 17-19).

    Parameters
    ----------
    results : mapping of (airframe, controller, condition) -> Result
        As returned by :func:`run_vehicle`.
    airframe, controller : str
        The airframe and the law drawn.
    conditions : sequence of str
        The columns, in order.
    titles : mapping of condition -> str, optional
        Column titles (default: the condition names).
    scenario : Scenario, optional
        A scenario of the airframe (every condition's variant has the same one): its
        ``vehicle.airframe`` gives the rotor-speed limits and each servo's ``tilt_min_deg`` and
        ``tilt_max_deg``; default the airframe preset of that name.

    Returns
    -------
    Figure
        One column per condition; upper panel: the three rotor speeds [rad/s], lower panel: the
        tilt angles [deg] of the rotors that have a servo (the others are fixed and not drawn);
        dotted lines mark the speed limits and the tilt limits (a limit far beyond the data is
        named at the panel's edge instead), and every panel the command steps and fault onsets.
        A diverged run's curves stop at its last finite state, each at an X, and the column title
        gives the time.
    """
    titles = titles or {}
    t_end = _t_end(results)
    fig, axes = plt.subplots(2, len(conditions), figsize=(3.9 * len(conditions), 6.2), sharex=True, sharey="row",
                             squeeze=False, layout="constrained")
    axes[0, 0].set_xlim(0.0, t_end)
    _time_ticks(axes[0, 0])
    frame = _airframe(airframe, scenario)
    servos: list[int] = _servo_rotors(frame, None) if frame is not None else []
    runs = [r for r in (results.get((airframe, controller, c)) for c in conditions) if r is not None]
    for c, cond in enumerate(conditions):
        res = results.get((airframe, controller, cond))
        ax_w, ax_a = axes[:, c]
        if res is None:
            continue
        servos = _servo_rotors(frame, res.tilt)
        for k in range(res.rotor_speed.shape[1]):
            ax_w.plot(res.t, res.rotor_speed[:, k], label=f"rotor {k} ({ROTOR_NAMES[k]})", **_ROTOR_STYLE[k])
        for k in servos:
            ax_a.plot(res.t, np.rad2deg(res.tilt[:, k]), label=f"rotor {k} ({ROTOR_NAMES[k]})", **_ROTOR_STYLE[k])
        state = "completed" if res.status == "completed" else f"diverged at t = {res.t_stop:.2f} s"
        ax_w.set_title(f"{titles.get(cond, cond)}\n{_label(controller)}: {state}", fontsize=9)
        for ax in (ax_w, ax_a):
            ax.grid(alpha=0.3)
            mark_events(ax, res, t_end)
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
    extra = event_legend(runs, t_end)
    if any(r.status != "completed" for r in runs):
        extra.append((Line2D([], [], color="0.5", **_DIVERGED), "X: the run diverged, its curves stop"))
    if frame is not None:
        limit = dict(color="0.3", lw=1.0, ls=(0, (1, 1.5)))
        text = _limit_lines(axes[0], (frame.rotor_speed_min_rad_s, frame.rotor_speed_max_rad_s), limit,
                            "speed limits", "rad/s")
        extra.append((Line2D([], [], **limit), text))
        tilts = [v for k in servos for v in (frame.rotors[k].tilt_min_deg, frame.rotors[k].tilt_max_deg)]
        tilt_limit = dict(color="0.15", lw=1.0, ls=(0, (2, 1.2)))
        text = _limit_lines(axes[1], tilts, tilt_limit, "tilt limits", "deg")
        if text:
            extra.append((Line2D([], [], **tilt_limit), text))
    fixed = [ROTOR_NAMES[k] for k in range(len(ROTOR_NAMES)) if k not in servos]
    fig.legend(handles + [h for h, _ in extra], labels + [t for _, t in extra], loc="outside lower center",
               ncol=3, fontsize=8)
    note = f" ({' and '.join(fixed)} rotor{'s' if len(fixed) > 1 else ''} without servo: no tilt drawn)" \
        if fixed and servos else ""
    fig.suptitle(f"{airframe}: rotor speeds and tilt angles of {_label(controller)}{note}")
    return fig


def vehicle_alloc_error_figure(results: Mapping[tuple[str, str, str], Result],
                               conditions: Sequence[str] = VEHICLE_FIGURE_CONDITIONS,
                               titles: Mapping[tuple[str, str], str] | None = None, top_n_m: float = 100.0):
    """Norm of the allocator's torque error over time, every airframe and law (Fig 20).

    Parameters
    ----------
    results : mapping of (airframe, controller, condition) -> Result
    conditions : sequence of str
        The rows.
    titles : mapping of (airframe, condition) -> str, optional
        Panel titles, the condition in words on that airframe (default: the condition names).
    top_n_m : float
        Upper end of the log axis [N m]; a diverging run's error leaves the panel there.

    Returns
    -------
    Figure
        One column per airframe (a subfigure titled with the airframe's name), one row per
        condition: ``|M_achieved - M_demanded|`` [N m] on a log axis; errors below 1e-9 N m (an
        exact allocation: its error is at rounding, near 1e-15 N m) are drawn at 1e-9, so an exact
        allocation is a flat line at the bottom. Every panel marks its runs' command steps and
        fault onsets; a diverged run's curve stops at an X.
    """
    titles = titles or {}
    t_end = _t_end(results)
    airframes = list(dict.fromkeys(af for af, _, _ in results))
    laws = list(dict.fromkeys(law for _, law, _ in results))
    fig = plt.figure(figsize=(3.9 * len(airframes), 2.6 * len(conditions) + 1.4), layout="constrained")
    subs = np.atleast_1d(fig.subfigures(1, len(airframes), wspace=0.01))
    axes = np.empty((len(conditions), len(airframes)), dtype=object)
    for c, af in enumerate(airframes):
        subs[c].suptitle(af, fontsize=11, fontweight="bold")
        # axes shared within a column only: matplotlib redraws the whole figure whenever a limit
        # changes on an axis shared with another subfigure's; every panel sets the same limits
        first = None
        for r, cond in enumerate(conditions):
            ax = subs[c].add_subplot(len(conditions), 1, r + 1, sharex=first, sharey=first)
            first = first or ax
            axes[r, c] = ax
            ax.set_yscale("log")
            ax.set_ylim(_ALLOC_FLOOR_N_M / 3.0, top_n_m)
            ax.set_xlim(0.0, t_end)
            _time_ticks(ax)
            gone, runs = [], []
            for law in laws:
                res = results.get((af, law, cond))
                if res is None:
                    continue
                runs.append(res)
                style = dict(_STYLE.get(law, {}))
                err = res.alloc_error[:, 1:]
                norm = np.maximum(np.sqrt(np.einsum("ij,ij->i", err, err)), _ALLOC_FLOOR_N_M)
                ax.plot(res.t, norm, label=_label(law), **style)
                if res.status != "completed":
                    _mark_divergence(ax, res, float(norm[-1]), style.get("color"))
                    gone.append(f"{_SHORT.get(law, _label(law))} {res.t_stop:.2f} s")
            ax.grid(alpha=0.3, which="major")
            mark_events(ax, runs, t_end)
            head = titles.get((af, cond), cond)
            ax.set_title(head + ("\ndiverged: " + ", ".join(gone) if gone else "\nall laws completed"), fontsize=8)
            if c == 0:
                ax.set_ylabel("torque alloc. error [N m]")
            else:
                ax.tick_params(labelleft=False)
            if r < len(conditions) - 1:
                ax.tick_params(labelbottom=False)
            else:
                ax.set_xlabel("time [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    shown = [res for (_, _, cond), res in results.items() if cond in conditions]
    if any(res.status != "completed" for res in shown):
        handles.append(Line2D([], [], color="0.5", **_DIVERGED))
        labels.append("X: the run diverged, its curve stops")
    for handle, text in event_legend(shown, t_end):
        handles.append(handle)
        labels.append(text)
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    fig.suptitle("Allocation error: norm of the torque achieved minus the torque demanded\n"
                 f"(exact to rounding below 1e{round(np.log10(_ALLOC_FLOOR_N_M))} N m, drawn at the bottom line)",
                 fontsize=11)
    return fig

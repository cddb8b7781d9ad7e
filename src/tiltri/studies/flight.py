"""The flight study (docs/flight.md, ``tiltri flight``): every law as the inner loop of the position
flight stack, on the three airframes, healthy and under rotor and servo faults, with the fault-blind
(passive) and the reconfiguring (active) allocation, navigating on the true state and on the
navigation filter: Table 5 and Figs 23-27.

The mission of every run (scenarios/flight.toml): hold the start, a fault at
:data:`FLIGHT_ONSET_S`, a 5 m waypoint north at 10 s, in moderate turbulence and a 5 m/s mean wind,
read through an ICM-42688-P class IMU and the attitude estimator; the filter's rows add
flight_nav.toml's GNSS, barometer and magnetometer and fly on the error-state Kalman filter.
"""

from __future__ import annotations

import copy
import json
import math
import os
from importlib import resources
from pathlib import Path
from typing import Mapping

import numpy as np

from .._io import write_text
from ..campaign.config import _parse_path, _put
from ..campaign.engine import parallel_map
from ..campaign.loading import _base_data
from ..controllers import CORE_CONTROLLERS
from ..scenario import Scenario, parse_scenario, read_toml, recording_reads
from ..simulate import Result, simulate
from ._common import begin_study, bundled_scenario, metrics_table_csv, metrics_table_md, write_manifest
from ._style import _SHORT, _STYLE, mark_events, plt, save

__all__ = ["run_flight", "write_flight_gains", "flight_variant", "flight_row", "flight_gains", "FLIGHT_AIRFRAMES", "FLIGHT_CONDITIONS",
           "FLIGHT_COLUMNS", "FLIGHT_ONSET_S", "FLIGHT_ALLOCATIONS", "FLIGHT_NAVIGATIONS", "FLIGHT_LAWS", "FLIGHT_FIGURE_LAW",
           "flight_conditions", "navigation_figure"]

FLIGHT_AIRFRAMES = ("tricopter_tail", "tilt_front", "tilt_all")
#: every law of the core, each the inner loop of the stack
FLIGHT_LAWS: tuple[str, ...] = tuple(CORE_CONTROLLERS)
FLIGHT_ONSET_S = 8.0  #: onset of every fault condition [s], 2 s before the waypoint
FLIGHT_ALLOCATIONS = ("passive", "active")
#: what the stack navigates on: the plant's true state, or the navigation filter on IMU, GNSS, barometer
#: and magnetometer (scenarios/flight_nav.toml's [navigation] and sensors)
FLIGHT_NAVIGATIONS = ("truth", "eskf")
#: the conditions of every airframe; tilt_all adds "rotor_lost" (the tail rotor at eta 0)
FLIGHT_CONDITIONS = ("healthy", "tail_rotor_eta0.6", "front_left_rotor_eta0.6", "servo_stuck", "servo_rate_10deg_s")
#: "the servo" of the servo conditions, as in Table 3: the tail's, the front left's on tilt_front
FLIGHT_SERVO = {"tricopter_tail": 2, "tilt_front": 0, "tilt_all": 2}
FLIGHT_COLUMNS = ("airframe", "law", "condition", "allocation", "navigation", "status", "max_position_error_m",
                  "final_position_error_m", "rms_attitude_error_deg", "detection_time_s", "lost_axes", "crashed",
                  "energy_wh", "nav_position_error_max_m", "nav_attitude_error_max_deg")
#: the law of the figures (its passive and active runs side by side)
FLIGHT_FIGURE_LAW = "rastc"
#: the effort weight of the tuned gains the study flies (scenarios/contest_flight_AIRFRAME.toml)
FLIGHT_GAINS_EFFORT = 0.1
#: Fig 27: the navigation filter's runs of the figures' law on this airframe, active allocation
NAV_FIGURE_AIRFRAME = "tricopter_tail"
NAV_FIGURE_CONDITIONS = ("healthy", "tail_rotor_eta0.6")
_AXIS_NAMES = {1: "thrust", 2: "roll", 4: "pitch", 8: "yaw", 16: "Fx", 32: "Fy"}


def flight_conditions(airframe: str) -> tuple[str, ...]:
    """The conditions of ``airframe``: :data:`FLIGHT_CONDITIONS`, and ``rotor_lost`` on tilt_all."""
    return FLIGHT_CONDITIONS + (("rotor_lost",) if airframe == "tilt_all" else ())


def _faults(airframe: str, condition: str) -> list[dict]:
    onset, servo = FLIGHT_ONSET_S, FLIGHT_SERVO[airframe]
    faults = {
        "healthy": [],
        "tail_rotor_eta0.6": [{"time_s": onset, "rotor": 2, "effectiveness": 0.6}],
        "front_left_rotor_eta0.6": [{"time_s": onset, "rotor": 0, "effectiveness": 0.6}],
        "servo_stuck": [{"time_s": onset, "servo": servo, "stuck": True}],
        "servo_rate_10deg_s": [{"time_s": onset, "servo": servo, "rate_deg_s": 10.0}],
        "rotor_lost": [{"time_s": onset, "rotor": 2, "effectiveness": 0.0}],
    }
    if condition not in faults or condition not in flight_conditions(airframe):
        raise ValueError(f"unknown flight condition {condition!r} for {airframe} "
                         f"(allowed: {', '.join(flight_conditions(airframe))})")
    return faults[condition]


def flight_gains(law: str, airframe: str) -> dict[str, float]:
    """The gains the flight study gives ``law`` on ``airframe``: its tuning in the position flight
    stack on that airframe (``make flight-gains``: scenarios/contest_flight_AIRFRAME.toml, CMA-ES with
    the same budget for every law on the hold-and-waypoint mission in wind and turbulence, effort
    weight 0.1; docs/flight.md), as scenario keys (``control.attitude_gain_1_s[0]``); {} for a law
    the file does not hold."""
    path = resources.files("tiltri") / "scenarios" / "gains" / f"flight_{airframe}.json"
    data = json.loads(path.read_text())
    for t in data["tunings"]:
        if t["law"] == law and math.isclose(t["effort_weight"], FLIGHT_GAINS_EFFORT) and t["gains"]:
            return dict(t["gains"])
    return {}


def write_flight_gains(tuned: str | Path, out: str | Path) -> None:
    """Keep the gains of a contest's tuned.json (``make contest``: the vehicle contest's) as the flight
    study's gains file: its contest, digest, training set and per law and effort weight the gains."""
    d = json.loads(Path(tuned).read_text())
    keep = {"contest": d["contest"], "digest": d["digest"], "train": d["train"], "budget": d["budget"],
            "tunings": [{k: t[k] for k in ("law", "effort_weight", "gains", "objective", "train_failures")}
                        for t in d["tunings"]]}
    write_text(Path(out), json.dumps(keep, indent=1) + "\n")


def _navigation_sections(nav_base: dict | None = None) -> dict:
    """What the filter rows add to flight.toml: flight_nav.toml's [navigation] and its GNSS, barometer
    and magnetometer (the IMU and its seed are flight.toml's)."""
    nav = nav_base if nav_base is not None else read_toml(bundled_scenario("flight_nav"))
    return {"navigation": copy.deepcopy(nav["navigation"]),
            "sensors": {k: copy.deepcopy(nav["sensors"][k]) for k in ("gnss", "baro", "mag")}}


def flight_variant(airframe: str, law: str, condition: str, allocation: str, base: dict | None = None,
                   gains: str = "tuned", navigation: str = "truth", nav_base: dict | None = None) -> Scenario:
    """A Table 5 scenario: flight.toml on ``airframe`` under ``condition`` with ``allocation``
    ("passive" or "active"); ``gains`` "tuned" gives ``law`` :func:`flight_gains` of the airframe,
    "paper" keeps the scenario's (the paper's). ``navigation`` "truth" flies on the plant's state,
    "eskf" on the navigation filter with flight_nav.toml's sensors and settings (``nav_base``: that
    file's data, to read it once for many variants)."""
    return parse_scenario(*_variant_data(airframe, law, condition, allocation, base, gains, navigation, nav_base))


def _variant_data(airframe: str, law: str, condition: str, allocation: str, base: dict | None, gains: str,
                  navigation: str, nav_base: dict | None) -> tuple[dict, str]:
    """The data and source name :func:`flight_variant` parses."""
    if navigation not in FLIGHT_NAVIGATIONS:
        raise ValueError(f"navigation must be one of {', '.join(FLIGHT_NAVIGATIONS)}, not {navigation!r}")
    data = copy.deepcopy(base if base is not None else read_toml(bundled_scenario("flight")))
    data["name"] = f"flight/{airframe}/{law}/{condition}/{allocation}" + ("/eskf" if navigation == "eskf" else "")
    data["vehicle"]["airframe"] = airframe
    data["vehicle"]["faults"] = _faults(airframe, condition)
    data.setdefault("fault_tolerance", {})["allocation"] = allocation
    if navigation == "eskf":
        nav = _navigation_sections(nav_base)
        data["navigation"] = nav["navigation"]
        data.setdefault("sensors", {}).update(nav["sensors"])
    if gains == "tuned":  # on the whole scenario, every [control] block at its value or default
        data = _base_data(parse_scenario(data, "flight.toml"))
        for key, value in flight_gains(law, airframe).items():
            _put(data, _parse_path(key), value)
    elif gains != "paper":
        raise ValueError(f"gains must be 'tuned' or 'paper', not {gains!r}")
    return data, f"flight.toml [{airframe}, {law}, {condition}, {allocation}, {navigation}]"


def _target_error(res: Result) -> np.ndarray:
    """Distance [m] from the vehicle to the mission's set-point at each row (horizontal only where the
    set-point leaves the down axis free: a landing)."""
    d = res.position - res.position_sp
    free = np.isnan(d)
    d = np.where(free, 0.0, d)
    return np.sqrt(np.einsum("ij,ij->i", d, d))


def _lost_names(mask: int) -> str:
    return "+".join(name for bit, name in _AXIS_NAMES.items() if mask & bit) or "none"


def flight_row(airframe: str, law: str, condition: str, allocation: str, res: Result,
               onset: float = FLIGHT_ONSET_S, navigation: str = "truth") -> dict:
    """One row of Table 5 from a run.

    ``max_position_error_m``: the largest distance from the vehicle to the mission's position
    set-point after ``onset`` (horizontal only while landing); ``final_position_error_m``: that
    distance at the last row; ``rms_attitude_error_deg``: the RMS over the run of ‖e1‖, the
    attitude's distance from the reference the position loop set; ``detection_time_s``: from the
    onset to the first sample at which the detector declared a fault (NaN when it declared none; a
    declaration before the onset is a false alarm and is given as a negative time);
    ``lost_axes``: what the allocator reported it could no longer produce; ``crashed``: the run
    diverged or met the ground faster or more tilted than a landing; ``energy_wh`` the pack's;
    with the filter (``navigation`` "eskf"), ``nav_position_error_max_m`` and
    ``nav_attitude_error_max_deg``: the largest distance from the filter's position to the true one
    and the largest wrapped |nav_attitude - Z| over the axes, over the run (NaN on the truth).
    """
    row = {"airframe": airframe, "law": law, "condition": condition, "allocation": allocation,
           "navigation": navigation, "status": res.status}
    nan = float("nan")
    err = _target_error(res)
    after = res.t > onset
    declared = np.flatnonzero(res.fault_flags > 0)
    detection = float(res.t[declared[0]] - onset) if declared.size else nan
    e1 = np.rad2deg(np.sqrt(np.einsum("ij,ij->i", res.e1, res.e1)))
    vm = res.vehicle_metrics
    return {**row,
            "max_position_error_m": float(err[after].max()) if after.any() else nan,
            "final_position_error_m": float(err[-1]),
            "rms_attitude_error_deg": float(np.sqrt(np.mean(e1 ** 2))),
            "detection_time_s": detection,
            "lost_axes": _lost_names(int(res.lost.max())),
            "crashed": bool(res.status in ("diverged", "crashed")),
            "energy_wh": vm.energy_wh if vm is not None and res.status != "diverged" else nan,
            **_nav_errors(res)}


def _nav_errors(res: Result) -> dict:
    nan = float("nan")
    if res.nav_position is None:
        return {"nav_position_error_max_m": nan, "nav_attitude_error_max_deg": nan}
    dp = res.nav_position - res.position
    att = np.abs(np.angle(np.exp(1j * (res.nav_attitude - res.Z))))
    return {"nav_position_error_max_m": float(np.sqrt(np.einsum("ij,ij->i", dp, dp)).max()),
            "nav_attitude_error_max_deg": float(np.rad2deg(att.max()))}


def _flight_run(_shared, task):
    """One Table 5 run on a worker, from the variant's data and source: (row, the Result when the
    figures keep it, else None)."""
    key, (data, source), keep = task
    res = simulate(parse_scenario(data, source), key[1])
    return flight_row(*key[:4], res, navigation=key[4]), (res if keep else None)


def run_flight(out_dir: str | Path = "out/flight", airframes: tuple[str, ...] = FLIGHT_AIRFRAMES,
               laws: tuple[str, ...] = FLIGHT_LAWS, allocations: tuple[str, ...] = FLIGHT_ALLOCATIONS,
               conditions: tuple[str, ...] | None = None, series: bool = True, gains: str = "tuned",
               navigations: tuple[str, ...] = FLIGHT_NAVIGATIONS, workers: int | None = None,
               figures: bool = True):
    """The flight study (Table 5, Figs 23-27): every airframe x law x condition x allocation x
    navigation, on ``workers`` local processes (default one per CPU; the rows do not depend on it);
    ``figures`` False draws none (the table and the manifest only).

    Returns
    -------
    results : dict[tuple[str, str, str, str, str], Result]
        The runs of the figures' law (:data:`FLIGHT_FIGURE_LAW`), keyed by (airframe, law, condition,
        allocation, navigation): the series and the manifest hold these (a run logs 20 MB; the table
        holds every run).
    rows : list[dict]
        Table 5 rows (:data:`FLIGHT_COLUMNS`), in the order of the keys.
    """
    out = begin_study(out_dir)
    with recording_reads() as inputs:
        base = read_toml(bundled_scenario("flight"))
        nav_base = read_toml(bundled_scenario("flight_nav")) if "eskf" in navigations else None
        for af in airframes:  # the gains files, among the inputs
            flight_gains(laws[0], af)
        keys = [(af, law, cond, alloc, nav) for af in airframes for law in laws
                for cond in (conditions or flight_conditions(af)) if cond in flight_conditions(af)
                for alloc in allocations for nav in navigations]
        data = {k: _variant_data(*k[:4], base, gains, k[4], nav_base) for k in keys}
        variants = {k: parse_scenario(*data[k]) for k in keys}  # checked here; each worker parses its own
    law = FLIGHT_FIGURE_LAW if FLIGHT_FIGURE_LAW in laws else laws[0]
    # a run's log is 20 MB: the rows of every run, the runs of the figures' law kept (and their series)
    tasks = [(i, (k, data[k], k[1] == law)) for i, k in enumerate(keys)]
    done = dict(parallel_map(_flight_run, None, tasks, workers=min(workers or os.cpu_count() or 1, len(tasks))))
    rows = [done[i][0] for i in range(len(keys))]
    results = {k: done[i][1] for i, k in enumerate(keys) if done[i][1] is not None}
    title = (f"Table 5: every law in the position flight stack, faults from {FLIGHT_ONSET_S:g} s, "
             "a 5 m waypoint at 10 s, passive and active allocation, on the true state and on the navigation filter")
    write_text(out / "table5.csv", metrics_table_csv(rows, FLIGHT_COLUMNS))
    write_text(out / "table5.md", metrics_table_md(rows, FLIGHT_COLUMNS, title=title))
    drawn = []
    shown = {af: [c for c in ("healthy", "tail_rotor_eta0.6", "servo_stuck") if c in flight_conditions(af)
                  and (conditions is None or c in conditions)] for af in airframes}
    truth = {k[:4]: res for k, res in results.items() if k[4] == "truth"} if figures else {}
    if truth:
        drawn += save(flight_paths_figure(truth, airframes, law, shown), out, "fig23_flight_paths")
        drawn += save(flight_error_figure(truth, airframes, law, shown), out, "fig24_flight_position_error")
        drawn += save(flight_effectiveness_figure(truth, airframes, law), out, "fig25_flight_effectiveness")
        drawn += save(flight_actuators_figure(truth, airframes, law, shown), out, "fig26_flight_actuators")
    nav_runs = [(k, res) for k, res in results.items() if k[4] == "eskf" and k[0] == NAV_FIGURE_AIRFRAME
                and k[2] in NAV_FIGURE_CONDITIONS and k[3] == "active"]
    if nav_runs and figures:
        drawn += save(navigation_figure(nav_runs), out, "fig27_flight_navigation")
    write_manifest(out, "flight", ("airframe", "law", "condition", "allocation", "navigation"), results,
                   [variants[k] for k in results], inputs, ["table5"], drawn, series)
    return results, rows


# --- figures (Figs 23-27) -------------------------------------------------------------------------

_ALLOC_STYLE = {"passive": dict(color="C3", lw=1.1, ls="--"), "active": dict(color="C0", lw=1.2)}


#: the most samples a smooth curve of the figures draws (every k-th sample past it: at the figures'
#: size nothing shows the difference, and the PDF renders several times faster)
_CURVE_POINTS = 4000


def _every(n: int) -> slice:
    """Every k-th of n samples, k = ceil(n / _CURVE_POINTS), the last one kept: for smooth curves."""
    k = max(1, -(-n // _CURVE_POINTS))
    return slice(None, None, k) if (n - 1) % k == 0 else np.r_[0:n:k, n - 1]


def _get(results, af, law, cond, alloc) -> Result | None:
    return results.get((af, law, cond, alloc))


def _label(res: Result, alloc: str) -> str:
    return alloc + ("" if res.status == "completed" else f" ({res.status} at {res.t_stop:.3g} s)")


def _grid(n_rows: int, n_cols: int, width: float = 3.4, height: float = 2.6):
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(width * n_cols, height * n_rows), squeeze=False,
                             constrained_layout=True)
    return fig, axes


def flight_paths_figure(results: Mapping, airframes, law: str, shown: Mapping[str, list[str]]):
    """Fig 23: top view (north against east) and altitude of the paths, passive and active."""
    conds = max(shown.values(), key=len)
    fig, axes = _grid(len(airframes), 2 * len(conds), width=2.9)
    for i, af in enumerate(airframes):
        for j, cond in enumerate(conds):
            top, alt = axes[i, 2 * j], axes[i, 2 * j + 1]
            for alloc, style in _ALLOC_STYLE.items():
                res = _get(results, af, law, cond, alloc)
                if res is None or cond not in shown[af]:
                    continue
                s = _every(len(res.t))
                top.plot(res.position[s, 1], res.position[s, 0], label=_label(res, alloc), **style)
                alt.plot(res.t[s], -res.position[s, 2], **style)
            top.plot([0], [0], "k+", ms=8)
            top.plot([0], [5], "kx", ms=8)
            top.set_title(f"{af}: {cond}", fontsize=8)
            top.set_xlabel("east [m]")
            top.set_ylabel("north [m]")
            top.set_aspect("equal", adjustable="datalim")
            top.legend(fontsize=6)
            alt.set_xlabel("t [s]")
            alt.set_ylabel("altitude [m]")
            mark_events(alt, [r for a in _ALLOC_STYLE if (r := _get(results, af, law, cond, a)) is not None])
    fig.suptitle(f"{_SHORT.get(law, law)} in the flight stack: top view (+ start, x waypoint) and altitude")
    return fig


def flight_error_figure(results: Mapping, airframes, law: str, shown: Mapping[str, list[str]]):
    """Fig 24: distance to the mission's set-point, passive and active."""
    conds = max(shown.values(), key=len)
    fig, axes = _grid(len(airframes), len(conds))
    for i, af in enumerate(airframes):
        for j, cond in enumerate(conds):
            ax = axes[i, j]
            for alloc, style in _ALLOC_STYLE.items():
                res = _get(results, af, law, cond, alloc)
                if res is None or cond not in shown[af]:
                    continue
                s = _every(len(res.t))
                ax.plot(res.t[s], _target_error(res)[s], label=_label(res, alloc), **style)
            ax.set_title(f"{af}: {cond}", fontsize=8)
            ax.set_xlabel("t [s]")
            ax.set_ylabel("position error [m]")
            ax.legend(fontsize=6)
            mark_events(ax, [r for a in _ALLOC_STYLE if (r := _get(results, af, law, cond, a)) is not None])
    fig.suptitle(f"{_SHORT.get(law, law)}: distance to the position set-point")
    return fig


def flight_effectiveness_figure(results: Mapping, airframes, law: str):
    """Fig 25: the detector's estimate of the faulty rotor's effectiveness against the truth (active)."""
    conds = [c for c in ("tail_rotor_eta0.6", "front_left_rotor_eta0.6", "rotor_lost")]
    fig, axes = _grid(len(airframes), len(conds))
    for i, af in enumerate(airframes):
        for j, cond in enumerate(conds):
            ax = axes[i, j]
            res = _get(results, af, law, cond, "active")
            ax.set_title(f"{af}: {cond}", fontsize=8)
            if res is None:
                ax.set_axis_off()
                continue
            rotor = 0 if cond.startswith("front_left") else 2
            truth = 0.6 if "0.6" in cond else 0.0
            ax.plot(res.t, res.eta_hat[:, rotor], label=r"$\hat\eta$ (rotor %d)" % rotor, **_STYLE.get(law, {}))
            ax.plot(res.t, np.where(res.t < FLIGHT_ONSET_S, 1.0, truth), "k:", lw=1, label=r"true $\eta$")
            declared = np.flatnonzero(res.fault_flags > 0)
            if declared.size:
                ax.axvline(res.t[declared[0]], color="0.5", lw=0.8, ls="--", label="declared")
            ax.set_xlabel("t [s]")
            ax.set_ylabel(r"effectiveness $\eta$ [-]")
            ax.set_xlim(FLIGHT_ONSET_S - 2, FLIGHT_ONSET_S + 4)
            ax.legend(fontsize=6)
    fig.suptitle(f"{_SHORT.get(law, law)}, active allocation: the estimated effectiveness against the truth")
    return fig


def flight_actuators_figure(results: Mapping, airframes, law: str, shown: Mapping[str, list[str]]):
    """Fig 26: rotor speeds and tilts of the active runs."""
    conds = max(shown.values(), key=len)
    fig, axes = _grid(2 * len(airframes), len(conds), height=2.0)
    for i, af in enumerate(airframes):
        for j, cond in enumerate(conds):
            speed, tilt = axes[2 * i, j], axes[2 * i + 1, j]
            res = _get(results, af, law, cond, "active")
            speed.set_title(f"{af}: {cond} (active)", fontsize=8)
            if res is None or cond not in shown[af]:
                continue
            for k, ls in enumerate(("-", "--", "-.")):
                speed.plot(res.t, res.rotor_speed[:, k], ls=ls, lw=1, label=f"rotor {k}")
                tilt.plot(res.t, np.rad2deg(res.tilt[:, k]), ls=ls, lw=1, label=f"tilt {k}")
            speed.set_ylabel("speed [rad/s]")
            tilt.set_ylabel("tilt [deg]")
            tilt.set_xlabel("t [s]")
            speed.legend(fontsize=6)
            for ax in (speed, tilt):
                mark_events(ax, [res])
    fig.suptitle(f"{_SHORT.get(law, law)}, active allocation: rotor speeds and tilts")
    return fig


def _fusions(values: np.ndarray) -> np.ndarray:
    """The rows at which a held signal (the filter's last innovations) took a new value."""
    changed = np.any(np.diff(values, axis=0) != 0, axis=1)
    return np.flatnonzero(changed) + 1


def navigation_figure(runs):
    """Fig 27: the navigation filter against the truth, one column per run (``runs``: (key, Result)
    pairs, key (airframe, law, condition, allocation, navigation)).

    Rows: the position, velocity and attitude errors of the filter's output (estimate - truth; the
    attitude as Euler angles, wrapped) per axis with the filter's own 3-sigma band (its horizon's std,
    ``Result.nav_std``); the GNSS position and velocity innovations at each fusion; the barometer and
    heading innovations; every scalar's test ratio y^2 / (gate^2 S) on a log axis, with the gate at 1
    (above it a scalar is rejected)."""
    n = len(runs)
    fig, axes = plt.subplots(7, n, figsize=(4.6 * n, 14.0), squeeze=False, sharex="col", constrained_layout=True)
    axis_style = [dict(color="C0"), dict(color="C1"), dict(color="C2")]
    for j, (key, res) in enumerate(runs):
        t, s = res.t, _every(len(res.t))
        blocks = [("position error [m]", res.nav_position - res.position, res.nav_std[:, 6:9], ("N", "E", "D")),
                  ("velocity error [m/s]", res.nav_velocity - res.velocity, res.nav_std[:, 3:6], ("N", "E", "D")),
                  ("attitude error [deg]", np.rad2deg(np.angle(np.exp(1j * (res.nav_attitude - res.Z)))),
                   np.rad2deg(res.nav_std[:, 0:3]), ("roll", "pitch", "yaw"))]
        for r, (label, err, std, names) in enumerate(blocks):
            ax = axes[r, j]
            for i in range(3):
                ax.plot(t[s], err[s, i], lw=0.8, label=names[i], **axis_style[i])
                ax.fill_between(t[s], -3 * std[s, i], 3 * std[s, i], alpha=0.12, lw=0, **axis_style[i])
            ax.set_ylabel(label)
            inside = np.mean(np.abs(err) <= 3 * std, axis=0)  # the fraction of samples inside the band
            ax.text(0.01, 0.02, "inside 3σ: " + ", ".join(f"{nm} {100 * f:.0f} %" for nm, f in zip(names, inside)),
                    transform=ax.transAxes, fontsize=7)
            if r == 0:
                ax.set_title(f"{key[0]}: {key[2]}, {key[3]} allocation ({_SHORT.get(key[1], key[1])})", fontsize=8)
            ax.legend(fontsize=6, ncol=3, loc="upper right")
            mark_events(ax, [res])
        k = _fusions(res.nav_innov[:, :6])
        for r, (offset, label) in enumerate(((0, "GNSS position\ninnovation [m]"), (3, "GNSS velocity\ninnovation [m/s]"))):
            ax = axes[3 + r, j]
            for i in range(3):
                ax.plot(t[k], res.nav_innov[k, offset + i], ".", ms=2, label="NED"[i], **axis_style[i])
            ax.set_ylabel(label)
            ax.legend(fontsize=6, ncol=3, loc="upper right")
        ax = axes[5, j]
        kb, km = _fusions(res.nav_innov[:, 6:7]), _fusions(res.nav_innov[:, 7:8])
        ax.plot(t[kb], res.nav_innov[kb, 6], ".", ms=2, color="C4", label="baro [m]")
        ax.plot(t[km], np.rad2deg(res.nav_innov[km, 7]), ".", ms=2, color="C5", label="heading [deg]")
        ax.set_ylabel("baro, heading\ninnovation")
        ax.legend(fontsize=6, loc="upper right")
        ax = axes[6, j]
        for i, (name, rows) in enumerate((("GNSS pos", k), ("GNSS vel", k), ("baro", kb), ("heading", km))):
            cols = {0: slice(0, 3), 1: slice(3, 6), 2: slice(6, 7), 3: slice(7, 8)}[i]
            ratio = np.max(res.nav_ratio[rows, cols], axis=1)
            ax.semilogy(t[rows], np.maximum(ratio, 1e-6), ".", ms=2, color=f"C{[0, 1, 4, 5][i]}", label=name)
        ax.axhline(1.0, color="k", lw=0.8, ls="--", label="gate")
        ax.set_ylim(1e-6, 1e3)
        ax.set_ylabel("test ratio\n(largest of the kind)")
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=6, ncol=5, loc="upper right")
    fig.suptitle("The navigation filter against the truth: errors with the filter's 3σ band, innovations, test ratios")
    return fig

"""Sensing in the loop (docs/sensing.md): the three laws with simulated sensors and the attitude
estimator, on the paper's plant and on the vehicle, Table 4 and Figs 21-22 (``tiltri sensing``)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Mapping

import numpy as np
from matplotlib.lines import Line2D

from .._io import write_text
from ..controllers import PAPER_CONTROLLERS
from ..metrics import compute_metrics
from ..scenario import Scenario, parse_scenario, read_toml, recording_reads
from ..simulate import Result, simulate
from ._common import begin_study, bundled_scenario, metrics_table_csv, metrics_table_md, write_manifest
from ._style import (_DIVERGED, _STYLE, _TORQUE_ORDER, _TORQUE_STYLE, _label, _sym, _zoom_inset, event_legend,
                     mark_events, plt, save, steady_window)

__all__ = ["run_sensing", "sensing_variant", "sensing_row", "sensing_title", "sensing_torque_figure",
           "sensing_indices_figure", "SENSING_PLANTS", "SENSING_CONDITIONS", "SENSING_COLUMNS", "SENSING_SEED",
           "SENSING_AIRFRAME"]

SENSING_PLANTS = ("paper", "vehicle")
#: the vehicle plant of Table 4: the airframe on which every law completes with perfect sensing (Table 3)
SENSING_AIRFRAME = "tilt_all"
SENSING_SEED = 1  #: ``sensors.seed`` of every Table 4 variant with sensors
SENSING_CONDITIONS = ("perfect", "icm42688p", "mpu6000", "mpu6000_delay2", "mpu6000_delay2_bias_mahony",
                      "mpu6000_delay2_bias_eskf")
#: the conditions that need the rotor-level vehicle (the navigation filter's GNSS sees a position)
SENSING_VEHICLE_ONLY = ("mpu6000_delay2_bias_eskf",)
SENSING_COLUMNS = ("plant", "controller", "sensing", "status", "ise_deg2s", "ise_law_deg2s", "energy", "chattering",
                   "estimate_error_max_deg", "overshoot_max_pct", "settling_max_s")
_SMOOTH_LAWS = ("rastc", "rastc_nocuc")  # the laws whose torque shows the sensor noise at its own scale
_CUT_RATIO = 10.0  # Fig 22: bars above a jump of this ratio between a panel's values are cut at its top


def sensing_title(sensing: str) -> str:
    """A Table 4 sensing condition in words, for figures."""
    return {"perfect": "perfect sensing",
            "icm42688p": "ICM-42688-P noise",
            "mpu6000": "MPU-6000 noise",
            "mpu6000_delay2": "MPU-6000, 2-sample delay",
            "mpu6000_delay2_bias_mahony": "MPU-6000, 2-sample delay,\n1 deg/s gyro bias, Mahony",
            "mpu6000_delay2_bias_eskf": "MPU-6000, 2-sample delay,\n1 deg/s gyro bias, ESKF + GNSS"}[sensing]


def sensing_conditions(plant: str) -> tuple[str, ...]:
    """The Table 4 conditions of ``plant``: every one on the vehicle; on the paper's torque-level
    plant all but :data:`SENSING_VEHICLE_ONLY` (it has no position for a GNSS to see)."""
    return tuple(c for c in SENSING_CONDITIONS if plant == "vehicle" or c not in SENSING_VEHICLE_ONLY)


def _sensing_sections(sensing: str) -> dict:
    """The ``[sensors]`` and ``[estimator]`` sections of a Table 4 condition (none: perfect sensing)."""
    delay = {"gyro": {"delay_samples": 2}, "accel": {"delay_samples": 2}}
    sections = {
        "perfect": {},
        "icm42688p": {"sensors": {"preset": "icm42688p", "seed": SENSING_SEED}},
        "mpu6000": {"sensors": {"preset": "mpu6000", "seed": SENSING_SEED}},
        "mpu6000_delay2": {"sensors": {"preset": "mpu6000", "seed": SENSING_SEED, **delay}},
        "mpu6000_delay2_bias_mahony": {
            "sensors": {"preset": "mpu6000", "seed": SENSING_SEED,
                        "gyro": {"delay_samples": 2, "bias_deg_s": [1.0, 1.0, 1.0]}, "accel": {"delay_samples": 2}},
            "estimator": {}},  # every estimator default: k_P = 1 /s, k_I = 0.1 /s^2
    }
    # the same sensors read by the navigation filter instead of the estimator, with the GNSS, barometer
    # and magnetometer and the filter's settings of Table 5's filter rows (scenarios/flight_nav.toml)
    if sensing == "mpu6000_delay2_bias_eskf":
        nav = read_toml(bundled_scenario("flight_nav"))
        eskf = sections["mpu6000_delay2_bias_mahony"]
        del eskf["estimator"]
        eskf["sensors"].update({k: nav["sensors"][k] for k in ("gnss", "baro", "mag")})
        eskf["navigation"] = nav["navigation"]
        sections[sensing] = eskf
    if sensing not in sections:
        raise ValueError(f"unknown sensing condition {sensing!r} (allowed: {', '.join(SENSING_CONDITIONS)})")
    return copy.deepcopy(sections[sensing])


def _sensing_base(plant: str) -> dict:
    """The scenario data of a Table 4 plant: paper.toml, or vehicle_paper.toml on :data:`SENSING_AIRFRAME`."""
    if plant == "paper":
        return read_toml(bundled_scenario("paper"))
    if plant == "vehicle":
        data = read_toml(bundled_scenario("vehicle_paper"))
        data["vehicle"]["airframe"] = SENSING_AIRFRAME
        data["name"] = f"{data.get('name', 'vehicle_paper')}/{SENSING_AIRFRAME}"
        return data
    raise ValueError(f"unknown plant {plant!r} (allowed: {', '.join(SENSING_PLANTS)})")


def sensing_variant(plant: str, sensing: str, base: dict | None = None) -> Scenario:
    """A Table 4 scenario: ``plant`` with the sensing of ``sensing`` (built as data, no file per variant).

    Parameters
    ----------
    plant : str
        "paper" (paper.toml, the torque-level plant) or "vehicle" (vehicle_paper.toml, healthy, on
        :data:`SENSING_AIRFRAME`).
    sensing : str
        One of :data:`SENSING_CONDITIONS`; every one with sensors has ``sensors.seed`` = :data:`SENSING_SEED`.
    base : dict, optional
        The plant's scenario data, to read it once for many variants.
    """
    data = copy.deepcopy(base if base is not None else _sensing_base(plant))
    data.update(_sensing_sections(sensing))
    data["name"] = f"{data.get('name', plant)}/{sensing}"
    return parse_scenario(data, f"{plant} [{sensing}]")


def sensing_row(plant: str, sensing: str, res: Result) -> dict:
    """One row of Table 4 from a run.

    ``ise_deg2s`` is the ISE of the true tracking error Z - y_d [deg^2 s]; ``ise_law_deg2s`` that
    of the error the law received (``Result.metrics``, from the attitude estimate; the same number
    without an estimator); ``estimate_error_max_deg`` the largest |attitude_estimate - Z| over the
    samples and axes [deg] (0 without an estimator); ``overshoot_max_pct`` and ``settling_max_s`` the
    largest overshoot and 2 % settling time of the true attitude Z after the step (docs/metrics.md).
    A diverged run keeps its row: status
    "diverged", every index NaN.
    """
    row = {"plant": plant, "controller": res.controller, "sensing": sensing, "status": res.status}
    if res.status != "completed":
        nan = float("nan")
        return {**row, "ise_deg2s": nan, "ise_law_deg2s": nan, "energy": nan, "chattering": nan,
                "estimate_error_max_deg": nan, "overshoot_max_pct": nan, "settling_max_s": nan}
    seen = res.metrics
    true = compute_metrics(res.t, res.Z - res.y_d, res.u, y_d=res.y_d, setpoints=res.setpoints)
    err = np.angle(np.exp(1j * (res.attitude_estimate - res.Z)))  # wrapped to (-pi, pi]
    return {**row, "ise_deg2s": true.ise_deg2s, "ise_law_deg2s": seen.ise_deg2s, "energy": seen.energy,
            "chattering": seen.chattering, "estimate_error_max_deg": float(np.rad2deg(np.abs(err).max())),
            "overshoot_max_pct": true.overshoot_max_pct, "settling_max_s": true.settling_max_s}


def run_sensing(out_dir: str | Path = "out/sensing", plants: tuple[str, ...] = SENSING_PLANTS,
                conditions: tuple[str, ...] = SENSING_CONDITIONS, series: bool = True):
    """The three laws with simulated sensors and the estimator in the loop (Table 4, Figs 21-22):
    every plant with every law under every sensing condition; then the series and the manifest
    (:func:`write_manifest`).

    Returns
    -------
    results : dict[tuple[str, str, str], Result]
        Keyed by (plant, controller, sensing).
    rows : list[dict]
        Table 4 rows (:data:`SENSING_COLUMNS`), plant by plant, law by law, condition by condition.
    """
    out = begin_study(out_dir)
    with recording_reads() as inputs:
        bases = {plant: _sensing_base(plant) for plant in plants}
        variants = {(p, c): sensing_variant(p, c, bases[p]) for p in plants for c in conditions
                    if c in sensing_conditions(p)}
    results = {(p, law, c): simulate(variants[p, c], law)
               for p in plants for law in PAPER_CONTROLLERS for c in conditions if (p, c) in variants}
    rows = [sensing_row(p, c, res) for (p, _, c), res in results.items()]
    write_text(out / "table4.csv", metrics_table_csv(rows, SENSING_COLUMNS))
    title = (f"Table 4: the three laws with simulated sensors (seed {SENSING_SEED}; ISE of the true error Z − y_d); "
             f"vehicle: {SENSING_AIRFRAME}, healthy")
    write_text(out / "table4.md", metrics_table_md(rows, SENSING_COLUMNS, title=title))
    noisy = {law: res for (p, law, c), res in results.items() if p == "paper" and c == "mpu6000"}
    perfect = {law: res for (p, law, c), res in results.items() if p == "paper" and c == "perfect"}
    figures = []
    if noisy:
        title = "Paper plant: control torques with MPU-6000 gyro and accelerometer noise"
        figures += save(sensing_torque_figure(noisy, reference=perfect or None, title=title), out,
                        "fig21_sensing_torques")
    titles = {c: sensing_title(c) for c in conditions}
    plant_titles = {"paper": "paper plant (torque level)", "vehicle": f"vehicle ({SENSING_AIRFRAME}, healthy)"}
    figures += save(sensing_indices_figure(results, titles=titles, plant_titles=plant_titles), out,
                    "fig22_sensing_indices")
    write_manifest(out, "sensing", ("plant", "controller", "sensing"), results, list(variants.values()), inputs,
                   ["table4"], figures, series)
    return results, rows


# --- figures (Figs 21-22) -------------------------------------------------------------------------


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
        The runs with sensors; SMC is drawn first, as a band, so the smooth laws stay visible, then
        RASTC as a wide line and RASTC without CUC as a narrow dashed line on top of it.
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
        widened upwards so that the inset, at its top right, covers no law's curve. Every panel
        marks the command steps and fault onsets.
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
            style = {**_STYLE.get(key, {}), **_TORQUE_STYLE.get(key, {})}
            if key == "smc":  # a band at the scale of the run
                style.update(lw=0.5, ls="-")
            ax.plot(res.t, res.u[:, i], label=_label(key), alpha=0.55 if key == "smc" else 1.0, **style)
        ax.set_ylabel(f"$u_{{{_sym(i)}}}$ [N m]")
        ax.grid(alpha=0.3)
        mark_events(ax, results)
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
    for handle, text in event_legend(results):
        handles.append(handle)
        names.append(text)
    fig.legend(handles, names, loc="outside lower center", ncol=1, fontsize=8)
    shown = " and ".join(_label(k) for k in smooth)
    fig.suptitle(f"{title}\ninsets: t in [{zoom[0]:g}, {zoom[1]:g}] s ({1e3 * (zoom[1] - zoom[0]):.0f} ms, "
                 f"zero-order hold), {shown} only", fontsize=10)
    return fig


def _bar_rows(laws) -> list[tuple[str, list[str]]]:
    """Fig 22's rows: (index, laws), chattering split into the smooth laws and SMC (three orders of
    magnitude apart, each row on its own linear axis), then the ISE of every law."""
    smooth = [law for law in laws if law != "smc"]
    rows = [("chattering", smooth)] if smooth else []
    rows += [("chattering", ["smc"])] if "smc" in laws else []
    return rows + [("ise", list(laws))]


def _bar_top(values: list[float]) -> tuple[float, bool]:
    """The top of a bar panel's linear axis, with room for the values written above the bars.
    Where the sorted values jump by more than :data:`_CUT_RATIO` times, and no more of them lie
    above the jump than below it, the top comes from those below and those above are cut (True)."""
    v = np.sort(np.asarray([x for x in values if np.isfinite(x)], dtype=float))
    if not len(v):
        return 1.0, False
    if len(v) > 1 and v[0] > 0.0:
        ratio = v[1:] / v[:-1]
        k = int(np.argmax(ratio))
        if ratio[k] > _CUT_RATIO and len(v) - (k + 1) <= k + 1:
            return 1.3 * float(v[k]), True
    return 1.3 * float(v[-1]), False


def sensing_indices_figure(results: Mapping[tuple[str, str, str], Result], titles: Mapping[str, str] | None = None,
                           plant_titles: Mapping[str, str] | None = None):
    """Chattering and ISE of every law under every sensing condition, per plant (Fig 22).

    Parameters
    ----------
    results : mapping of (plant, controller, sensing) -> Result
        As returned by :func:`run_sensing`.
    titles : mapping of sensing -> str, optional
        The conditions in words (default their names).
    plant_titles : mapping of plant -> str, optional
        Column titles (default the plant names).

    Returns
    -------
    Figure
        One column per plant; rows: the chattering [N m/s] of RASTC and RASTC without CUC, that
        of SMC (a thousand times larger), and the ISE of the true tracking error Z - y_d
        [deg^2 s]; one group of bars per sensing condition, one bar per law, its value written
        above it. Every axis is linear from 0, so bar lengths compare as the values do; where a
        panel's values jump more than tenfold (the vehicle's ISE with the biased estimator), the
        few bars above the jump are cut at the panel's top, their values written in them.
        The chattering rows share their y-range across the plants. A short black bar on an ISE
        bar marks the ISE of the error the law received (from the attitude estimate) where it
        differs by more than 1 %. A diverged run has no bar, an X at the bottom.
    """
    titles = titles or {}
    plant_titles = plant_titles or {}
    plants = list(dict.fromkeys(p for p, _, _ in results))
    laws = list(dict.fromkeys(law for _, law, _ in results))
    conds = list(dict.fromkeys(c for _, _, c in results))
    rows = _bar_rows(laws)
    fig, axes = plt.subplots(len(rows), len(plants), figsize=(6.4 * len(plants), 3.0 * len(rows) + 1.6), sharex=True,
                             squeeze=False, layout="constrained")
    width = 0.8 / max(len(laws), 1)
    x = np.arange(len(conds))
    seen_marker = diverged = any_cut = False
    written: dict = {}  # (row, column) -> [(x, value)] of the values to write above the bars
    marks: dict = {}  # (row, column) -> the ISE values the laws received, drawn on the bars
    for c, plant in enumerate(plants):
        for law in laws:
            color = _STYLE.get(law, {}).get("color")
            for r, (key, members) in enumerate(rows):
                if law not in members:
                    continue
                pos = x + (members.index(law) + 0.5 - 0.5 * len(members)) * width  # the row's bars centred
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
                            marks.setdefault((r, c), []).append(law_value)
                            seen_marker = True
                    ax.bar(pos[k], value, width * 0.92, color=color, label=_label(law) if k == 0 else None)
                    written.setdefault((r, c), []).append((pos[k], value))
    tops = {(r, c): _bar_top([v for _, v in written.get((r, c), [])]) for r in range(len(rows))
            for c in range(len(plants))}
    for (r, c), values in marks.items():  # a received-ISE mark inside the panel stays clear of its top
        top, cut = tops[r, c]
        tops[r, c] = (max([top] + [1.15 * v for v in values if v <= top]), cut)
    for r, (key, _) in enumerate(rows):
        if key == "chattering":  # one y-range per chattering row, so the plants compare at a glance
            shared = max(tops[r, c][0] for c in range(len(plants)))
            for c in range(len(plants)):
                tops[r, c] = (shared, tops[r, c][1])
    for (r, c), (top, _) in tops.items():
        ax = axes[r, c]
        ax.set_ylim(0.0, top)
        ax.set_axisbelow(True)
        ax.grid(alpha=0.3, axis="y")
        for xk, value in written.get((r, c), []):
            label = f"{value:.3g}" if value < 1e3 else f"{value:.0f}"
            if value > top:  # cut at the top: the value written inside the bar, with an arrow up
                any_cut = True
                ax.text(xk, 0.5 * top, f"{label} \u2191", ha="center", va="center", rotation=90, fontsize=7,
                        color="white", fontweight="bold", gid="cut")
            else:
                ax.text(xk, value + 0.015 * top, label, ha="center", va="bottom", rotation=90, fontsize=6.5)
    for c, plant in enumerate(plants):
        axes[-1, c].set_xticks(x, [titles.get(cond, cond) for cond in conds], fontsize=7.5, rotation=20, ha="right")
        axes[0, c].set_title(plant_titles.get(plant, plant), fontsize=10)
    for r, (key, members) in enumerate(rows):
        who = " and ".join(_label(m) for m in members) if key == "chattering" else ""
        axes[r, 0].set_ylabel(f"chattering [N m/s]\n{who}" if key == "chattering" else r"ISE of $Z - y_d$ [deg$^2$ s]",
                              fontsize=9)
    handles, labels = [], []
    for r in range(len(rows)):
        for h, t in zip(*axes[r, 0].get_legend_handles_labels()):
            if t not in labels:
                handles.append(h)
                labels.append(t)
    if seen_marker:
        handles.append(Line2D([], [], color="k", lw=2.0))
        labels.append("ISE of the error the law received (from the attitude estimate)")
    if any_cut:
        handles.append(Line2D([], [], color="0.5", lw=6.0))
        labels.append(f"\u2191: bar over {_CUT_RATIO:g}x the others of its panel, cut at the top (value written)")
    if diverged:
        handles.append(Line2D([], [], color="0.5", **_DIVERGED))
        labels.append("X: the run diverged")
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 3), fontsize=8)
    fig.suptitle("Chattering and tracking of the three laws with simulated sensors (Table 4), linear axes from 0")
    return fig

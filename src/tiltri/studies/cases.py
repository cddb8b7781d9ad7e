"""The robustness cases: the three laws under cases 1-3 (docs/model.md), Table 2 and Figs 10-13
(``tiltri cases``)."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from .._io import write_text
from ..controllers import PAPER_CONTROLLERS
from ..scenario import Scenario, load_scenario, recording_reads
from ..simulate import Result, simulate
from ._common import (RESPONSE_COLUMNS, TABLE_COLUMNS, begin_study, bundled_scenario, metrics_table_csv,
                      metrics_table_md, write_manifest)
from ._style import AXES, _SHORT, _STYLE, _label, _sym, event_legend, mark_events, plt, save
from .paper import attitude_figure

__all__ = ["run_cases", "cases_figure", "cases_laws_figure", "case_parameters", "CASES", "CASES_COLUMNS",
           "CASES_RESPONSE_COLUMNS"]

CASES_COLUMNS = ("case",) + TABLE_COLUMNS
CASES_RESPONSE_COLUMNS = ("case",) + RESPONSE_COLUMNS
CASES = ("case1", "case2", "case3")


def run_cases(out_dir: str | Path = "out/cases", cases: tuple[str, ...] = CASES, series: bool = True):
    """The robustness cases (Table 2, Figs 10-13): every case with every controller; then the
    series and the manifest (:func:`write_manifest`).

    Returns
    -------
    results : dict[tuple[str, str], Result]
        Keyed by (case, controller).
    rows : list[dict]
        Table 2 rows (case, controller and metrics, those of table2_response.csv included).
    """
    out = begin_study(out_dir)
    with recording_reads() as inputs:
        scenarios = {case: load_scenario(bundled_scenario(case)) for case in cases}
    results = {(case, name): simulate(sc, name) for case, sc in scenarios.items() for name in PAPER_CONTROLLERS}
    rows = [{"case": case, "controller": name, **res.metrics.as_dict()} for (case, name), res in results.items()]
    write_text(out / "table2.csv", metrics_table_csv(rows, CASES_COLUMNS))
    write_text(out / "table2.md", metrics_table_md(rows, CASES_COLUMNS, title="Table 2: the three laws under cases 1-3"))
    write_text(out / "table2_response.csv", metrics_table_csv(rows, CASES_RESPONSE_COLUMNS))
    write_text(out / "table2_response.md", metrics_table_md(
        rows, CASES_RESPONSE_COLUMNS, title="Table 2, response: per-axis ISE, overshoot and 2 % settling under cases "
        "1-3 (docs/metrics.md)"))
    rastc = {case: results[(case, "rastc")] for case in cases}
    figures = []
    for i, stem in enumerate(("fig10_roll_cases", "fig11_pitch_cases", "fig12_yaw_cases")):
        figures += save(cases_figure(rastc, i, scenarios=scenarios), out, stem)
    figures += save(cases_laws_figure(results, scenarios=scenarios), out, "fig13_cases_laws")
    write_manifest(out, "cases", ("case", "controller"), results, list(scenarios.values()), inputs,
                   ["table2", "table2_response"],
                   figures, series)
    return results, rows


# --- figures (Figs 10-13) -------------------------------------------------------------------------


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
        Every law in every case, as returned by :func:`run_cases`.
    scenarios : mapping of case name -> Scenario, optional
        The cases' scenarios; each column title then gives the case's parameters.

    Returns
    -------
    Figure
        One column per case, one row per body axis: error ``e1`` [deg] of each law; rows share
        their y-range so the cases compare at a glance. Each column title gives the case, its
        parameters and each law's ISE [deg^2 s] (Table 2). Every panel marks its case's command
        steps and fault onsets.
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
            mark_events(axes[i, c], [res for (k, _), res in results.items() if k == case])
    for i in range(3):
        axes[i, 0].set_ylabel(f"{AXES[i][0]} error $e_{{1{_sym(i)}}}$ [deg]")
        for a in axes[i]:
            a.grid(alpha=0.3)
    handles, names = axes[0, 0].get_legend_handles_labels()
    events = event_legend(list(results.values()))
    fig.legend(handles + [h for h, _ in events], names + [t for _, t in events], loc="outside lower center",
               ncol=len(laws) + len(events), fontsize=9)
    fig.suptitle("Tracking errors of the three laws under the cases (Table 2)")
    return fig

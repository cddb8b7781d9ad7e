"""The paper's simulation study (Section 4): Table 1 and Figs 3-9.

Data flows one way: scenario -> three runs -> metrics table and figures.
"""

from __future__ import annotations

import csv
import io
from importlib import resources
from pathlib import Path

from . import plots
from ._io import write_text
from .controllers import CORE_CONTROLLERS
from .metrics import METRIC_NAMES
from .scenario import Scenario, load_scenario
from .simulate import simulate

__all__ = ["bundled_scenario", "run_paper", "run_cases", "metrics_table_csv", "metrics_table_md"]

TABLE_COLUMNS = ("controller",) + METRIC_NAMES
CASES_COLUMNS = ("case",) + TABLE_COLUMNS
CASES = ("case1", "case2", "case3")


def bundled_scenario(name: str) -> Path:
    """Path of a scenario file shipped with the package (``paper``, ...)."""
    path = Path(str(resources.files("tiltri") / "scenarios" / f"{name}.toml"))
    if not path.exists():
        raise FileNotFoundError(f"no bundled scenario named {name!r}")
    return path


def metrics_table_csv(rows: list[dict], columns: tuple[str, ...] = TABLE_COLUMNS) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in row.items()})
    return buf.getvalue()


def metrics_table_md(rows: list[dict], columns: tuple[str, ...] = TABLE_COLUMNS, title: str = "") -> str:
    units = {"ise_rad2s": "ISE [rad²·s]", "ise_deg2s": "ISE [deg²·s]", "iae": "IAE [rad·s]",
             "itae": "ITAE [rad·s²]", "energy": "energy [N²·m²·s]", "chattering": "chattering [N·m/s]"}
    head = [units.get(c, c) for c in columns]
    lines = ([f"{title}", ""] if title else []) + ["| " + " | ".join(head) + " |",
                                                    "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(f"{row[c]:.4g}" if isinstance(row[c], float) else str(row[c])
                                       for c in columns) + " |")
    return "\n".join(lines) + "\n"


def run_paper(scenario: Scenario | str | Path | None = None, out_dir: str | Path = "out/paper"):
    """Run the three controllers on the paper scenario; write Table 1 and Figs 3-9.

    Returns
    -------
    results : dict[str, Result]
    rows : list[dict]
        Table 1 rows (controller and metrics).
    """
    if scenario is None:
        scenario = bundled_scenario("paper")
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    out = Path(out_dir)
    results = {name: simulate(scenario, name, record_weights=(name == "rastc")) for name in CORE_CONTROLLERS}
    rows = [{"controller": name, **res.metrics.as_dict()} for name, res in results.items()]
    write_text(out / "table1.csv", metrics_table_csv(rows))
    write_text(out / "table1.md", metrics_table_md(rows, title="Table 1: performance of the three controllers"))
    for i, stem in enumerate(("fig03_roll", "fig04_pitch", "fig05_yaw")):
        plots.save(plots.attitude_figure(results, i), out, stem)
    rastc = results["rastc"]
    plots.save(plots.torque_figure(results), out, "fig06_torque")
    plots.save(plots.weights_figure(rastc, centers=scenario.control.rbf.centers), out, "fig07_nn_weights")
    plots.save(plots.r_zeta_figure(rastc), out, "fig08_r_zeta")
    plots.save(plots.gains_figure(rastc), out, "fig09_st_gains")
    return results, rows


def run_cases(out_dir: str | Path = "out/cases", cases: tuple[str, ...] = CASES):
    """The robustness cases (Table 2, Figs 10-13): every case with every controller.

    Returns
    -------
    results : dict[tuple[str, str], Result]
        Keyed by (case, controller).
    rows : list[dict]
        Table 2 rows (case, controller and metrics).
    """
    out = Path(out_dir)
    scenarios = {case: load_scenario(bundled_scenario(case)) for case in cases}
    results = {(case, name): simulate(sc, name) for case, sc in scenarios.items() for name in CORE_CONTROLLERS}
    rows = [{"case": case, "controller": name, **res.metrics.as_dict()} for (case, name), res in results.items()]
    write_text(out / "table2.csv", metrics_table_csv(rows, CASES_COLUMNS))
    write_text(out / "table2.md", metrics_table_md(rows, CASES_COLUMNS, title="Table 2: the three laws under cases 1-3"))
    rastc = {case: results[(case, "rastc")] for case in cases}
    for i, stem in enumerate(("fig10_roll_cases", "fig11_pitch_cases", "fig12_yaw_cases")):
        plots.save(plots.cases_figure(rastc, i, scenarios=scenarios), out, stem)
    plots.save(plots.cases_laws_figure(results, scenarios=scenarios), out, "fig13_cases_laws")
    return results, rows

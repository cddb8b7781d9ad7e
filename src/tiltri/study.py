"""The paper's simulation study (Section 4): Table 1 and Figs 3-9; the robustness cases (Table 2,
Figs 10-13); the paper's study on the rotor-level vehicle (Table 3, Figs 14-20); the laws with
simulated sensors and the attitude estimator in the loop (Table 4, Figs 21-22).

Data flows one way: scenario -> runs -> metrics table and figures. Beside its table and figures
each study writes what a report needs without running anything again (``tiltri report``,
docs/report.md): ``series/*.parquet``, every logged signal of every run, and ``manifest.json``.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import io
import json
from importlib import resources
from pathlib import Path

import numpy as np

from . import plots
from ._io import write_text
from .controllers import PAPER_CONTROLLERS
from .metrics import METRIC_NAMES, RESPONSE_METRIC_NAMES, compute_metrics
from .scenario import Scenario, load_scenario, parse_scenario, read_toml, recording_reads
from .simulate import Result, simulate

__all__ = ["bundled_scenario", "run_paper", "run_cases", "run_vehicle", "vehicle_variant", "vehicle_row",
           "vehicle_condition_title", "metrics_table_csv", "RESPONSE_COLUMNS", "CASES_RESPONSE_COLUMNS", "metrics_table_md", "VEHICLE_AIRFRAMES",
           "VEHICLE_CONDITIONS", "VEHICLE_COLUMNS", "VEHICLE_ONSET_S", "VEHICLE_SERVO", "run_sensing",
           "sensing_variant", "sensing_row", "sensing_title", "SENSING_PLANTS", "SENSING_CONDITIONS", "SENSING_COLUMNS",
           "SENSING_SEED", "SENSING_AIRFRAME", "write_manifest", "sha256_file", "MANIFEST_FORMAT"]

TABLE_COLUMNS = ("controller",) + METRIC_NAMES
CASES_COLUMNS = ("case",) + TABLE_COLUMNS
#: the companion tables of Tables 1 and 2 (table1_response, table2_response): docs/metrics.md
RESPONSE_COLUMNS = ("controller",) + RESPONSE_METRIC_NAMES
CASES_RESPONSE_COLUMNS = ("case",) + RESPONSE_COLUMNS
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
        w.writerow({k: (f"{v:.10g}" if isinstance(v := row.get(k), float) else v) for k in columns})
    return buf.getvalue()


def metrics_table_md(rows: list[dict], columns: tuple[str, ...] = TABLE_COLUMNS, title: str = "") -> str:
    units = {"ise_rad2s": "ISE [rad²·s]", "ise_deg2s": "ISE [deg²·s]", "iae": "IAE [rad·s]",
             "itae": "ITAE [rad·s²]", "energy": "energy [N²·m²·s]", "chattering": "chattering [N·m/s]",
             "e1_max_after_onset_deg": "max ‖e1‖, t > 8 s [deg]", "saturated_fraction": "saturated [-]",
             "alloc_error_max_n_m": "max alloc. error [N·m]", "altitude_lost_m": "altitude lost [m]",
             "ise_law_deg2s": "ISE seen by the law [deg²·s]",
             "estimate_error_max_deg": "max attitude-estimate error [deg]",
             **{f"ise_{a}_deg2s": f"ISE {a} [deg²·s]" for a in ("roll", "pitch", "yaw")},
             **{f"overshoot_{a}_pct": f"overshoot {a} [%]" for a in ("roll", "pitch", "yaw", "max")},
             **{f"settling_{a}_s": f"2 % settling {a} [s]" for a in ("roll", "pitch", "yaw", "max")},
             "recovery_s": "recovery [s]"}
    head = [units.get(c, c) for c in columns]
    lines = ([f"{title}", ""] if title else []) + ["| " + " | ".join(head) + " |",
                                                    "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(f"{row[c]:.4g}" if isinstance(row[c], float) else str(row[c])
                                       for c in columns) + " |")
    return "\n".join(lines) + "\n"


# --- what a report reads (tiltri report, docs/report.md) ---------------------------------------------

MANIFEST_FORMAT = 1  #: version of the layout of a study's manifest.json


def sha256_file(path: str | Path) -> str:
    """SHA-256 of a file's bytes, as 64 hex digits."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _entry(out: Path, path: str | Path) -> dict:
    path = Path(path)
    return {"path": path.relative_to(out).as_posix(), "sha256": sha256_file(path)}


def write_manifest(out: str | Path, study: str, keys: tuple[str, ...], results: dict, scenarios: list[Scenario],
                   inputs: dict[str, str], tables: list[str], figures: list[Path], series: bool = True) -> Path:
    """Write each run's signals to ``series/`` and, last, ``manifest.json``: the study, tiltri's
    version, every input file (path and SHA-256 of the bytes read), the values of every scenario
    flown, and every file written (path relative to ``out``, SHA-256), runs with their series.

    Parameters
    ----------
    keys : names of the parts of a run's key, e.g. ("case", "controller").
    results : run key (a str, or a tuple of str as long as ``keys``) -> Result.
    tables : stems of the tables written (``table1`` for table1.csv and table1.md).
    series : False writes no series (the manifest then lists none).
    """
    from ._version import __version__

    out = Path(out)
    runs = []
    for key, res in results.items():
        parts = (key,) if isinstance(key, str) else tuple(key)
        run = {**dict(zip(keys, parts, strict=True)), "scenario": res.scenario, "status": res.status,
               "t_stop_s": float(res.t_stop), "samples": len(res.t)}
        if series:
            path = out / "series" / ("__".join(parts) + ".parquet")
            res.save(path, compact=True)
            run["series"] = _entry(out, path)
        runs.append(run)
    manifest = {
        "format": MANIFEST_FORMAT, "study": study, "tiltri": __version__,
        "inputs": [{"path": p, "sha256": h} for p, h in inputs.items()],
        "scenarios": {sc.name: sc.model_dump(mode="json") for sc in scenarios},
        "tables": [{"name": t, "csv": _entry(out, out / f"{t}.csv"), "md": _entry(out, out / f"{t}.md")}
                   for t in tables],
        "figures": [_entry(out, p) for p in figures],
        "keys": list(keys), "runs": runs,
    }
    path = out / "manifest.json"
    write_text(path, json.dumps(manifest, indent=1) + "\n")
    return path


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
    out = Path(out_dir)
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
        figures += plots.save(plots.attitude_figure(results, i), out, stem)
    rastc = results["rastc"]
    figures += plots.save(plots.torque_figure(results), out, "fig06_torque")
    figures += plots.save(plots.weights_figure(rastc, centers=scenario.control.rbf.centers), out, "fig07_nn_weights")
    figures += plots.save(plots.r_zeta_figure(rastc), out, "fig08_r_zeta")
    figures += plots.save(plots.gains_figure(rastc), out, "fig09_st_gains")
    write_manifest(out, "paper", ("controller",), results, [scenario], inputs, ["table1", "table1_response"], figures,
                   series)
    return results, rows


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
    out = Path(out_dir)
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
        figures += plots.save(plots.cases_figure(rastc, i, scenarios=scenarios), out, stem)
    figures += plots.save(plots.cases_laws_figure(results, scenarios=scenarios), out, "fig13_cases_laws")
    write_manifest(out, "cases", ("case", "controller"), results, list(scenarios.values()), inputs,
                   ["table2", "table2_response"],
                   figures, series)
    return results, rows


# --- Table 3: the paper's study on the rotor-level vehicle (docs/vehicle.md) -------------------------

VEHICLE_AIRFRAMES = ("tricopter_tail", "tilt_front", "tilt_all")
VEHICLE_ONSET_S = 8.0  #: onset of every fault condition [s]
VEHICLE_CONDITIONS = ("healthy", "tail_rotor_eta0.6", "front_left_rotor_eta0.6", "servo_stuck", "servo_rate_10deg_s")
#: "the servo" of the servo conditions: the tail's on tricopter_tail and tilt_all, the front left's on
#: tilt_front (whose tail is fixed); rotor 0 front left, 1 front right, 2 tail
VEHICLE_SERVO = {"tricopter_tail": 2, "tilt_front": 0, "tilt_all": 2}
VEHICLE_COLUMNS = ("airframe", "controller", "condition", "status", "ise_deg2s", "e1_max_after_onset_deg",
                   "recovery_s", "saturated_fraction", "alloc_error_max_n_m", "altitude_lost_m", "crashed")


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
    [deg]; ``recovery_s`` the recovery time after the fault's onset (``Metrics.recovery_s``,
    docs/metrics.md; NaN when healthy or never recovered before the step at 10 s). A diverged run keeps its row: status "diverged", every index NaN, crashed true.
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
    out = Path(out_dir)
    with recording_reads() as inputs:
        base = read_toml(bundled_scenario("vehicle_paper"))
        variants = {(af, cond): vehicle_variant(af, cond, base) for af in airframes for cond in conditions}
    results = {(af, law, cond): simulate(variants[af, cond], law)
               for af in airframes for law in PAPER_CONTROLLERS for cond in conditions}
    rows = [vehicle_row(af, cond, res) for (af, _, cond), res in results.items()]
    write_text(out / "table3.csv", metrics_table_csv(rows, VEHICLE_COLUMNS))
    write_text(out / "table3.md", metrics_table_md(
        rows, VEHICLE_COLUMNS, title="Table 3: the three laws on the rotor-level vehicle, faults from 8 s"))
    shown = tuple(c for c in plots.VEHICLE_FIGURE_CONDITIONS if c in conditions) or conditions[:1]
    figures = []
    for k, af in enumerate(airframes):
        titles = {cond: vehicle_condition_title(af, cond) for cond in shown}
        figures += plots.save(plots.vehicle_errors_figure(results, af, shown, titles=titles, onset=VEHICLE_ONSET_S),
                              out, f"fig{14 + k}_vehicle_errors_{af}")
        figures += plots.save(plots.vehicle_actuators_figure(results, af, shown, titles=titles,
                                                             onset=VEHICLE_ONSET_S), out,
                              f"fig{17 + k}_vehicle_actuators_{af}")
    titles = {(af, cond): f"{af}: {vehicle_condition_title(af, cond)}" for af in airframes for cond in shown}
    figures += plots.save(plots.vehicle_alloc_error_figure(results, shown, titles=titles, onset=VEHICLE_ONSET_S),
                          out, "fig20_vehicle_alloc_error")
    write_manifest(out, "vehicle", ("airframe", "controller", "condition"), results, list(variants.values()),
                   inputs, ["table3"], figures, series)
    return results, rows


# --- Table 4: sensing in the loop (docs/sensing.md) --------------------------------------------------

SENSING_PLANTS = ("paper", "vehicle")
#: the vehicle plant of Table 4: the airframe on which every law completes with perfect sensing (Table 3)
SENSING_AIRFRAME = "tilt_all"
SENSING_SEED = 1  #: ``sensors.seed`` of every Table 4 variant with sensors
SENSING_CONDITIONS = ("perfect", "icm42688p", "mpu6000", "mpu6000_delay2", "mpu6000_delay2_bias_mahony")
SENSING_COLUMNS = ("plant", "controller", "sensing", "status", "ise_deg2s", "ise_law_deg2s", "energy", "chattering",
                   "estimate_error_max_deg", "overshoot_max_pct", "settling_max_s")


def sensing_title(sensing: str) -> str:
    """A Table 4 sensing condition in words, for figures."""
    return {"perfect": "perfect sensing",
            "icm42688p": "ICM-42688-P noise",
            "mpu6000": "MPU-6000 noise",
            "mpu6000_delay2": "MPU-6000, 2-sample delay",
            "mpu6000_delay2_bias_mahony": "MPU-6000, 2-sample delay,\n1 deg/s gyro bias, Mahony"}[sensing]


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
    out = Path(out_dir)
    with recording_reads() as inputs:
        bases = {plant: _sensing_base(plant) for plant in plants}
        variants = {(p, c): sensing_variant(p, c, bases[p]) for p in plants for c in conditions}
    results = {(p, law, c): simulate(variants[p, c], law)
               for p in plants for law in PAPER_CONTROLLERS for c in conditions}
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
        figures += plots.save(plots.sensing_torque_figure(noisy, reference=perfect or None, title=title), out,
                              "fig21_sensing_torques")
    titles = {c: sensing_title(c) for c in conditions}
    plant_titles = {"paper": "paper plant (torque level)", "vehicle": f"vehicle ({SENSING_AIRFRAME}, healthy)"}
    figures += plots.save(plots.sensing_indices_figure(results, titles=titles, plant_titles=plant_titles), out,
                          "fig22_sensing_indices")
    write_manifest(out, "sensing", ("plant", "controller", "sensing"), results, list(variants.values()), inputs,
                   ["table4"], figures, series)
    return results, rows

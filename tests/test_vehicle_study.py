"""Table 3 (`tiltri vehicle`): the paper's study on the rotor-level vehicle. Its rows against direct
runs of the same scenarios, the faults' bit-identity before onset, the diverged rows, the scenario
files and the figures. Table 3 and its figures are made once for the module."""

from __future__ import annotations

import copy
import csv
import math

import numpy as np
import pytest

import tiltri
from tiltri import cli
from tiltri.studies import vehicle as vehicle_study
from tiltri.scenario import read_toml

from helpers import PAPER, ROOT

AIRFRAMES = ["tricopter_tail", "tilt_front", "tilt_all"]
LAWS = ["rastc", "rastc_nocuc", "smc"]
CONDITIONS = ["healthy", "tail_rotor_eta0.6", "front_left_rotor_eta0.6", "servo_stuck", "servo_rate_10deg_s"]
COLUMNS = ["airframe", "controller", "condition", "status", "ise_deg2s", "e1_max_after_onset_deg", "recovery_s",
           "saturated_fraction", "alloc_error_max_n_m", "altitude_lost_m", "crashed"]
INDICES = ["ise_deg2s", "e1_max_after_onset_deg", "saturated_fraction", "alloc_error_max_n_m", "altitude_lost_m"]
FIGURES = ["fig14_vehicle_errors_tricopter_tail", "fig15_vehicle_errors_tilt_front", "fig16_vehicle_errors_tilt_all",
           "fig17_vehicle_actuators_tricopter_tail", "fig18_vehicle_actuators_tilt_front",
           "fig19_vehicle_actuators_tilt_all", "fig20_vehicle_alloc_error"]
SCENARIOS = ROOT / "scenarios"
ONSET = 12.0  # every fault of Table 3 starts here, 2 s after the command step at 10 s


@pytest.fixture(scope="module")
def table3(vehicle_study_run):
    out, results, rows = vehicle_study_run
    with (out / "table3.csv").open() as fh:
        csv_rows = list(csv.DictReader(fh))
    return out, results, rows, csv_rows


def _faults(airframe: str, condition: str) -> list[dict]:
    """The conditions as the study states them, written out here independently of tiltri.studies.vehicle."""
    servo = 0 if airframe == "tilt_front" else 2  # tilt_front's tail is fixed: its front-left servo
    return {"healthy": [],
            "tail_rotor_eta0.6": [{"time_s": ONSET, "rotor": 2, "effectiveness": 0.6}],
            "front_left_rotor_eta0.6": [{"time_s": ONSET, "rotor": 0, "effectiveness": 0.6}],
            "servo_stuck": [{"time_s": ONSET, "servo": servo, "stuck": True}],
            "servo_rate_10deg_s": [{"time_s": ONSET, "servo": servo, "rate_deg_s": 10.0}]}[condition]


def _direct(airframe: str, law: str, condition: str) -> tiltri.Result:
    d = copy.deepcopy(read_toml(SCENARIOS / "vehicle_paper.toml"))
    d["vehicle"]["airframe"] = airframe
    d["vehicle"]["faults"] = _faults(airframe, condition)
    return tiltri.simulate(tiltri.parse_scenario(d, "direct"), law)


def test_table3_has_45_rows_in_order_with_the_stated_columns(table3):
    out, _, rows, csv_rows = table3
    assert list(csv_rows[0]) == COLUMNS
    order = [(a, k, c) for a in AIRFRAMES for k in LAWS for c in CONDITIONS]
    assert [(r["airframe"], r["controller"], r["condition"]) for r in csv_rows] == order
    assert [(r["airframe"], r["controller"], r["condition"]) for r in rows] == order
    md = (out / "table3.md").read_text().splitlines()
    assert md[0].startswith("Table 3")
    assert sum(line.startswith(("| tricopter_tail |", "| tilt_")) for line in md) == 45
    assert not list(out.glob(".*tmp*")), "no temporary files left behind"


@pytest.mark.parametrize("airframe,law,condition", [
    ("tilt_all", "rastc", "healthy"), ("tilt_front", "smc", "servo_stuck"),
    ("tricopter_tail", "rastc_nocuc", "front_left_rotor_eta0.6"), ("tilt_front", "rastc", "servo_rate_10deg_s"),
    ("tricopter_tail", "rastc", "healthy"), ("tilt_front", "rastc", "tail_rotor_eta0.6"),
])
def test_rows_match_direct_runs_of_the_same_variants(table3, airframe, law, condition):
    _, _, _, csv_rows = table3
    row = next(r for r in csv_rows if (r["airframe"], r["controller"], r["condition"]) == (airframe, law, condition))
    res = _direct(airframe, law, condition)
    assert row["status"] == res.status
    if res.status != "completed":
        assert row["crashed"] == "True" and all(math.isnan(float(row[k])) for k in INDICES)
        return
    vm = res.vehicle_metrics
    after = res.t > ONSET
    want = {"ise_deg2s": res.metrics.ise_deg2s,
            "e1_max_after_onset_deg": float(np.rad2deg(np.linalg.norm(res.e1[after], axis=1)).max()),
            "saturated_fraction": vm.saturated_fraction, "alloc_error_max_n_m": vm.alloc_error_max_n_m,
            "altitude_lost_m": vm.altitude_lost_m}
    for key, value in want.items():
        assert float(row[key]) == pytest.approx(value, rel=1e-9), key  # the CSV keeps 10 digits
    assert row["crashed"] == str(vm.crashed)


def test_a_fault_leaves_the_run_bit_identical_to_the_healthy_one_up_to_its_onset(table3):
    _, results, _, _ = table3
    for a in AIRFRAMES:
        for k in LAWS:
            healthy = results[a, k, "healthy"]
            for c in CONDITIONS[1:]:
                res = results[a, k, c]
                if healthy.t[-1] < ONSET:  # diverged before the onset: then the whole run is the healthy one
                    assert res.t_stop == healthy.t_stop and np.array_equal(res.e1, healthy.e1), (a, k, c)
                    continue
                n = int(np.sum(healthy.t <= ONSET))
                assert np.sum(res.t <= ONSET) == n
                e_h = np.linalg.norm(healthy.e1[:n], axis=1).max()
                assert np.linalg.norm(res.e1[:n], axis=1).max() == e_h, (a, k, c)
                for name in ("e1", "Z", "rotor_speed", "tilt", "position"):
                    assert np.array_equal(getattr(res, name)[:n], getattr(healthy, name)[:n]), (a, k, c, name)


def test_healthy_tilt_all_rastc_is_within_10_percent_of_the_torque_level_paper_ise(table3):
    _, results, rows, _ = table3
    row = next(r for r in rows if (r["airframe"], r["controller"], r["condition"]) == ("tilt_all", "rastc", "healthy"))
    paper = tiltri.simulate(tiltri.load_scenario(PAPER), "rastc").metrics.ise_deg2s
    assert paper == pytest.approx(7.033, abs=5e-4)  # Table 1
    assert row["status"] == "completed" and not row["crashed"]
    assert row["ise_deg2s"] == pytest.approx(7.503, rel=2e-3)  # 6.7 % above the torque-level plant's
    assert 1.0 < row["ise_deg2s"] / paper < 1.10
    assert results["tilt_all", "rastc", "healthy"].vehicle_metrics.saturated_fraction < 0.01


def test_diverged_rows_are_crashes_with_nan_indices_and_completed_rows_are_finite(table3):
    _, results, rows, _ = table3
    diverged = [r for r in rows if r["status"] == "diverged"]
    assert diverged, "the paper's gains do diverge on this vehicle"
    for r in rows:
        if r["status"] == "diverged":
            assert r["crashed"] is True and all(math.isnan(r[k]) for k in INDICES), r
        else:
            assert r["status"] == "completed" and all(math.isfinite(r[k]) for k in INDICES), r
    # what docs/vehicle.md reports: both tilting airframes complete everything, RASTC diverges on the
    # healthy Y tricopter, and RASTC and SMC diverge on it before any fault starts
    assert all(r["status"] == "completed" and not r["crashed"] for r in rows if r["airframe"] != "tricopter_tail")
    assert results["tricopter_tail", "rastc", "healthy"].status == "diverged"
    assert all(results["tricopter_tail", law, c].t_stop < ONSET for law in ("rastc", "smc") for c in CONDITIONS)
    assert len(diverged) == 11


def test_the_figures_exist_as_png_and_pdf(table3):
    out = table3[0]
    for stem in FIGURES:
        for ext, magic in (("png", b"\x89PNG"), ("pdf", b"%PDF")):
            assert (out / f"{stem}.{ext}").read_bytes()[:4] == magic, stem


@pytest.mark.parametrize("name,condition", [("vehicle_paper", "healthy"), ("vehicle_rotor_fault", "tail_rotor_eta0.6"),
                                            ("vehicle_servo_fault", "servo_stuck")])
def test_the_scenario_files_are_the_tricopter_variants_of_table3(table3, name, condition):
    s = tiltri.load_scenario(SCENARIOS / f"{name}.toml")
    assert s.plant == "vehicle" and s.vehicle.airframe.name == "tricopter_tail"
    for law in LAWS:
        res, row = tiltri.simulate(s, law), table3[1]["tricopter_tail", law, condition]
        assert res.status == row.status and np.array_equal(res.e1, row.e1), (name, law)


def test_hover_scenario_settles_on_the_trim():
    res = tiltri.simulate(tiltri.load_scenario(SCENARIOS / "vehicle_hover.toml"), "rastc")
    assert res.status == "completed" and not res.vehicle_metrics.crashed
    assert np.max(np.abs(np.rad2deg(res.Z[-1]))) < 0.01
    np.testing.assert_allclose(res.rotor_speed[-1], [640.74, 640.74, 638.46], rtol=5e-3)  # docs/vehicle.md
    assert np.rad2deg(res.tilt[-1, 2]) == pytest.approx(6.84, abs=0.3)


def test_cli_prints_table3_and_notes_each_diverged_run_and_exits_0(table3, monkeypatch, capsys, tmp_path):
    _, results, rows, _ = table3
    monkeypatch.setattr(vehicle_study, "run_vehicle", lambda out, series=True: (results, rows))  # the table is made once per module
    assert cli.main(["vehicle", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert "Table 3" in captured.out and "e1_max_after_onset_deg" in captured.out
    assert "tail_rotor_eta0.6" in captured.out and "front_left_rotor_eta0.6" in captured.out
    notes = captured.err.strip().splitlines()
    bad = [(a, k, c) for (a, k, c), r in results.items() if r.status != "completed"]
    assert len(notes) == len(bad)
    for line, (a, k, c) in zip(notes, bad):
        assert line.startswith(f"note: {a}/{k}/{c} diverged: ") and results[a, k, c].diverged_message in line


def test_docs_report_table3_as_computed(table3):
    """The ISE table of docs/vehicle.md's Results: each cell is the ISE (4 digits) or the divergence time."""
    results = table3[1]
    text = (ROOT / "docs" / "vehicle.md").read_text().split("## Results", 1)[1]
    cells = {}
    for line in text.splitlines():
        parts = [p.strip() for p in line.strip().strip("|").split("|")]
        if len(parts) == 7 and parts[0] in AIRFRAMES:
            for condition, cell in zip(CONDITIONS, parts[2:]):
                cells[parts[0], parts[1], condition] = cell
    assert sorted(cells) == sorted(results)
    for key, cell in cells.items():
        res = results[key]
        if cell.startswith("diverged at "):
            assert res.status == "diverged" and float(cell.split()[2]) == pytest.approx(res.t_stop, abs=1e-3), key
        else:
            assert res.status == "completed" and float(cell) == pytest.approx(res.metrics.ise_deg2s, rel=5e-4), key

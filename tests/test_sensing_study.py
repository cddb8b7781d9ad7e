"""Table 4 (`tiltri sensing`): the three laws with simulated sensors and the attitude estimator in the
loop, on the paper's plant and on the tilt_all vehicle. Its rows against direct runs of the same
scenarios and against Tables 1 and 3, what the noise, the delay and the biased estimator do, the
diverged rows, the command, the figures and the numbers docs/sensing.md reports. Table 4 and its
figures are made once for the module."""

from __future__ import annotations

import copy
import csv
import math

import numpy as np
import pytest

import tiltri
from tiltri import cli
from tiltri.studies import sensing as sensing_study
from tiltri.studies import vehicle as vehicle_study
from tiltri.scenario import read_toml

from helpers import PAPER, ROOT

PLANTS = ["paper", "vehicle"]
LAWS = ["rastc", "rastc_nocuc", "smc"]
SENSING = ["perfect", "icm42688p", "mpu6000", "mpu6000_delay2", "mpu6000_delay2_bias_mahony"]
ESKF = "mpu6000_delay2_bias_eskf"  # the vehicle's only: the navigation filter on IMU, GNSS, baro and magnetometer
COLUMNS = ["plant", "controller", "sensing", "status", "ise_deg2s", "ise_law_deg2s", "energy", "chattering",
           "estimate_error_max_deg", "overshoot_max_pct", "settling_max_s"]
INDICES = COLUMNS[4:]
FIGURES = ["fig21_sensing_torques", "fig22_sensing_indices"]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="module")
def table4(sensing_study_run):
    out, results, rows = sensing_study_run
    with (out / "table4.csv").open() as fh:
        csv_rows = list(csv.DictReader(fh))
    by_key = {(r["plant"], r["controller"], r["sensing"]): r for r in rows}
    return out, results, rows, csv_rows, by_key


def _sections(sensing: str) -> dict:
    """The conditions as the study states them, written out here independently of tiltri.studies.sensing."""
    mpu = {"preset": "mpu6000", "seed": 1}
    return {"perfect": {},
            "icm42688p": {"sensors": {"preset": "icm42688p", "seed": 1}},
            "mpu6000": {"sensors": mpu},
            "mpu6000_delay2": {"sensors": {**mpu, "gyro": {"delay_samples": 2}, "accel": {"delay_samples": 2}}},
            "mpu6000_delay2_bias_mahony": {"sensors": {**mpu, "gyro": {"delay_samples": 2, "bias_deg_s": [1.0] * 3},
                                                       "accel": {"delay_samples": 2}}, "estimator": {}},
            ESKF: {"sensors": {**mpu, "gyro": {"delay_samples": 2, "bias_deg_s": [1.0] * 3},
                               "accel": {"delay_samples": 2}, "gnss": {"preset": "ublox_m8"},
                               "baro": {"preset": "ms5611"}, "mag": {"preset": "rm3100"}},
                   "navigation": read_toml(SCENARIOS / "flight_nav.toml")["navigation"]}}[sensing]


def _direct(plant: str, law: str, sensing: str) -> tiltri.Result:
    if plant == "paper":
        d = read_toml(PAPER)
    else:
        d = read_toml(SCENARIOS / "vehicle_paper.toml")
        d["vehicle"]["airframe"] = "tilt_all"
    d.update(copy.deepcopy(_sections(sensing)))
    return tiltri.simulate(tiltri.parse_scenario(d, "direct"), law)


def test_table4_has_33_rows_in_order_with_the_stated_columns(table4):
    out, results, rows, csv_rows, _ = table4
    assert list(csv_rows[0]) == COLUMNS
    order = [(p, k, s) for p in PLANTS for k in LAWS for s in SENSING + [ESKF] if p == "vehicle" or s != ESKF]
    assert [(r["plant"], r["controller"], r["sensing"]) for r in csv_rows] == order
    assert [(r["plant"], r["controller"], r["sensing"]) for r in rows] == order
    assert list(results) == order
    md = (out / "table4.md").read_text().splitlines()
    assert md[0].startswith("Table 4")
    assert sum(line.startswith(("| paper |", "| vehicle |")) for line in md) == 33
    assert not list(out.glob(".*tmp*")), "no temporary files left behind"
    assert all(r["status"] == "completed" for r in rows)  # with these sensors every run completes


@pytest.mark.parametrize("plant,law,sensing", [
    ("paper", "rastc", "mpu6000"), ("paper", "smc", "mpu6000_delay2_bias_mahony"),
    ("vehicle", "rastc_nocuc", "icm42688p"), ("vehicle", "smc", "mpu6000_delay2"),
    ("vehicle", "rastc", "mpu6000_delay2_bias_mahony"), ("vehicle", "smc", ESKF),
])
def test_rows_match_direct_runs_of_the_same_variants(table4, plant, law, sensing):
    row = table4[4][plant, law, sensing]
    csv_row = next(r for r in table4[3] if (r["plant"], r["controller"], r["sensing"]) == (plant, law, sensing))
    res = _direct(plant, law, sensing)
    assert row["status"] == csv_row["status"] == res.status == "completed"
    e = res.Z - res.y_d
    est = np.angle(np.exp(1j * (res.attitude_estimate - res.Z)))
    want = {"ise_deg2s": float(np.trapezoid(np.sum(e * e, axis=1), res.t)) * (180.0 / np.pi) ** 2,
            "ise_law_deg2s": res.metrics.ise_deg2s, "energy": res.metrics.energy,
            "chattering": res.metrics.chattering,
            "estimate_error_max_deg": float(np.rad2deg(np.max(np.abs(est))))}
    for key, value in want.items():
        assert row[key] == pytest.approx(value, rel=1e-12), key
        assert float(csv_row[key]) == pytest.approx(value, rel=1e-9, abs=1e-12), key  # the CSV keeps 10 digits
    np.testing.assert_array_equal(res.u, table4[1][plant, law, sensing].u)


def test_perfect_rows_are_table1_on_the_paper_plant_and_table3_on_tilt_all(table4):
    by_key = table4[4]
    paper = tiltri.load_scenario(PAPER)
    healthy = vehicle_study.vehicle_variant("tilt_all", "healthy")
    for law in LAWS:
        for plant, scenario in (("paper", paper), ("vehicle", healthy)):
            m = tiltri.simulate(scenario, law).metrics
            row = by_key[plant, law, "perfect"]
            assert row["ise_deg2s"] == row["ise_law_deg2s"] == m.ise_deg2s, (plant, law)
            assert (row["energy"], row["chattering"]) == (m.energy, m.chattering), (plant, law)
            assert row["estimate_error_max_deg"] == 0.0
    assert by_key["paper", "rastc", "perfect"]["ise_deg2s"] == pytest.approx(7.032681, abs=5e-7)  # Table 1
    assert by_key["paper", "rastc_nocuc", "perfect"]["ise_deg2s"] == pytest.approx(11.383, abs=5e-4)
    assert by_key["paper", "smc", "perfect"]["chattering"] == pytest.approx(5981, rel=1e-4)
    assert by_key["vehicle", "rastc", "perfect"]["ise_deg2s"] == pytest.approx(7.503, rel=2e-4)  # Table 3


def test_noise_raises_the_rastc_laws_chattering_tenfold_and_not_smcs(table4):
    """On the paper plant the noise of an MPU-6000 multiplies RASTC's chattering by about 20 and
    RASTC without CUC's by about 24; SMC, which switches at most samples already, chatters 6 % less."""
    c = {(p, k, s): r["chattering"] for (p, k, s), r in table4[4].items()}
    for law in ("rastc", "rastc_nocuc"):
        for plant in PLANTS:
            assert c[plant, law, "perfect"] < c[plant, law, "icm42688p"] < c[plant, law, "mpu6000"], (plant, law)
            assert c[plant, law, "mpu6000"] > 10.0 * c[plant, law, "perfect"], (plant, law)
    assert c["paper", "rastc", "mpu6000"] / c["paper", "rastc", "perfect"] == pytest.approx(19.8, abs=0.1)
    assert c["paper", "rastc_nocuc", "mpu6000"] / c["paper", "rastc_nocuc", "perfect"] == pytest.approx(23.6, abs=0.1)
    assert 0.9 < c["paper", "smc", "mpu6000"] / c["paper", "smc", "perfect"] < 0.96  # falls on the paper plant
    assert c["paper", "smc", "mpu6000"] < c["paper", "smc", "icm42688p"] < c["paper", "smc", "perfect"]
    assert c["vehicle", "smc", "mpu6000"] > 1.5 * c["vehicle", "smc", "perfect"]  # on the vehicle it rises
    for plant in PLANTS:  # SMC still chatters most by far
        assert c[plant, "smc", "mpu6000"] > 15.0 * c[plant, "rastc", "mpu6000"]


def test_noise_and_delay_leave_the_tracking_within_4_percent(table4):
    by_key = table4[4]
    for plant in PLANTS:
        for law in LAWS:
            ise = by_key[plant, law, "perfect"]["ise_deg2s"]
            for sensing in ("icm42688p", "mpu6000"):
                assert by_key[plant, law, sensing]["ise_deg2s"] == pytest.approx(ise, rel=0.04), (plant, law, sensing)
            assert by_key[plant, law, "mpu6000_delay2"]["ise_deg2s"] == pytest.approx(ise, rel=0.04), (plant, law)
    # the 2-sample delay lowers the ISE a little on the paper plant (less damping of the rate loop)
    for law in LAWS:
        assert by_key["paper", law, "mpu6000_delay2"]["ise_deg2s"] < by_key["paper", law, "mpu6000"]["ise_deg2s"]


def test_the_delay_slows_smcs_switching_and_leaves_rastcs_chattering(table4):
    by_key = table4[4]
    for plant in PLANTS:
        smc = by_key[plant, "smc", "mpu6000_delay2"]["chattering"] / by_key[plant, "smc", "mpu6000"]["chattering"]
        assert smc < 0.35, plant  # 0.278 on the paper plant, 0.329 on the vehicle
        for law in ("rastc", "rastc_nocuc"):
            ratio = by_key[plant, law, "mpu6000_delay2"]["chattering"] / by_key[plant, law, "mpu6000"]["chattering"]
            assert ratio == pytest.approx(1.0, abs=0.03), (plant, law)
    res = table4[1]
    late = res["paper", "smc", "perfect"].t >= 15.0
    switches = {s: int(np.sum(np.abs(np.diff(res["paper", "smc", s].u[late, 0])) > 0.5)) for s in ("perfect",
                                                                                                     "mpu6000_delay2")}
    assert switches["perfect"] > 3 * switches["mpu6000_delay2"]


def test_the_biased_estimator_costs_tracking_the_law_does_not_see_on_the_paper_plant(table4):
    """The law tracks its estimate as well as with perfect sensing (its ISE within 2 %, as close as
    the noise alone leaves it); the estimate is up to 0.88 deg off while the estimator learns the
    1 deg/s bias, so the true ISE is 2.3 to 3.1 times the law's."""
    by_key, results = table4[4], table4[1]
    for law in LAWS:
        row = by_key["paper", law, "mpu6000_delay2_bias_mahony"]
        assert row["ise_law_deg2s"] == pytest.approx(by_key["paper", law, "perfect"]["ise_deg2s"], rel=0.02), law
        assert 2.0 < row["ise_deg2s"] / row["ise_law_deg2s"] < 3.2, law
        assert 0.85 < row["estimate_error_max_deg"] < 0.9, law
        res = results["paper", law, "mpu6000_delay2_bias_mahony"]
        late = res.t >= 15.0
        assert np.rad2deg(np.max(np.abs(res.attitude_estimate[late] - res.Z[late]))) < 0.3, law  # being learnt
    # the estimator alone, with exact sensors, costs little here
    d = read_toml(PAPER)
    d["estimator"] = {}
    alone = tiltri.simulate(tiltri.parse_scenario(d, "estimator only"), "rastc")
    e = alone.Z - alone.y_d
    ise = float(np.trapezoid(np.sum(e * e, axis=1), alone.t)) * (180.0 / np.pi) ** 2
    assert ise == pytest.approx(7.048, abs=5e-4)
    assert np.rad2deg(np.max(np.abs(alone.attitude_estimate - alone.Z))) < 0.04


def test_on_the_vehicle_the_estimator_follows_the_thrust_axis_and_the_attitude_runs_off(table4):
    """On the vehicle the accelerometer reads the rotors' force over the mass, along the thrust axis
    while the vehicle accelerates: the estimator takes it for gravity, the estimate is pulled towards
    level, and the law, holding its estimate on the command, tilts the vehicle ever further."""
    by_key, results = table4[4], table4[1]
    for law in LAWS:
        row = by_key["vehicle", law, "mpu6000_delay2_bias_mahony"]
        perfect = by_key["vehicle", law, "perfect"]
        assert row["status"] == "completed" and row["estimate_error_max_deg"] > 20.0, law
        assert row["ise_deg2s"] > 400.0 * perfect["ise_deg2s"], law
        assert row["ise_law_deg2s"] < 1.3 * perfect["ise_deg2s"], law
        res = results["vehicle", law, "mpu6000_delay2_bias_mahony"]
        assert np.rad2deg(np.max(np.abs(res.Z[:, 0] - res.y_d[:, 0]))) > 30.0, law  # true roll error
        assert np.max(np.linalg.norm(res.velocity, axis=1)) > 40.0, law  # m/s
        assert not res.vehicle_metrics.crashed
    # the estimator alone, with exact sensors, does the same: the cause is its gravity reference
    d = read_toml(SCENARIOS / "vehicle_paper.toml")
    d["vehicle"]["airframe"] = "tilt_all"
    d["estimator"] = {}
    alone = tiltri.simulate(tiltri.parse_scenario(d, "estimator only"), "rastc")
    assert np.rad2deg(np.max(np.abs(alone.attitude_estimate - alone.Z))) > 40.0


def test_on_the_vehicle_the_navigation_filter_keeps_the_attitude_where_the_estimator_ran_off(table4):
    """The same biased, delayed MPU-6000 read by the error-state Kalman filter with GNSS, barometer and
    magnetometer: the GNSS velocity makes the tilt observable while the vehicle accelerates, so the
    attitude the law receives stays within about 2 deg of the truth (its largest error is in the first
    seconds, while the filter learns the 1 deg/s gyro bias; within 0.6 deg after 5 s) where the
    estimator's ran more than 20 deg off, and the true tracking error is over 200 times smaller."""
    by_key, results = table4[4], table4[1]
    for law in LAWS:
        row, mahony = by_key["vehicle", law, ESKF], by_key["vehicle", law, "mpu6000_delay2_bias_mahony"]
        assert row["status"] == "completed", law
        assert row["estimate_error_max_deg"] < 2.5 and mahony["estimate_error_max_deg"] > 20.0, law
        assert row["ise_deg2s"] < mahony["ise_deg2s"] / 30.0, law
        res = results["vehicle", law, ESKF]
        np.testing.assert_array_equal(res.attitude_estimate, res.nav_attitude)  # what the law received: the filter's
        err = np.rad2deg(np.abs(np.angle(np.exp(1j * (res.nav_attitude - res.Z)))))
        assert err[res.t > 5.0].max() < 0.6, law
        bias = np.rad2deg(res.nav_std[-1, :3])  # the filter's own attitude std at the end [deg]
        assert np.all(bias < 0.5), law
        assert np.max(np.linalg.norm(res.velocity, axis=1)) < 10.0, law  # m/s: the law flies the true attitude


def test_a_diverged_run_keeps_its_row_with_nan_indices():
    res = tiltri.simulate(vehicle_study.vehicle_variant("tricopter_tail", "healthy"), "smc")  # diverges before 8 s (Table 3)
    assert res.status == "diverged"
    row = sensing_study.sensing_row("vehicle", "perfect", res)
    assert list(row) == COLUMNS and row["status"] == "diverged"
    assert all(math.isnan(row[k]) for k in INDICES)


def test_cli_prints_table4_notes_each_diverged_run_and_exits_0(table4, monkeypatch, capsys, tmp_path):
    _, results, rows, _, _ = table4
    diverged = tiltri.simulate(vehicle_study.vehicle_variant("tricopter_tail", "healthy"), "smc")
    results = {**results, ("vehicle", "smc", "perfect"): diverged}
    monkeypatch.setattr(sensing_study, "run_sensing", lambda out, series=True: (results, rows))  # the table is made once per module
    assert cli.main(["sensing", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert "Table 4" in captured.out and "estimate_error_max_deg" in captured.out
    assert "mpu6000_delay2_bias_mahony" in captured.out and "22.222" in captured.out
    notes = captured.err.strip().splitlines()
    assert len(notes) == 1
    assert notes[0].startswith("note: vehicle/smc/perfect diverged: ") and diverged.diverged_message in notes[0]
    assert cli.build_parser().parse_args(["sensing"]).out.as_posix() == "out/sensing"


def test_the_figures_exist_as_png_and_pdf(table4):
    out = table4[0]
    for stem in FIGURES:
        for ext, magic in (("png", b"\x89PNG"), ("pdf", b"%PDF")):
            assert (out / f"{stem}.{ext}").read_bytes()[:4] == magic, stem


def test_make_paper_runs_the_sensing_study():
    makefile = (ROOT / "Makefile").read_text()
    target = makefile.split("\npaper:", 1)[1].split("\n\n", 1)[0]
    assert "tiltri sensing --out out/sensing" in target


def test_docs_report_table4_as_computed(table4):
    """The two tables of docs/sensing.md's Results: chattering [N m/s] and ISE of Z - y_d [deg^2 s],
    each cell to 4 significant digits."""
    by_key = table4[4]
    text = (ROOT / "docs" / "sensing.md").read_text().split("## Results", 1)[1]
    cells = {"chattering": {}, "ise_deg2s": {}}
    key = None
    for line in text.splitlines():
        if line.startswith("Chattering [N·m/s]:"):
            key = "chattering"
        elif line.startswith("ISE of the true tracking error"):
            key = "ise_deg2s"
        parts = [p.strip() for p in line.strip().strip("|").split("|")]
        if key and len(parts) == 7 and parts[0] in PLANTS:
            for sensing, cell in zip(SENSING, parts[2:]):
                cells[key][parts[0], parts[1], sensing] = float(cell)
    for name, got in cells.items():
        assert sorted(got) == sorted(k for k in by_key if k[2] != ESKF), name
        for k, value in got.items():
            assert value == pytest.approx(by_key[k][name], rel=5e-4), (name, k)

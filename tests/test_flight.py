"""The position flight stack (docs/flight.md): the position loop against its linear design, zero
altitude error, the fault detector's estimate and its false alarms, active allocation against the
fault, the landing of the stuck tail servo, bad mission input, and Table 5 (``tiltri flight``)."""

from __future__ import annotations

import copy
import math
import csv
import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

import tiltri
from tiltri.scenario import ScenarioError, parse_scenario, read_toml
from tiltri.studies import flight as flight_study_module
from tiltri.studies._common import bundled_scenario
from tiltri.studies.flight import FLIGHT_COLUMNS, FLIGHT_ONSET_S, flight_conditions, flight_row, flight_variant

from helpers import NAV_ROBUST, ROOT

ONSET = FLIGHT_ONSET_S


@pytest.fixture(scope="module")
def flight_data() -> dict:
    return read_toml(bundled_scenario("flight"))


def _calm(data: dict) -> dict:
    """flight.toml without its world and sensors: the vehicle, its actuators and the stack alone."""
    d = copy.deepcopy(data)
    for section in ("world", "sensors", "estimator"):
        d.pop(section, None)
    d["mission"]["legs"] = []
    return d


def test_altitude_step_follows_the_linear_design_of_the_vertical_cascade(flight_data):
    """A 5 cm climb of the calm vehicle: the down position follows the step response of the
    cascade's design, (s^3 + vel_p s^2 + (vel_p pos_p + vel_i) s + vel_i pos_p) with vel_d = 0 on
    the vertical (tt_posctl.h), closed around the ideal double integrator; the rotors' lag and the
    attitude loop leave it within 5 % of the step."""
    d = _calm(flight_data)
    d["mission"]["legs"] = [{"kind": "hold", "start_s": 1.0, "position_m": [0.0, 0.0, -0.05]}]
    d["simulation"]["duration_s"] = 8.0
    res = tiltri.simulate(parse_scenario(d, "climb"), "rastc")
    pc = parse_scenario(d, "climb").position_control
    kp, kv, ki = pc.position_p_1_s[2], pc.velocity_p_1_s[2], pc.velocity_i_1_s2[2]
    # x'' = kv (kp (r - x) - x') + ki int (kp (r - x) - x'): X/R = (kv kp s + ki kp) / (s^3 + kv s^2 + (kv kp + ki) s + ki kp)
    design = signal.lti([kv * kp, ki * kp], [1.0, kv, kv * kp + ki, ki * kp])
    poles = np.sort_complex(design.poles)
    assert poles.real.max() < 0
    after = res.t >= 1.0
    t = res.t[after] - 1.0
    _, y = signal.step(design, T=t)
    z = -(res.position[after, 2] - res.position[0, 2])  # the climb [m]
    assert np.max(np.abs(z - 0.05 * y)) < 0.05 * 0.05
    assert abs(z[-1] - 0.05) < 1e-3


@pytest.mark.parametrize("hte", [True, False])
def test_altitude_error_returns_to_zero_with_a_wrong_model_mass(flight_data, hte):
    """The laws' and the stack's model mass 10 % low: the velocity integrator (and the hover-thrust
    estimate) take the error back to zero; the estimate finds the true weight."""
    d = _calm(flight_data)
    d["control"]["model_mass_kg"] = 2.25
    d["position_control"]["hover_thrust_estimator"] = hte
    res = tiltri.simulate(parse_scenario(d, "mass"), "rastc")
    dz = res.position[:, 2] - res.position[0, 2]
    assert 1e-3 < np.max(np.abs(dz)) < 0.5  # it sags first, so the integrator has work to do
    assert np.max(np.abs(dz[res.t > 15.0])) < 2e-3
    if hte:
        assert res.hover_thrust[-1] == pytest.approx(2.5 * tiltri._core.GRAVITY, rel=0.01)


def _table5_hold(airframe: str, law: str, condition: str, allocation: str) -> tiltri.Result:
    """A Table 5 run (its world, IMU, tuned gains and fault) on the hold alone: no waypoint."""
    from tiltri.campaign.loading import _base_data

    d = _base_data(flight_variant(airframe, law, condition, allocation))
    d["mission"]["legs"] = []
    return tiltri.simulate(parse_scenario(d, f"{condition} (hold)"), law)


@pytest.mark.parametrize("rotor, condition", [(2, "tail_rotor_eta0.6"), (0, "front_left_rotor_eta0.6")])
def test_effectiveness_estimate_within_005_of_the_truth_within_1_s(rotor, condition):
    """Holding in the turbulence of Table 5: the faulty rotor's estimated effectiveness is within
    0.05 of 0.6 from 1 s after the onset to the end, the others (each relative to a reference the
    drag biases) within 0.1 of 1, and the fault is declared on that rotor only, within 1 s."""
    res = _table5_hold("tricopter_tail", "rastc", condition, "active")
    assert res.status == "completed"
    after = res.t >= ONSET + 1.0
    assert np.max(np.abs(res.eta_hat[after, rotor] - 0.6)) < 0.05
    others = [i for i in range(3) if i != rotor]
    assert np.max(np.abs(res.eta_hat[after][:, others] - 1.0)) < 0.1
    assert set(np.unique(res.fault_flags[after]).astype(int)) == {1 << rotor}
    declared = res.t[np.flatnonzero(res.fault_flags)[0]]
    assert ONSET < declared < ONSET + 1.0


def test_no_false_alarm_over_100_healthy_turbulent_runs(flight_data):
    """100 healthy holds of 10 s, each in its own draw of the turbulence and of the IMU and telemetry
    noise: the detector declares nothing."""
    d = copy.deepcopy(flight_data)
    d["mission"]["legs"] = []
    d["simulation"]["duration_s"] = 10.0
    declared, worst = 0, 0.0
    for seed in range(1, 101):
        d["world"]["wind"]["seed"] = seed
        d["sensors"]["seed"] = seed
        d.setdefault("vehicle", {})["telemetry"] = {"seed": seed}
        res = tiltri.simulate(parse_scenario(d, f"healthy {seed}"), "rastc")
        assert res.status == "completed"
        declared += int(np.any(res.fault_flags != 0))
        worst = max(worst, float(np.max(np.abs(res.eta_hat[res.t > 1.0] - 1.0))))
    assert declared == 0
    assert worst < 0.15


def test_active_allocation_holds_the_y_tricopter_within_1_m_after_the_tail_rotor_fault(flight_data):
    """Hold in moderate turbulence and a 5 m/s wind, the tail rotor at eta 0.6 from 8 s, active
    allocation, the law's Table 5 gains: within 1 m of the hold from the onset to the end."""
    res = _table5_hold("tricopter_tail", "rastc", "tail_rotor_eta0.6", "active")
    assert res.status == "completed"
    err = np.linalg.norm(res.position - res.position[0], axis=1)
    assert np.max(err[res.t >= ONSET]) < 1.0
    assert res.fault_flags[-1] == 1 << 2


def test_stuck_tail_servo_ends_in_a_controlled_landing():
    """The Y tricopter's tail servo sticks: active, the detector declares it, the allocator reports
    yaw lost, the stack gives up yaw and lands (slow and level enough); passive, it does not land."""
    res = tiltri.simulate(flight_variant("tricopter_tail", "rastc", "servo_stuck", "active"), "rastc")
    assert res.status == "landed", res.reason
    assert int(res.lost.max()) == 8  # yaw, and yaw only
    assert res.fault_flags[-1] == 1 << (3 + 2)  # the tail servo
    assert np.isnan(res.position_sp[-1, 2])  # the down axis free: landing
    passive = tiltri.simulate(flight_variant("tricopter_tail", "rastc", "servo_stuck", "passive"), "rastc")
    assert passive.status != "landed" and int(passive.lost.max()) == 0


def test_horizontal_force_mode_keeps_the_body_level_on_tilt_all(flight_data):
    """tilt_all with horizontal = "tilt_rotors", in the steady wind: the rotors' tilts make the force
    that holds the position while roll and pitch stay near 0; tilting the body, it rolls into the wind."""
    runs = {}
    for mode in ("tilt_body", "tilt_rotors"):
        d = copy.deepcopy(flight_data)
        d["vehicle"]["airframe"] = "tilt_all"
        d["position_control"]["horizontal"] = mode
        d["world"]["wind"]["turbulence_w20_m_s"] = 0.0
        d["mission"]["legs"] = []
        runs[mode] = tiltri.simulate(parse_scenario(d, mode), "rastc")
    steady = runs["tilt_body"].t > 5.0
    assert abs(np.rad2deg(runs["tilt_body"].Z[steady, 0]).mean()) > 5.0
    assert np.max(np.abs(np.rad2deg(runs["tilt_rotors"].Z[steady, :2]))) < 1.0
    assert np.max(np.abs(runs["tilt_rotors"].position[steady] - runs["tilt_rotors"].position[0])) < 0.5


def test_horizontal_force_mode_is_refused_on_the_y_tricopter(flight_data):
    d = copy.deepcopy(flight_data)
    d["position_control"]["horizontal"] = "tilt_rotors"
    with pytest.raises(ScenarioError, match="position_control.horizontal"):
        parse_scenario(d, "y tricopter")


@pytest.mark.parametrize("leg, field", [
    ({"kind": "teleport", "position_m": [1, 0, 0]}, "mission.legs[0].kind"),
    ({"kind": "waypoint"}, "mission.legs[0]"),
    ({"kind": "velocity", "velocity_m_s": [1, 0]}, "mission.legs[0].velocity_m_s"),
    ({"kind": "hold", "start_s": -1.0}, "mission.legs[0].start_s"),
])
def test_bad_mission_input_is_refused_with_exit_2_naming_the_field(tmp_path, leg, field):
    path = tmp_path / "bad.toml"
    legs = "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in leg.items())
    path.write_text(f'extends = "{(ROOT / "scenarios" / "flight.toml").as_posix()}"\n\n[[mission.legs]]\n{legs}')
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "run", str(path), "--controller", "rastc"],
                          capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    assert field in proc.stderr and str(path) in proc.stderr


def test_mission_on_the_paper_plant_is_refused(tmp_path):
    data = read_toml(ROOT / "scenarios" / "paper.toml")
    data["mission"] = {}
    with pytest.raises(ScenarioError, match="mission"):
        parse_scenario(data, "paper + mission")


@pytest.fixture(scope="module")
def flight_study(flight_study_run):
    return flight_study_run


def test_table5_has_a_row_per_airframe_law_condition_allocation_and_navigation(flight_study):
    out, results, rows = flight_study
    n_laws = len(tiltri.CORE_CONTROLLERS)
    assert len(rows) == sum(len(flight_conditions(af)) for af in ("tricopter_tail", "tilt_front", "tilt_all")) \
        * n_laws * 2 * 2
    with open(out / "table5.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert tuple(table[0]) == FLIGHT_COLUMNS and len(table) == len(rows)
    assert (out / "table5.md").read_text().startswith("Table 5")
    for fig in ("fig23_flight_paths", "fig24_flight_position_error", "fig25_flight_effectiveness",
                "fig26_flight_actuators", "fig27_flight_navigation"):
        assert (out / f"{fig}.png").is_file() and (out / f"{fig}.pdf").is_file()
    assert (out / "manifest.json").is_file()
    # the rows are what flight_row gives of the runs kept (the figures' law)
    by_key = {(r["airframe"], r["law"], r["condition"], r["allocation"], r["navigation"]): r for r in rows}
    assert list(by_key) == [(r["airframe"], r["law"], r["condition"], r["allocation"], r["navigation"]) for r in rows]
    assert {k[4] for k in results} == {"truth", "eskf"} and all(k[1] == "rastc" for k in results)
    for key, res in results.items():
        again = flight_row(*key[:4], res, navigation=key[4])
        assert {k: v for k, v in again.items() if not (isinstance(v, float) and np.isnan(v))} == \
            {k: v for k, v in by_key[key].items() if not (isinstance(v, float) and np.isnan(v))}


def test_table5_active_allocation_and_its_limits(flight_study):
    """RASTC flies every active run out (completes or lands) but tilt_all's tail rotor lost, which
    every law crashes either way (its two front rotors cannot cancel their pitch moment: no
    allocation can); no healthy run declares a fault; on the Y tricopter with the tail servo stuck,
    active allocation lands more laws than passive keeps flying, and every active run there reports
    yaw lost while no passive one does (on the true state)."""
    rows = [r for r in flight_study[2] if r["navigation"] == "truth"]
    for r in rows:
        if r["law"] == "rastc" and r["allocation"] == "active" and r["condition"] != "rotor_lost":
            assert r["status"] in ("completed", "landed"), r
        if r["condition"] == "healthy":
            assert np.isnan(r["detection_time_s"]) and r["lost_axes"] == "none", r
        if r["condition"] == "rotor_lost":
            assert r["crashed"], r
    stuck = [r for r in rows if r["airframe"] == "tricopter_tail" and r["condition"] == "servo_stuck"]
    active = [r for r in stuck if r["allocation"] == "active"]
    passive = [r for r in stuck if r["allocation"] == "passive"]
    assert all(r["lost_axes"] == "yaw" for r in active) and all(r["lost_axes"] == "none" for r in passive)
    assert sum(r["status"] == "landed" for r in active) > sum(r["status"] == "completed" and
                                                              r["max_position_error_m"] < 5.0 for r in passive)
    assert all(r["max_position_error_m"] > 5.0 for r in passive)


@pytest.mark.parametrize("airframe", ["tricopter_tail", "tilt_front", "tilt_all"])
def test_the_shipped_gains_are_the_tuning_of_the_shipped_flight_contest(airframe):
    """scenarios/gains/flight_AIRFRAME.json belongs to scenarios/contest_flight_AIRFRAME.toml as it is
    now (its digest: a changed contest file, training set or scenario model changes it; rerun
    `make flight-gains`), holds every law of it at the effort weight Table 5 flies, each with a gain
    per tuned number inside its bounds, and none failed a training run."""
    import json

    from tiltri.studies.flight import FLIGHT_GAINS_EFFORT, flight_gains
    from tiltri.tune import load_contest

    contest = load_contest(ROOT / "scenarios" / f"contest_flight_{airframe}.toml")
    data = json.loads((ROOT / "scenarios" / "gains" / f"flight_{airframe}.json").read_text())
    assert data["digest"] == contest.digest and data["contest"] == contest.spec.name
    assert data["train"] == [d.label for d in contest.train]
    assert [t["law"] for t in data["tunings"]] == list(contest.spec.laws)
    for t in data["tunings"]:
        assert t["effort_weight"] == FLIGHT_GAINS_EFFORT and t["train_failures"] == 0
        bounds = {g.column: (g.low, g.high) for g in contest.gains[t["law"]]}
        assert set(t["gains"]) == set(bounds)
        assert all(bounds[k][0] <= v <= bounds[k][1] for k, v in t["gains"].items())
        assert flight_gains(t["law"], airframe) == t["gains"]


def test_table5_on_the_filter_flies_the_robust_laws_as_on_the_truth(flight_study):
    """Navigated by the filter (GNSS, barometer, magnetometer, flight_nav.toml), every run of the laws
    of NAV_ROBUST crashes where it does on the true state and only there, no healthy run of theirs
    declares a fault, the attitude the law reads stays within 2 deg of the truth and the
    filter's position within 2 m of the true one (the receiver's wander, which GNSS alone cannot tell
    from the position but the filter's bias state holds in its std)."""
    rows = flight_study[2]
    key = lambda r: (r["airframe"], r["law"], r["condition"], r["allocation"])  # noqa: E731
    truth = {key(r): r for r in rows if r["navigation"] == "truth"}
    eskf = {key(r): r for r in rows if r["navigation"] == "eskf"}
    assert set(truth) == set(eskf)
    for k, r in eskf.items():
        assert math.isnan(truth[k]["nav_position_error_max_m"])
        if k[1] not in NAV_ROBUST:
            continue
        assert r["crashed"] == truth[k]["crashed"], k
        if k[2] == "healthy":
            assert np.isnan(r["detection_time_s"]), k
        if not r["crashed"]:
            assert 0 < r["nav_attitude_error_max_deg"] < 2.0, k
            assert 0 < r["nav_position_error_max_m"] < 2.0, k


def test_table5_rows_do_not_depend_on_the_worker_count(flight_study, tmp_path):
    part = dict(airframes=("tricopter_tail",), laws=("rastc",), conditions=("tail_rotor_eta0.6",),
                allocations=("active",), series=False, figures=False)
    one = flight_study_module.run_flight(tmp_path / "one", workers=1, **part)[1]
    two = flight_study_module.run_flight(tmp_path / "two", workers=2, **part)[1]
    whole = [r for r in flight_study[2] if (r["airframe"], r["law"], r["condition"], r["allocation"]) ==
             ("tricopter_tail", "rastc", "tail_rotor_eta0.6", "active")]
    strip = lambda rows: [{k: v for k, v in r.items() if not (isinstance(v, float) and np.isnan(v))}  # noqa: E731
                          for r in rows]
    assert len(one) == 2 and strip(one) == strip(two) == strip(whole)
    assert (tmp_path / "one" / "table5.csv").read_bytes() == (tmp_path / "two" / "table5.csv").read_bytes()
    assert not list((tmp_path / "one").glob("fig*"))  # figures=False draws none

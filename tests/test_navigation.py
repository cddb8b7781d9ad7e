"""The position flight stack navigating on the navigation filter (navigation.filter = "eskf",
tt_vehicle_fcs.h): scenarios/flight_nav.toml, flight.toml's hold and 5 m waypoint flown on the ESKF of
the raw IMU, a u-blox M8 class GNSS, an MS5611 class barometer and an RM3100 class magnetometer.

The filter models every sensor error as white. The receiver's position wander (2 m, 100 s) and the
barometer's drift (0.5 m, 300 s) are slow: over a 20 s flight they are biases that no white-noise
model can put inside its std, so the 3-sigma consistency is checked with those two terms set to
zero (the sensors' white noise, delays and rates kept) and the full presets are checked for what a
flight controller gets from them: a flight completed, the attitude within 1 deg, the position off by
about the receiver's own error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import tiltri
from tiltri import _core
from tiltri.errors import ScenarioError
from tiltri.scenario import parse_scenario, read_toml

ROOT = Path(__file__).resolve().parents[1]
NAV = ROOT / "scenarios" / "flight_nav.toml"
FLIGHT = ROOT / "scenarios" / "flight.toml"
WHITE = {"sensors": {"gnss": {"wander_h_m": 0.0, "wander_v_m": 0.0}, "baro": {"drift_m": 0.0}}}


def _scenario(path: Path = NAV, *overs: dict):
    d = read_toml(path)
    for o in overs:
        d = tiltri.scenario.merge(d, o)
    return parse_scenario(d, str(path))


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _inside_3sigma(err, std):
    return (np.abs(err) <= 3 * std).mean(axis=0)


def test_flight_nav_hold_and_waypoint_stay_inside_the_filters_3_sigma():
    r = tiltri.simulate(_scenario(NAV, WHITE), "rastc")
    assert r.status == "completed"
    assert r.nav_std.shape == (len(r.t), 9) and r.nav_position.shape == (len(r.t), 3)
    pos_in = _inside_3sigma(r.nav_position - r.position, r.nav_std[:, 6:9])
    vel_in = _inside_3sigma(r.nav_velocity - r.velocity, r.nav_std[:, 3:6])
    assert (pos_in >= 0.95).all(), pos_in
    assert (vel_in >= 0.95).all(), vel_in
    att = np.rad2deg(np.abs(_wrap(r.nav_attitude - r.Z))).max(axis=0)
    assert (att < 1.0).all(), att
    # the waypoint is flown on the filter: 5 m north within the acceptance radius at the end
    assert abs(r.position[-1, 0] - r.position[0, 0] - 5.0) < 0.5
    assert np.all(r.nav_status == 0)  # aligned, GNSS accepted, no std bound crossed
    assert 0 < r.nav_gnss_ratio.max() < 1  # every fix inside the gate


def test_flight_nav_with_the_full_presets_flies_with_the_attitude_inside_1_deg():
    r = tiltri.simulate(_scenario(), "rastc")
    assert r.status == "completed"
    roll_pitch = np.rad2deg(np.abs(_wrap(r.nav_attitude - r.Z)))[:, :2].max(axis=0)
    yaw = np.rad2deg(np.abs(_wrap(r.nav_attitude[:, 2] - r.Z[:, 2]))).max()
    assert (roll_pitch < 1.0).all() and yaw < 1.5, (roll_pitch, yaw)  # measured 0.62, 0.39 and 0.99 deg
    # the position is the receiver's: off by its wander (2.12 m per axis with the white noise), never
    # by more than 3 of it; the velocity, which has no wander, inside the filter's 3 sigma
    err = np.abs(r.nav_position - r.position)[:, :2].max()
    assert err < 3 * np.hypot(2.0, 0.7), err
    assert (_inside_3sigma(r.nav_velocity - r.velocity, r.nav_std[:, 3:6]) >= 0.95).all()


def test_a_gnss_outage_grows_the_error_inside_3_sigma():
    outage = {"sensors": {"gnss": {"outages": [{"start_s": 8.0, "end_s": 18.0}]}}}
    base = tiltri.simulate(_scenario(NAV, WHITE), "rastc")
    r = tiltri.simulate(_scenario(NAV, WHITE, outage), "rastc")
    assert r.status == "completed"
    during = (r.t >= 8.0) & (r.t < 18.0)
    err = np.linalg.norm((r.nav_position - r.position)[:, :2], axis=1)
    err0 = np.linalg.norm((base.nav_position - base.position)[:, :2], axis=1)
    assert err[during].max() > 3 * err0[during].max()  # dead reckoning drifts
    std_h = r.nav_std[:, 6]
    assert std_h[during][-1] > 2 * std_h[during][0]  # and the filter says so
    assert (_inside_3sigma(r.nav_position - r.position, r.nav_std[:, 6:9]) >= 0.95).all()
    after = r.t > 19.0  # the fix back: the error returns
    assert err[after].max() < 0.5 * err[during].max()


def _run_keeping_the_stack(s):
    """simulate, keeping the flight stack's params and state (the filter's counters) for the test."""
    core, kept = _core.load("float64"), {}  # the instance simulate runs on (load is cached by its argument)
    setup = core.setup_actuation

    def spy(*a, **k):
        act = setup(*a, **k)
        kept["act"] = act
        return act

    core.setup_actuation = spy
    try:
        r = tiltri.simulate(s, "rastc")
    finally:
        del core.setup_actuation
    return r, kept["act"]._keep[1]


def test_a_magnetic_disturbance_is_rejected_by_the_gate():
    dist = {"sensors": {"mag": {"disturbances": [{"start_s": 5.0, "end_s": 12.0, "field_frd_ut": [0.0, 30.0, 0.0]}]}}}
    clean, st0 = _run_keeping_the_stack(_scenario(NAV, WHITE))
    r, st = _run_keeping_the_stack(_scenario(NAV, WHITE, dist))
    assert r.status == "completed"
    mag = 3  # kind 3 of tt_eskf.h: the magnetometer heading
    # 7 s of a 100 Hz magnetometer: about 700 headings off by tens of degrees, each refused
    assert st.eskf.rejected[mag] - st0.eskf.rejected[mag] > 600, (st.eskf.rejected[mag], st0.eskf.rejected[mag])
    heading = np.rad2deg(np.abs(_wrap(r.nav_attitude[:, 2] - r.Z[:, 2]))).max()
    assert heading < 5.0, heading


def test_navigation_truth_reproduces_flight_toml_exactly():
    base = tiltri.simulate(_scenario(FLIGHT), "rastc")
    truth = tiltri.simulate(_scenario(FLIGHT, {"navigation": {"filter": "truth"}}), "rastc")
    assert truth.nav_position is None and truth.nav_std is None  # logged only with the filter
    for name in ("t", "Z", "Omega", "u", "position", "velocity", "rotor_speed", "tilt", "position_sp", "hover_thrust"):
        np.testing.assert_array_equal(getattr(truth, name), getattr(base, name), err_msg=name)


def test_the_filter_needs_the_sensors_and_flies_without_the_stack():
    d = read_toml(FLIGHT)
    d["navigation"] = {"filter": "eskf"}
    no_sensors = {k: v for k, v in d.items() if k not in ("sensors", "estimator")}
    with pytest.raises(ScenarioError, match=r"navigation\.filter.*\[sensors\]"):
        parse_scenario(no_sensors, "x.toml")
    no_stack = {k: v for k, v in d.items() if k not in ("mission", "position_control", "fault_tolerance")}
    assert not parse_scenario(no_stack, "x.toml").flight_stack  # attitude flight on the filter (Table 4)
    with pytest.raises(ScenarioError, match=r"sensors\.gnss\.preset"):
        parse_scenario(tiltri.scenario.merge(d, {"sensors": {"gnss": {"preset": "ms5611"}}}), "x.toml")


def test_presets_fill_the_sensor_sections_and_the_imu_gives_the_filters_densities():
    s = _scenario()
    assert s.sensors.gnss.delay_samples == 110 and s.sensors.gnss.period_samples == 100
    assert s.sensors.baro.period_samples == 20 and s.sensors.mag.noise_ut == pytest.approx(0.015)
    p = _core.load().fcs_params(s)
    assert p.nav == 1 and p.nav_decimation == 4
    assert p.eskf.delay == 28  # floor(110 / 4 + 1/2): the GNSS delay in filter samples
    assert p.eskf.gyro_noise == pytest.approx(np.deg2rad(0.0028))  # the ICM-42688-P's density
    assert p.eskf.accel_noise == pytest.approx(6.865e-4)
    assert p.eskf.gyro_bias_rw == pytest.approx(1e-5)  # the preset has no bias walk: the table default
    assert p.gnss.seed == p.baro.seed == p.mag.seed == s.sensors.seed
    assert len({p.gnss.stream, p.baro.stream, p.mag.stream, 0, 1, 2}) == 6  # streams apart from the IMU's
    set_one = _scenario(NAV, {"navigation": {"gyro_noise_rad_s_sqrthz": 1e-3}})
    assert _core.load().fcs_params(set_one).eskf.gyro_noise == pytest.approx(1e-3)

"""The position flight stack navigating on the navigation filter (navigation.filter = "eskf",
tt_vehicle_fcs.h): scenarios/flight_nav.toml, flight.toml's hold and 5 m waypoint flown on the ESKF of
the raw IMU, a u-blox M8 class GNSS, an MS5611 class barometer and an RM3100 class magnetometer.

The receiver's position wander (2 m, 100 s) and the barometer's drift (0.5 m, 300 s) are slow: over
a 20 s flight they are biases, which the filter carries as Gauss-Markov states (tt_eskf.h), their
sigma and tau taken from the sensor sections. The 3-sigma consistency is checked on the full presets
(the position, the GNSS bias and the baro bias estimates against the simulated ones) and with those
two terms set to zero (the bias states then inert: the white model, the sensors' white noise, delays
and rates kept); the full presets also for what a flight controller gets from them: a flight
completed, the attitude within 1 deg.
"""

from __future__ import annotations

import ctypes as C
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


def _sensor_biases(s, n: int) -> np.ndarray:
    """(n, 4) the run's simulated sensor biases at each controller sample: the GNSS wander N, E, D and
    the barometer's bias (walk + drift), of the latest sensor sample taken. The world's GNSS and
    barometer of the run's params (fcs_params: the same seed and streams, so the same draws) stepped
    on a truth at rest at the origin with their white noise, home, outages and delays off: what
    they read is then their bias alone."""
    core = _core.load("float64")
    T, lib = core.T.by_c_name, core.lib
    p = core.fcs_params(s)
    g, b = p.gnss, p.baro
    g.position_noise_h = g.position_noise_v = g.velocity_noise_h = g.velocity_noise_v = 0.0
    g.home[:] = (0.0, 0.0, 0.0)
    g.delay = g.n_outages = b.delay = 0
    b.noise = 0.0
    gs, bs, go, bo, tr = (T[n]() for n in ("tt_gnss_state", "tt_baro_state", "tt_gnss_output", "tt_baro_output",
                                           "tt_nav_truth"))
    assert lib.tt_gnss_init(C.byref(g), C.byref(gs)) == 0 and lib.tt_baro_init(C.byref(b), C.byref(bs)) == 0
    out = np.empty((n, 4))
    for k in range(n):
        tr.t = k * g.dt
        lib.tt_gnss_step(C.byref(g), C.byref(gs), C.byref(tr), C.byref(go))
        lib.tt_baro_step(C.byref(b), C.byref(bs), C.byref(tr), C.byref(bo))
        out[k, :3], out[k, 3] = go.pos, bo.alt
    return out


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
    assert (roll_pitch < 1.0).all() and yaw < 1.5, (roll_pitch, yaw)  # measured 0.41, 0.39 and 0.59 deg
    # the receiver's wander (2.12 m per axis with the white noise) goes to the GNSS bias state: the
    # position is off by far less (measured 0.93 m); the velocity inside the filter's 3 sigma
    err = np.abs(r.nav_position - r.position)[:, :2].max()
    assert err < np.hypot(2.0, 0.7), err
    assert (_inside_3sigma(r.nav_velocity - r.velocity, r.nav_std[:, 3:6]) >= 0.95).all()


def test_full_presets_the_position_and_the_sensor_biases_inside_the_filters_3_sigma():
    s = _scenario()  # flight_nav.toml as it is: the u-blox's wander and the MS5611's drift on
    r = tiltri.simulate(s, "rastc")
    assert r.status == "completed" and np.all(r.nav_status == 0)
    assert r.nav_bias.shape == r.nav_bias_std.shape == (len(r.t), 4)
    # the filter's sensor bias models are the sensor sections': 2, 2, 4 m over 100 s; 0.5 m over 300 s
    np.testing.assert_allclose(r.nav_bias_std[0], [2.0, 2.0, 4.0, 0.5], rtol=1e-12)
    pos_in = _inside_3sigma(r.nav_position - r.position, r.nav_std[:, 6:9])
    truth = _sensor_biases(s, len(r.t))
    err = r.nav_bias - truth
    bias_in = _inside_3sigma(err, r.nav_bias_std)
    baro = np.abs(err[:, 3])
    print(f"full presets: inside 3 sigma, position N E D {pos_in}, GNSS bias {bias_in[:3]}, baro bias {bias_in[3]};"
          f" baro bias {truth[0, 3]:.3f} -> {truth[-1, 3]:.3f} m, estimate {r.nav_bias[-1, 3]:.3f} m (std"
          f" {r.nav_bias_std[-1, 3]:.3f}), error {baro[0]:.3f} -> {baro[-1]:.3f} m (max {baro.max():.3f})")
    assert (pos_in >= 0.95).all(), pos_in  # measured 100 % on each axis
    assert (bias_in >= 0.95).all(), bias_in  # measured 100 %
    # the baro bias: 0.78 m at the start (the estimate starts at 0), 0.64 m at the end. The GNSS
    # height, which tells it, carries the receiver's 4 m vertical wander and is weighted by 5 m, so
    # the estimate moves slowly: its error from 0.78 to 0.47 m, never above the start's
    assert baro.max() <= baro[0] + 1e-9 and baro.max() < 1.0, baro.max()
    assert baro[-1] < 0.75 * baro[0], (baro[0], baro[-1])
    assert r.nav_bias_std[-1, 3] < r.nav_bias_std[0, 3]


def test_without_the_vertical_wander_the_gnss_height_teaches_the_baro_bias():
    s = _scenario(NAV, {"sensors": {"gnss": {"wander_v_m": 0.0}}})  # the baro drift kept
    r = tiltri.simulate(s, "rastc")
    assert r.status == "completed"
    assert r.nav_bias_std[0, 2] == 0 and np.all(r.nav_bias[:, 2] == 0)  # no vertical wander: that state inert
    truth = _sensor_biases(s, len(r.t))
    baro = np.abs(r.nav_bias[:, 3] - truth[:, 3])
    assert (_inside_3sigma(r.nav_bias - truth, r.nav_bias_std) >= 0.95).all()
    print(f"no vertical wander: baro bias error {baro[0]:.3f} -> {baro[-1]:.3f} m, std {r.nav_bias_std[-1, 3]:.3f} m")
    assert baro[-1] < 0.3 * baro[0], (baro[0], baro[-1])  # measured 0.78 -> 0.15 m
    assert r.nav_bias_std[-1, 3] < 0.35  # 0.29 m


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
    # the sensor bias models: the u-blox's wander and the MS5611's drift (no walk, no constant bias)
    assert (p.eskf.gnss_wander_h, p.eskf.gnss_wander_v, p.eskf.gnss_wander_tau) == (2.0, 4.0, 100.0)
    assert (p.eskf.baro_bias_std, p.eskf.baro_bias_tau) == (0.5, 300.0)
    white = _core.load().fcs_params(_scenario(NAV, WHITE)).eskf
    assert white.gnss_wander_h == white.gnss_wander_v == white.baro_bias_std == 0  # inert: the white model
    walk = {"sensors": {"baro": {"bias_m": 0.3, "bias_walk_m_sqrts": 0.02, "drift_m": 0.4, "drift_tau_s": 200.0}}}
    folded = _core.load().fcs_params(_scenario(NAV, walk)).eskf  # sigma^2 = b0^2 + drift^2 + K^2 tau / 2
    assert folded.baro_bias_std == pytest.approx(np.sqrt(0.3**2 + 0.4**2 + 0.02**2 * 200.0 / 2))
    assert folded.baro_bias_tau == 200.0
    set_bias = _scenario(NAV, {"navigation": {"gnss_wander_h_m": 1.5, "baro_bias_tau_s": 1000.0}})
    q = _core.load().fcs_params(set_bias).eskf
    assert (q.gnss_wander_h, q.gnss_wander_v, q.baro_bias_tau, q.baro_bias_std) == (1.5, 4.0, 1000.0, 0.5)
    assert p.gnss.seed == p.baro.seed == p.mag.seed == s.sensors.seed
    assert len({p.gnss.stream, p.baro.stream, p.mag.stream, 0, 1, 2}) == 6  # streams apart from the IMU's
    set_one = _scenario(NAV, {"navigation": {"gyro_noise_rad_s_sqrthz": 1e-3}})
    assert _core.load().fcs_params(set_one).eskf.gyro_noise == pytest.approx(1e-3)

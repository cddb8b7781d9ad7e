"""The rotor-level vehicle: the C core against the numpy transcription, the torque-level plant as its
ideal-actuator limit, and the airframe checks."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import tiltri
from reference import numpy_vehicle as nv
from tiltri import ScenarioError

from helpers import paper_dict

AIRFRAMES = ("tricopter_tail", "tilt_front", "tilt_all")
HEALTHY = {"effectiveness": [1.0, 1.0, 1.0], "bias_torque_n_m": [0.0, 0.0, 0.0]}


def vehicle_dict(airframe: str, ideal: bool = False, **sections) -> dict:
    d = paper_dict()
    d["vehicle"]["airframe"] = airframe
    d["vehicle"]["actuators"] = {"ideal": ideal}
    d["actuator_fault"] = dict(HEALTHY)
    for name, values in sections.items():
        d.setdefault(name, {}).update(copy.deepcopy(values))
    return d


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_ideal_actuators_reproduce_the_torque_level_plant(airframe):
    """With exact actuators the vehicle's attitude is the paper plant's (K_u = I, tau_f = 0) for every law."""
    vehicle = tiltri.parse_scenario(vehicle_dict(airframe, ideal=True))
    d = paper_dict()
    d["actuator_fault"] = dict(HEALTHY)
    torque = tiltri.parse_scenario(d)
    for law in tiltri.CORE_CONTROLLERS:
        a, b = tiltri.simulate(vehicle, law), tiltri.simulate(torque, law)
        assert a.status == b.status == "completed" and a.plant == "vehicle" and b.plant == "attitude"
        assert np.max(np.abs(a.Z - b.Z)) < 1e-9, (airframe, law)
        assert np.max(np.abs(a.alloc_error)) < 1e-9 * np.max(np.abs(a.wrench_cmd))
        np.testing.assert_allclose(a.wrench[:, 1:], a.u, rtol=0, atol=1e-9 * np.max(np.abs(a.u)))


class _PD:
    """A gentle attitude PD, so that no actuator limit is reached (the allocator is then exact)."""

    def init(self):
        return None

    def step(self, state, meas, ref, dt):
        return state, np.array([0.1, 0.2, 0.1]) * (-16.0 * (meas.Z - ref.yd) - 8.0 * meas.Omega)


def _numpy_commands(cfg, scenario):
    """The C loop's actuation in numpy: the PD torque, the thrust command, the allocation."""
    law, m, alt = _PD(), scenario.model_mass, scenario.vehicle.altitude
    steps = np.array(scenario.command.step_times_s)
    values = np.deg2rad(np.array(scenario.command.values_deg))

    class Meas:
        pass

    class Ref:
        pass

    def commands(t, x):
        meas, ref = Meas(), Ref()
        meas.Z, meas.Omega, ref.yd = x[nv.ZE], x[nv.OM], values[int(np.sum(t > steps))]
        _, tau = law.step(None, meas, ref, 0.0)
        c = max(np.cos(x[6]) * np.cos(x[7]), 0.2)
        T = m * (nv.G0 + alt.kp_1_s2 * x[2] + alt.kd_1_s * x[5]) / c
        return nv.allocate(cfg, np.concatenate([[T], tau]))

    return commands


@pytest.mark.parametrize("airframe", ["tricopter_tail", "tilt_front", "tilt_all"])
def test_core_vehicle_matches_the_numpy_transcription(airframe):
    d = vehicle_dict(airframe, simulation={"duration_s": 2.0},
                     command={"step_times_s": [1.0], "values_deg": [[2.0, -1.0, 1.5], [-1.0, 2.0, -2.0]]})
    s = tiltri.parse_scenario(d)
    res = tiltri.simulate(s, _PD())
    assert res.status == "completed" and res.saturated.max() == 0.0
    u = {k: np.array(v) for k, v in nv.PAPER_UNCERTAINTY.items()}
    cfg = nv.vehicle_cfg(airframe, duration=2.0, **u)
    x0 = s.initial_state
    cfg["x0"] = np.concatenate([x0[7:10], x0[10:13], x0[0:3], x0[3:6], [x0[6]], x0[13:16], x0[16:19]])
    ref = nv.simulate_vehicle(cfg, _numpy_commands(cfg, s))
    x = ref["x"]
    pairs = {"Z": x[:, nv.ZE], "Omega": x[:, nv.OM], "zeta": x[:, nv.ZETA], "position": x[:, nv.P],
             "velocity": x[:, nv.V], "rotor_speed": x[:, nv.W], "tilt": x[:, nv.ALPHA]}
    for name, want in pairs.items():
        have = getattr(res, name)
        scale = max(np.max(np.abs(want)), 1e-12)
        assert np.max(np.abs(have - want)) / scale < 1e-9, (airframe, name, np.max(np.abs(have - want)) / scale)
    assert np.max(np.abs(res.tilt)) > 1e-3 and np.ptp(res.rotor_speed) > 1.0  # the actuators really move


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_hover_settles_on_the_analytic_trim(airframe):
    """No command, no disturbance, uncertainty or coupling: the closed loop comes to the trim."""
    d = vehicle_dict(airframe, simulation={"duration_s": 10.0},
                     command={"step_times_s": [], "values_deg": [[0.0, 0.0, 0.0]]},
                     disturbance={"amplitude_n_m": [0.0, 0.0, 0.0]}, uncertainty={"coefficient": 0.0, "zeta_coupling": 0.0},
                     unmodeled_dynamics={"state_gain": 0.0, "forcing_amplitude": 0.0})
    d["vehicle"]["initial_attitude_deg"] = [0.0, 0.0, 0.0]
    res = tiltri.simulate(tiltri.parse_scenario(d), _PD())
    # the law holds the attitude level, so the trim is the allocation of [m g, 0, 0, 0]; on
    # tricopter_tail the tail's side force then accelerates the vehicle sideways (attitude control only)
    w, alpha = nv.allocate(nv.vehicle_cfg(airframe), [2.5 * nv.G0, 0.0, 0.0, 0.0])
    assert res.status == "completed"
    np.testing.assert_allclose(res.rotor_speed[-1], w, rtol=1e-6)
    np.testing.assert_allclose(res.tilt[-1], alpha, atol=1e-6)
    np.testing.assert_allclose(res.wrench[-1], [2.5 * nv.G0, 0, 0, 0], atol=1e-4)
    np.testing.assert_allclose(res.Z[-1], 0.0, atol=1e-6)
    lateral = np.abs(res.velocity[-1, :2]).max()
    assert (lateral > 1.0) if airframe == "tricopter_tail" else (lateral < 1e-2)


def test_an_airframe_that_cannot_make_an_axis_is_refused():
    d = vehicle_dict("tricopter_tail")
    d["vehicle"]["airframe"] = {"preset": "tricopter_tail",
                                "rotors": [{"position_m": [0.25, -0.433, 0.0], "spin": 1},
                                           {"position_m": [0.25, 0.433, 0.0], "spin": -1},
                                           {"position_m": [-0.5, 0.0, 0.0], "spin": 1}]}
    with pytest.raises(ScenarioError, match=r"fixed.toml: vehicle.airframe = 'tricopter_tail': .*cannot produce yaw "
                                            r"torque"):
        tiltri.parse_scenario(d, "fixed.toml")  # refused at load, before any run


def test_torque_level_faults_are_refused_on_a_vehicle():
    d = vehicle_dict("tilt_front")
    d["actuator_fault"]["effectiveness"] = [0.9, 1.0, 1.0]
    with pytest.raises(ScenarioError, match="faults act on rotors and servos"):
        tiltri.parse_scenario(d, "v.toml")


def test_an_unknown_preset_lists_the_shipped_ones():
    d = vehicle_dict("hexacopter")
    with pytest.raises(ScenarioError, match=r"vehicle.airframe = 'hexacopter': unknown preset \(allowed: tilt_all, "
                                            r"tilt_front, tricopter_tail\)"):
        tiltri.parse_scenario(d, "v.toml")


@pytest.mark.parametrize("airframe,faults,numpy_faults", [
    ("tricopter_tail", [{"time_s": 0.8, "rotor": 2, "effectiveness": 0.95}, {"time_s": 1.3, "servo": 2, "stuck": True}],
     [{"type": "rotor", "rotor": 2, "onset": 0.8, "eta": 0.95}, {"type": "servo_stuck", "rotor": 2, "onset": 1.3}]),
    ("tilt_all", [{"time_s": 0.5, "rotor": 0, "effectiveness": 0.95}, {"time_s": 0.9, "servo": 1, "bias_deg": 3.0},
                  {"time_s": 1.2, "servo": 2, "stuck_at_deg": 4.0}, {"time_s": 1.4, "servo": 0, "rate_deg_s": 20.0}],
     [{"type": "rotor", "rotor": 0, "onset": 0.5, "eta": 0.95},
      {"type": "servo_bias", "rotor": 1, "onset": 0.9, "bias": np.deg2rad(3.0)},
      {"type": "servo_stuck", "rotor": 2, "onset": 1.2, "angle": np.deg2rad(4.0)},
      {"type": "servo_rate", "rotor": 0, "onset": 1.4, "rate": np.deg2rad(20.0)}]),
])
def test_rotor_and_servo_faults_match_numpy_and_leave_the_run_before_onset_untouched(airframe, faults, numpy_faults):
    base = dict(simulation={"duration_s": 2.0},
                command={"step_times_s": [1.0], "values_deg": [[2.0, -1.0, 1.5], [-1.0, 2.0, -2.0]]})
    healthy = tiltri.simulate(tiltri.parse_scenario(vehicle_dict(airframe, **base)), _PD())
    d = vehicle_dict(airframe, **base)
    d["vehicle"]["faults"] = faults
    s = tiltri.parse_scenario(d)
    res = tiltri.simulate(s, _PD())
    onset = min(f["time_s"] for f in faults)
    before = res.t <= onset
    assert res.status == "completed"
    for name in ("Z", "Omega", "rotor_speed", "tilt", "position"):
        np.testing.assert_array_equal(getattr(res, name)[before], getattr(healthy, name)[before])
        assert np.max(np.abs(getattr(res, name)[~before] - getattr(healthy, name)[~before])) > 0, name
    u = {k: np.array(v) for k, v in nv.PAPER_UNCERTAINTY.items()}
    cfg = nv.vehicle_cfg(airframe, duration=2.0, faults=numpy_faults, **u)
    x0 = s.initial_state
    cfg["x0"] = np.concatenate([x0[7:10], x0[10:13], x0[0:3], x0[3:6], [x0[6]], x0[13:16], x0[16:19]])
    ref = nv.simulate_vehicle(cfg, _numpy_commands(cfg, s))["x"]
    for name, want in {"Z": ref[:, nv.ZE], "Omega": ref[:, nv.OM], "rotor_speed": ref[:, nv.W],
                       "tilt": ref[:, nv.ALPHA], "velocity": ref[:, nv.V]}.items():
        have = getattr(res, name)
        assert np.max(np.abs(have - want)) / max(np.max(np.abs(want)), 1e-12) < 1e-9, name


def test_vehicle_faults_are_checked_against_the_airframe():
    d = vehicle_dict("tilt_front")
    d["vehicle"]["faults"] = [{"time_s": 1.0, "servo": 2, "stuck": True}]
    with pytest.raises(ScenarioError, match=r"vehicle.faults\[0\].servo = 2: that rotor has no tilt servo"):
        tiltri.parse_scenario(d, "v.toml")
    d["vehicle"]["faults"] = [{"time_s": 1.0, "rotor": 3, "effectiveness": 0.5}]
    with pytest.raises(ScenarioError, match=r"vehicle.faults\[0\].rotor = 3: the airframe has rotors 0 to 2"):
        tiltri.parse_scenario(d, "v.toml")
    d["vehicle"]["faults"] = [{"time_s": 1.0, "servo": 0, "stuck": True, "bias_deg": 2.0}]
    with pytest.raises(ScenarioError, match="exactly one of stuck"):
        tiltri.parse_scenario(d, "v.toml")


def test_vehicle_metrics_from_their_definitions():
    from tiltri.metrics import vehicle_metrics

    Z = np.zeros((5, 3))
    pos = np.array([[0, 0, -1.0], [0, 0, -0.5], [0, 0, 0.5], [0, 0, -2.0], [0, 0, -1.0]])
    err = np.zeros((5, 4))
    err[2, 1:] = [0.3, 0.4, 0.0]
    m = vehicle_metrics(Z, pos, err, np.array([0, 1, 1, 0, 0.0]))
    assert (m.saturated_fraction, m.alloc_error_max_n_m, m.altitude_lost_m, m.crashed) == (0.4, 0.5, 1.5, False)
    pos[2, 2] = 1.5  # 2.5 m below the start
    assert vehicle_metrics(Z, pos, err, np.zeros(5)).crashed
    Z[3, 1] = np.deg2rad(61.0)
    assert vehicle_metrics(Z, np.zeros((5, 3)), err, np.zeros(5)).crashed
    assert vehicle_metrics(np.zeros((5, 3)), np.zeros((5, 3)), err, np.zeros(5), completed=False).crashed


def test_a_vehicle_run_reports_its_vehicle_metrics(paper):
    res = tiltri.simulate(tiltri.parse_scenario(vehicle_dict("tilt_all", simulation={"duration_s": 2.0})), _PD())
    vm = res.vehicle_metrics
    assert res.status == "completed" and vm.saturated_fraction == 0.0 and not vm.crashed
    assert vm.alloc_error_max_n_m < 1e-12 and 0.0 <= vm.altitude_lost_m < 0.05
    assert tiltri.simulate(paper, "rastc").vehicle_metrics is None

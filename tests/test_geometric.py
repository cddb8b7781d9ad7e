"""The geometric attitude law on SO(3) (Lee, Leok, McClamroch, CDC 2010, (10), (11), (16)):
the C core's "geometric" against the independent numpy transcription in
tests/reference/numpy_geometric.py, and convergence from a large attitude error."""

from __future__ import annotations

import numpy as np
import pytest

import tiltri
from reference.numpy_geometric import _self_test, attitude_error_angle, rot, simulate_geometric

from helpers import reference_cfg, scenario_with

#: gains of the tests: K_R = J wn^2, K_Omega = 2 zeta wn J for the paper's J = diag(0.1, 0.2, 0.1),
#: wn = 5 rad/s, zeta = 1 (critically damped near the set-point).
K_R = [2.5, 5.0, 2.5]        # [N m/rad]
K_OMEGA = [1.0, 2.0, 1.0]    # [N m s/rad]
GAINS = {"geometric": {"k_r_n_m_rad": K_R, "k_omega_n_m_s_rad": K_OMEGA}}
SIGNALS = ("Z", "Omega", "u", "e1", "e2", "v", "y_d")

#: the torque-level plant without disturbance, uncertainty, unmodeled dynamics or actuator fault
CLEAN = dict(actuator_fault={"effectiveness": [1.0, 1.0, 1.0], "bias_torque_n_m": [0.0, 0.0, 0.0]},
             disturbance={"amplitude_n_m": [0.0, 0.0, 0.0], "offset_n_m": [0.0, 0.0, 0.0]},
             uncertainty={"coefficient": 0.0, "zeta_coupling": 0.0},
             unmodeled_dynamics={"forcing_amplitude": 0.0, "state_gain": 0.0})


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest error relative to the signal's own scale (so near-zero samples do not inflate it)."""
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _control(**extra) -> dict:
    return {**GAINS, **extra}


def _numpy(s: tiltri.Scenario, command_fn=None, **overrides) -> dict:
    """The numpy loop on scenario s, with the law's inertia and torque limit read from s."""
    cfg = reference_cfg(s)
    cfg["J_model"] = np.array(s.model_inertia)
    cfg.update(overrides)
    u_max = s.control.torque_limit_n_m
    return simulate_geometric(cfg, K_R, K_OMEGA, None if u_max is None else np.array(u_max), command_fn)


def _assert_agree(res, ref):
    assert res.status == "completed" and np.all(np.isfinite(ref["Z"]))
    assert len(res.t) == len(ref["t"])
    np.testing.assert_array_equal(res.t, ref["t"])
    for name in SIGNALS:
        assert _rel(getattr(res, name), ref[name]) < 1e-9, name


def _error_angle(Z: np.ndarray, y_d: np.ndarray) -> np.ndarray:
    """Attitude error angle [rad] of each sample, arccos((trace(Rd^T R) - 1) / 2)."""
    return np.array([attitude_error_angle(rot(z), rot(y)) for z, y in zip(Z, y_d)])


def test_numpy_geometric_self_test():
    """hat/vee, the body-rate convention, Omega_d_dot by finite differences, zero errors on the
    desired trajectory, e_R = [sin a, 0, 0] for a rotation a about body x, the torque limit."""
    assert _self_test() is True


def test_core_matches_numpy_over_a_closed_loop_run():
    s = scenario_with(simulation={"duration_s": 2.0}, control=_control())
    ref = _numpy(s)
    assert len(ref["t"]) == 2001
    _assert_agree(tiltri.simulate(s, "geometric"), ref)

    # an active torque limit: a 153 deg initial error on the clean plant (the paper's disturbance
    # exceeds a limit that acts on the paper run), saturating every axis for about 0.1-0.5 s
    lim = 0.3
    s = scenario_with(simulation={"duration_s": 2.0}, **CLEAN, vehicle={"initial_attitude_deg": [60.0, -45.0, 120.0]},
                      control=_control(torque_limit_n_m=[lim, lim, lim]))
    ref = _numpy(s)
    res = tiltri.simulate(s, "geometric")
    _assert_agree(res, ref)
    for u in (ref["u"], res.u):
        assert np.all(np.abs(u) <= lim)
        assert np.all(np.sum(np.abs(u) == lim, axis=0) > 50)  # the limit really acts, on each axis


def _min_jerk_command(t0, T, a, b):
    """numpy form of docs/scenarios.md "Minimum-jerk transitions" for one step at t0."""
    a, b = np.asarray(a, float), np.asarray(b, float)

    def cmd(c, t):
        s = min(max((t - t0) / T, 0.0), 1.0)
        d = b - a
        return (a + d * (10 * s**3 - 15 * s**4 + 6 * s**5), d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T,
                d * (60 * s - 180 * s**2 + 120 * s**3) / T**2)
    return cmd


def test_core_matches_numpy_tracking_a_large_smooth_move():
    """Nonzero Omega_d and Omega_d_dot: a 1 s minimum-jerk move of tens of degrees on every axis,
    from a tumbling start, on the clean plant (exercises every term of (16))."""
    a, b = [10.0, -5.0, 20.0], [60.0, -40.0, 110.0]
    s = scenario_with(simulation={"duration_s": 1.5}, **CLEAN, control=_control(),
                      vehicle={"initial_attitude_deg": [30.0, 10.0, -20.0], "initial_rate_deg_s": [90.0, -60.0, 45.0]},
                      command={"step_times_s": [0.2], "values_deg": [a, b], "transition": "min_jerk",
                               "transition_s": 1.0})
    ref = _numpy(s, _min_jerk_command(0.2, 1.0, np.deg2rad(a), np.deg2rad(b)))
    assert np.max(np.abs(ref["e2"])) > 0.5 and np.max(np.abs(ref["v"])) > 0.3  # large errors, not the linear regime
    _assert_agree(tiltri.simulate(s, "geometric"), ref)


def _from_170_deg(**simulation) -> tiltri.Scenario:
    return scenario_with(simulation={"duration_s": 10.0, **simulation}, **CLEAN, control=_control(),
                         vehicle={"initial_attitude_deg": [170.0, 0.0, 0.0], "initial_rate_deg_s": [0.0, 0.0, 0.0]},
                         command={"values_deg": [[0.0, 0.0, 0.0]], "step_times_s": []})


def _assert_converged(t, Z, y_d):
    ang = np.rad2deg(_error_angle(Z, y_d))
    assert ang[0] == pytest.approx(170.0, abs=1e-9)
    assert np.max(ang[t >= 9.9]) < 0.1
    below = np.flatnonzero(ang < 0.1)
    assert below.size and t[below[0]] < 9.9  # reached before the end ...
    assert np.all(ang[below[0]:] < 0.1)       # ... and stays there


def test_converges_from_170_deg_without_disturbance():
    s = _from_170_deg()
    res = tiltri.simulate(s, "geometric")
    assert res.status == "completed" and res.t[-1] == pytest.approx(10.0)
    _assert_converged(res.t, res.Z, res.y_d)
    # the numpy transcription alone converges in the same case (at a 2 ms loop, to stay fast)
    ref = _numpy(s, plant_dt=2e-3, controller_dt=2e-3)
    assert ref["t"][-1] == pytest.approx(10.0)
    _assert_converged(ref["t"], ref["Z"], ref["y_d"])

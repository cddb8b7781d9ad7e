"""The plain-numpy rotor-level vehicle of tests/reference/numpy_vehicle.py checks itself: invariants,
trims, integration order, allocation, actuator responses, faults."""

from __future__ import annotations

import numpy as np
import pytest

from reference import numpy_loop
from reference.numpy_vehicle import (ALPHA, G0, NX, OM, P, PAPER_UNCERTAINTY, V, W, ZE, ZETA, _prepare,
                                     _self_test, airframe, allocate, hover_state, hover_trim, rot_nb, rot_R,
                                     rot_R_inv, rotor_wrench, simulate_vehicle, state_rate, vehicle_cfg,
                                     wrench_map)

AIRFRAMES = ("tricopter_tail", "tilt_front", "tilt_all")
d = np.deg2rad


def _has_servo(cfg):
    return np.linalg.norm(np.asarray(cfg["hinge"]), axis=1) > 0.0


def _hold(wc, ac):
    wc, ac = np.asarray(wc, dtype=float), np.asarray(ac, dtype=float)
    return lambda t, x: (wc, ac)


def _wrench(cfg, w, alpha, eta=np.ones(3)):
    F, M = rotor_wrench(_prepare(cfg), np.asarray(w), np.asarray(alpha), eta)
    return F, M


def test_self_test():
    assert _self_test()


def test_kinematics_match_the_attitude_reference():
    rng = np.random.default_rng(3)
    for _ in range(50):
        Z = rng.uniform(-1.2, 1.2, 3)
        assert np.array_equal(rot_R(Z), numpy_loop.rot_R(Z))
        assert np.allclose(rot_R_inv(Z), numpy_loop.rot_R_inv(Z), rtol=1e-15, atol=1e-15)
    R = rot_nb(np.array([0.0, 0.0, np.pi / 2]))  # yaw 90 deg: body x points east
    assert np.allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
    R = rot_nb(np.array([0.0, np.pi / 2, 0.0]))  # pitch 90 deg nose up: body x points up (-down)
    assert np.allclose(R @ [1.0, 0.0, 0.0], [0.0, 0.0, -1.0], atol=1e-15)


def test_airframes():
    for name in AIRFRAMES:
        a = airframe(name)
        assert a["mass"] == 2.5 and np.array_equal(a["J"], [0.1, 0.2, 0.1])
        assert a["k_m"] == 0.06 * a["k_f"] == 0.06 * 2.0e-5
        assert np.array_equal(a["spin"], [1.0, -1.0, 1.0])
    assert list(_has_servo(airframe("tricopter_tail"))) == [False, False, True]
    assert list(_has_servo(airframe("tilt_front"))) == [True, True, False]
    assert list(_has_servo(airframe("tilt_all"))) == [True, True, True]
    with pytest.raises(ValueError):
        airframe("quad")


# ----------------------------------------------------------------------- invariants
@pytest.mark.parametrize("J", [[0.1, 0.2, 0.1], [0.1, 0.2, 0.3]])
def test_torque_free_body_conserves_energy_and_momentum(J):
    rng = np.random.default_rng(7)
    x0 = np.zeros(NX)
    x0[OM] = rng.normal(0.0, 1.0, 3)
    x0[V] = rng.normal(0.0, 1.0, 3)
    x0[ZE] = rng.uniform(-0.3, 0.3, 3)
    cfg = vehicle_cfg("tilt_all", g=0.0, J=J, ideal_actuators=True, duration=5.0, plant_dt=1e-3, x0=x0)
    out = simulate_vehicle(cfg, _hold(np.zeros(3), np.zeros(3)))  # w = 0 held, no coupling terms
    X, Jv = out["x"], np.array(J)
    assert np.max(np.abs(X[:, ZE][:, 1])) < d(88.0)  # away from the Euler singularity
    Om = X[:, OM]
    ke = 0.5 * np.sum(Om * Jv * Om, axis=1)
    L = np.linalg.norm(Jv * Om, axis=1)
    assert np.max(np.abs(ke / ke[0] - 1.0)) < 1e-10
    assert np.max(np.abs(L / L[0] - 1.0)) < 1e-10
    assert np.max(np.abs(Om - Om[0])) > 0.1  # the body does tumble
    assert np.array_equal(X[:, V], np.tile(x0[V], (len(X), 1)))  # linear momentum m v constant
    assert np.allclose(X[:, P], out["t"][:, None] * x0[V], rtol=0.0, atol=1e-11)  # roundoff of 5e3 steps
    assert np.array_equal(X[:, W], np.zeros((len(X), 3)))


def test_free_fall_is_exact():
    cfg = vehicle_cfg("tricopter_tail", ideal_actuators=True, duration=2.0)
    out = simulate_vehicle(cfg, _hold(np.zeros(3), np.zeros(3)))
    t = out["t"]
    assert np.allclose(out["x"][:, V][:, 2], G0 * t, rtol=0.0, atol=1e-12)  # RK4 exact on polynomials, up to roundoff
    assert np.allclose(out["x"][:, P][:, 2], 0.5 * G0 * t**2, rtol=0.0, atol=1e-12)


# ----------------------------------------------------------------------- hover trim
@pytest.mark.parametrize("name", AIRFRAMES)
def test_hover_trim_is_an_equilibrium(name):
    cfg = vehicle_cfg(name)
    tr = hover_trim(cfg)
    x = hover_state(cfg)
    xd = state_rate(cfg, 0.0, x, tr["wc"], tr["ac"])
    assert np.max(np.abs(xd[V])) < 1e-12
    assert np.max(np.abs(xd[OM])) < 1e-12
    assert np.array_equal(xd[W], np.zeros(3)) and np.array_equal(xd[ALPHA], np.zeros(3))  # lag states at commands
    assert np.all((tr["wc"] > cfg["w_min"]) & (tr["wc"] < cfg["w_max"]))
    assert np.all((tr["ac"] >= cfg["tilt_min"]) & (tr["ac"] <= cfg["tilt_max"]))
    B, _ = wrench_map(cfg)  # M = 0, T = m g cos(phi) cos(theta): the linear system of the trim
    target = [cfg["mass"] * G0 * np.cos(tr["Z"][0]) * np.cos(tr["Z"][1]), 0.0, 0.0, 0.0]
    assert np.allclose(B @ tr["v"], target, rtol=0.0, atol=1e-12)
    out = simulate_vehicle(vehicle_cfg(name, x0=x, duration=1.0), _hold(tr["wc"], tr["ac"]))
    assert np.max(np.abs(out["x"][:, V])) < 1e-12 and np.max(np.abs(out["x"][:, OM])) < 1e-12


def test_overactuated_airframes_hover_level():
    for name in ("tilt_front", "tilt_all"):
        tr = hover_trim(vehicle_cfg(name))
        assert np.max(np.abs(tr["Z"])) < 1e-14 and np.max(np.abs(tr["F"][:2])) < 1e-14
        wc, ac = allocate(vehicle_cfg(name), [2.5 * G0, 0.0, 0.0, 0.0])
        assert np.allclose(wc, tr["wc"], rtol=1e-14) and np.allclose(ac, tr["ac"], rtol=0.0, atol=1e-14)


def _tail_closed_form(cfg, level):
    """T1 = T2 (roll); tan(alpha3) = kappa / l (yaw: tail side force against its reaction torque);
    2 a Tf = T3 (l cos alpha3 + kappa sin alpha3) (pitch); |F| = m g, or -F_z = m g if level."""
    a = cfg["rotor_pos"][0][0]                     # front arm along x
    l = -cfg["rotor_pos"][2][0]                    # tail arm along x
    kappa = cfg["k_m"] / cfg["k_f"]
    mg = cfg["mass"] * G0
    alpha3 = np.arctan2(kappa, l)
    s = np.hypot(l, kappa)
    Fy_hat = kappa / s                             # F_y / T3
    Fz_hat = -(s / a + l / s)                      # F_z / T3 = -(2 Tf + T3 cos alpha3) / T3
    T3 = mg / (-Fz_hat if level else np.hypot(Fy_hat, Fz_hat))
    Tf = T3 * s / (2.0 * a)
    phi = np.arctan2(-Fy_hat, -Fz_hat)
    return np.array([Tf, Tf, T3]), np.array([0.0, 0.0, alpha3]), phi


def test_tricopter_tail_trim_has_the_closed_form():
    cfg = vehicle_cfg("tricopter_tail")
    tr = hover_trim(cfg)
    T, alpha, phi = _tail_closed_form(cfg, level=False)
    assert np.allclose(tr["T"], T, rtol=1e-13)
    assert np.allclose(tr["alpha"], alpha, rtol=1e-13, atol=0.0)
    assert np.allclose(tr["wc"], np.sqrt(T / cfg["k_f"]), rtol=1e-13)
    assert np.isclose(tr["Z"][0], phi, rtol=1e-13) and tr["Z"][1] == 0.0 and tr["Z"][2] == 0.0
    assert np.isclose(np.rad2deg(alpha[2]), 6.842773, atol=1e-6)      # atan(0.06 / 0.5)
    assert np.isclose(np.rad2deg(phi), -2.268852, atol=1e-6)          # the tail's side force is rolled into the vertical
    # the linear system for [m g, 0, 0, 0] itself: same thrust ratios and tilt, -F_z = m g
    wc, ac = allocate(cfg, [cfg["mass"] * G0, 0.0, 0.0, 0.0])
    T_lvl, alpha_lvl, _ = _tail_closed_form(cfg, level=True)
    assert np.allclose(wc, np.sqrt(T_lvl / cfg["k_f"]), rtol=1e-13)
    assert np.allclose(ac, alpha_lvl, rtol=1e-13, atol=0.0)
    F, M = _wrench(cfg, wc, ac)                    # held level it drifts sideways at F_y / m
    assert np.isclose(F[1] / cfg["mass"], 0.3885361, atol=1e-7)


# ----------------------------------------------------------------------- integration order
@pytest.mark.parametrize("name", AIRFRAMES)
def test_rk4_error_falls_sixteenfold_per_halving(name):
    """Constant commands, tilt steps of a few degrees (below the rate limit), paper uncertainty on."""
    tr = hover_trim(vehicle_cfg(name))
    x0 = hover_state(vehicle_cfg(name))
    x0[W] += [-50.0, 40.0, -30.0]                  # rotor 1 spins down (tau_down), 0 and 2 up
    x0[ZE] += [0.05, -0.03, 0.1]
    x0[OM] = [0.2, -0.1, 0.3]
    x0[V] = [1.0, 0.0, -0.5]
    x0[ZETA] = 0.1
    wc = tr["wc"] + [10.0, -5.0, 8.0]
    ac = tr["ac"] + d(np.array([3.0, -2.0, 4.0])) * _has_servo(airframe(name))
    runs = {}
    for h in (2e-3, 1e-3, 5e-4, 2.5e-4, 6.25e-5):  # samples every 4 ms in every run
        cfg = vehicle_cfg(name, **PAPER_UNCERTAINTY, plant_dt=h, substeps=int(round(4e-3 / h)), duration=0.2, x0=x0)
        runs[h] = simulate_vehicle(cfg, _hold(wc, ac))["x"]
    fine = runs.pop(6.25e-5)
    rate_limit = d(300.0) * 0.02
    assert np.max(np.abs(ac - x0[ALPHA])) < rate_limit  # the servo never saturates its rate
    for group in (P, V, ZE, OM, W, ALPHA):
        err = [np.max(np.abs(runs[h][:, group] - fine[:, group])) for h in sorted(runs, reverse=True)]
        ratios = np.array(err[:-1]) / np.array(err[1:])
        assert np.all((ratios > 15.0) & (ratios < 18.0)), (group, err, ratios)


# ----------------------------------------------------------------------- allocation
@pytest.mark.parametrize("name", AIRFRAMES)
def test_allocation_is_exact_with_ideal_actuators(name):
    rng = np.random.default_rng(11)
    demands = np.column_stack([rng.uniform(5.0, 45.0, 40), rng.uniform(-2.0, 2.0, (40, 3))])
    demands = np.vstack([demands, [[-5.0, 0.5, -0.5, 0.2], [0.0, 0.0, 0.0, 0.0], [24.5, 0.0, 0.0, 3.0]]])  # odd ones
    worst = 0.0
    for dem in demands:
        wc, ac = allocate(vehicle_cfg(name), dem)
        cfg = vehicle_cfg(name, ideal_actuators=True, duration=2e-3, g=0.0)
        out = simulate_vehicle(cfg, _hold(wc, ac))
        x1 = out["x"][1]                          # after the sample: w = wc, alpha = ac, unclipped
        assert np.array_equal(x1[W], wc)
        assert np.array_equal(x1[ALPHA], np.where(_has_servo(cfg), ac, 0.0))
        F, M = _wrench(cfg, x1[W], x1[ALPHA])
        worst = max(worst, np.max(np.abs(np.concatenate([[-F[2]], M]) - dem)))
    assert worst < 1e-12


def test_ideal_actuators_do_not_clip():
    cfg = vehicle_cfg("tilt_all", ideal_actuators=True, duration=3e-3)
    wc, ac = np.array([-50.0, 2000.0, 0.0]), d(np.array([120.0, -70.0, 10.0]))
    x = simulate_vehicle(cfg, _hold(wc, ac))["x"]
    assert np.array_equal(x[1][W], wc) and np.array_equal(x[1][ALPHA], ac)
    assert np.array_equal(x[-1][W], wc) and np.array_equal(x[-1][ALPHA], ac)
    F, _ = _wrench(cfg, wc, ac)
    assert np.isclose(F @ [0.0, 0.0, -1.0], 2e-5 * (-2500.0 * np.cos(ac[0]) + 4e6 * np.cos(ac[1])), rtol=1e-14)


# ----------------------------------------------------------------------- actuators
def test_motor_lag_is_first_order_with_up_and_down_constants():
    h = 1e-3
    x0 = np.zeros(NX)
    x0[W] = [300.0, 900.0, 300.0]
    wc = np.array([800.0, 200.0, 1500.0])          # up, down, up to a clipped 1000
    cfg = vehicle_cfg("tricopter_tail", plant_dt=h, duration=0.2, x0=x0)
    out = simulate_vehicle(cfg, _hold(wc, np.zeros(3)))
    t, w = out["t"], out["x"][:, W]
    target = np.array([800.0, 200.0, 1000.0])
    tau = np.array([0.0125, 0.025, 0.0125])
    exact = target + (x0[W] - target) * np.exp(-t[:, None] / tau)
    rel = np.max(np.abs(w - exact) / np.abs(x0[W] - target))
    assert rel < 2e-7
    z = -h / tau                                    # RK4 stability polynomial: the discrete solution exactly
    R = 1.0 + z + z**2 / 2.0 + z**3 / 6.0 + z**4 / 24.0
    disc = target + (x0[W] - target) * R ** np.arange(len(t))[:, None]
    assert np.max(np.abs(w - disc)) < 1e-10


def test_servo_moves_at_its_rate_until_it_nears_the_command():
    h, rate, tau_s = 1e-3, d(300.0), 0.02
    ac = d(np.array([40.0, -40.0, 30.0]))
    cfg = vehicle_cfg("tilt_all", plant_dt=h, duration=0.7,
                      faults=[{"type": "servo_rate", "rotor": 2, "onset": 0.0, "rate": d(100.0)}])
    out = simulate_vehicle(cfg, _hold(np.full(3, 500.0), ac))
    t, alpha = out["t"], out["x"][:, ALPHA]
    rates = np.array([rate, rate, d(100.0)])
    for i in range(3):
        ramp = np.sign(ac[i]) * rates[i] * t
        # every RK4 stage of the step saturated: the ramp is exact
        sat = rates[i] * (t + h) <= abs(ac[i]) - rates[i] * tau_s
        assert sat.sum() > 50
        assert np.max(np.abs(alpha[sat, i] - ramp[sat])) < 1e-13
        # then it leaves the ramp, never passes the command, and settles on it
        after = ~sat & (t > 0.0)
        assert np.all(np.abs(alpha[after, i] - ramp[after]) > 0.0)
        assert np.all(np.abs(alpha[:, i]) <= abs(ac[i]) + 1e-15)
        assert abs(alpha[-1, i] - ac[i]) < 1e-6
    # commands beyond the hinge limits are clipped: tilt_front 90 deg max, a fixed tail never tilts
    cfg = vehicle_cfg("tilt_front", duration=1.0)
    x = simulate_vehicle(cfg, _hold(np.full(3, 500.0), d([120.0, -30.0, 20.0])))["x"][-1]
    assert np.allclose(x[ALPHA], d([90.0, -10.0, 0.0]), rtol=0.0, atol=1e-12) and x[ALPHA][2] == 0.0


# ----------------------------------------------------------------------- faults
def _pd_hover(cfg):
    """A small attitude/altitude PD around the trim, through the allocation."""
    tr = hover_trim(cfg)
    T0 = -tr["F"][2]
    J = np.asarray(cfg["J"])

    def commands(t, x):
        T = T0 + cfg["mass"] * (2.0 * x[V][2] + 1.0 * x[P][2])
        M = J * (-16.0 * (x[ZE] - tr["Z"]) - 8.0 * x[OM])
        return allocate(cfg, np.concatenate([[T], M]))
    return commands


def test_tail_rotor_fault_changes_nothing_before_its_onset():
    base = dict(plant_dt=1e-3, substeps=5, duration=2.0)
    cfg = vehicle_cfg("tricopter_tail", **base)
    cfg["x0"] = hover_state(cfg)
    healthy = simulate_vehicle(cfg, _pd_hover(cfg))
    faulty_cfg = dict(cfg, faults=[{"type": "rotor", "rotor": 2, "onset": 1.0, "eta": 0.6}])
    faulty = simulate_vehicle(faulty_cfg, _pd_hover(cfg))
    t = healthy["t"]
    before, after = t <= 1.0, t > 1.0               # the sample at 1 s ends the last healthy step
    assert np.array_equal(faulty["x"][before], healthy["x"][before])
    assert np.all(np.any(faulty["x"][after] != healthy["x"][after], axis=1))
    assert np.array_equal(faulty["eta"][:, 2], np.where(t >= 1.0, 0.6, 1.0))
    assert np.max(np.abs(healthy["x"][:, OM])) < 1e-9       # healthy: stays at the trim
    assert np.max(np.abs(faulty["x"][:, OM])) > 0.05        # faulty: disturbed


def test_fault_between_plant_steps_applies_from_the_next_step():
    cfg = vehicle_cfg("tilt_all", plant_dt=1e-3, substeps=1, duration=0.6)
    cfg["x0"] = hover_state(cfg)
    tr = hover_trim(cfg)
    healthy = simulate_vehicle(cfg, _hold(tr["wc"], tr["ac"]))
    faulty = simulate_vehicle(dict(cfg, faults=[{"type": "rotor", "rotor": 0, "onset": 0.5004, "eta": 0.9}]),
                              _hold(tr["wc"], tr["ac"]))
    k = np.arange(len(healthy["t"]))
    same = k <= 501                                 # first faulty step starts at 0.501, ends at sample 502
    assert np.array_equal(faulty["x"][same], healthy["x"][same])
    assert np.all(np.any(faulty["x"][~same] != healthy["x"][~same], axis=1))


def test_servo_faults():
    tr = hover_trim(vehicle_cfg("tilt_all"))
    wc = tr["wc"]
    ac = d(np.array([20.0, 20.0, 20.0]))
    faults = [{"type": "servo_stuck", "rotor": 0, "onset": 0.1, "angle": d(-5.0)},   # jumps, then frozen
              {"type": "servo_stuck", "rotor": 1, "onset": 0.05},                    # frozen where it is
              {"type": "servo_bias", "rotor": 2, "onset": 0.2, "bias": d(40.0)}]     # 20 + 40 clipped to 45
    cfg = vehicle_cfg("tilt_all", plant_dt=1e-3, duration=0.6, faults=faults)
    out = simulate_vehicle(cfg, _hold(wc, ac))
    t, alpha = out["t"], out["x"][:, ALPHA]
    k01, k05 = int(round(0.1 / 1e-3)), int(round(0.05 / 1e-3))
    assert alpha[k01 - 1, 0] > 0.0 and np.all(alpha[k01 + 1:, 0] == d(-5.0))
    assert np.all(alpha[k05:, 1] == alpha[k05, 1]) and 0.0 < alpha[k05, 1] < ac[1]
    assert abs(alpha[190, 2] - ac[2]) < 1e-4 and abs(alpha[-1, 2] - d(45.0)) < 1e-6
    with pytest.raises(ValueError):                 # no servo on a fixed rotor
        simulate_vehicle(vehicle_cfg("tricopter_tail", faults=[{"type": "servo_bias", "rotor": 0, "onset": 0.0,
                                                                "bias": 0.1}]), _hold(wc, ac))

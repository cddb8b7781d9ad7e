"""Properties of the laws, through the binding: values, invariants, hardening."""

from __future__ import annotations

import ctypes as C

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import tiltri
from tiltri import _core


def test_th2_hat_is_algebraic_in_th1_hat(paper_runs, paper):
    res = paper_runs["rastc"]
    s = paper.control.super_twisting
    expected = s.kappa + 4 * s.epsilon1**2 + 2 * s.epsilon1 * res.th1_hat
    np.testing.assert_allclose(res.th2_hat, expected, rtol=1e-15, atol=0)


def test_dynamic_signal_nonnegative_and_follows_its_ode(paper_runs, paper):
    res = paper_runs["rastc"]
    assert np.all(res.r >= 0)
    assert res.r[0] == paper.control.dynamic_signal.initial
    # (16) advanced by Euler at the controller period: r[k+1] = r[k] + dt (-gamma0 r[k] + x'x)
    dt, g0 = paper.simulation.controller_period_s, paper.control.dynamic_signal.decay_1_s
    rho = np.sum(res.Z**2, axis=1) + np.sum(res.Omega**2, axis=1)
    np.testing.assert_allclose(res.r[1:], res.r[:-1] + dt * (-g0 * res.r[:-1] + rho[:-1]), rtol=1e-13)


def test_nocuc_weights_never_move_and_cuc_weights_do(paper_runs):
    assert np.all(paper_runs["rastc_nocuc"].Theta_hat == 0)
    assert np.max(paper_runs["rastc"].theta_norm) > 1e-3
    assert paper_runs["smc"].Theta_hat is None and np.all(paper_runs["smc"].theta_norm == 0)
    np.testing.assert_allclose(paper_runs["rastc"].theta_norm,
                               np.sqrt(np.sum(paper_runs["rastc"].Theta_hat ** 2, axis=(1, 2))), rtol=1e-14)


def test_weights_are_logged_only_on_request(paper):
    res = tiltri.simulate(paper, "rastc")
    assert res.Theta_hat is None and res.theta_norm.shape == res.t.shape and res.theta_norm[-1] > 0


def _rastc(core, paper, cuc=True):
    p = core.rastc_params(paper, cuc)
    s = core.T.RastcState()
    assert core.lib.tt_rastc_init(C.byref(p), C.byref(s)) == _core.Status.OK
    return p, s


def _step(core, p, s, Z, Omega, yd=(0, 0, 0), dt=1e-3):
    T = core.T
    m = T.Meas(tuple(Z), tuple(Omega))
    ref = T.Ref(tuple(yd), (0, 0, 0), (0, 0, 0))
    out = T.Output()
    status = core.lib.tt_rastc_step(C.byref(p), C.byref(s), C.byref(m), C.byref(ref), dt, C.byref(out))
    return status, np.array(out.u[:]), out


def test_phi_against_hand_values(paper):
    core = _core.load()
    p, _ = _rastc(core, paper)
    zn = (C.c_double * 7)(0.5, -0.2, 0.1, 0.0, 0.3, 0.0, 1.0)
    phi = (C.c_double * 16)()
    core.lib.tt_rbf_phi(C.byref(p), zn, phi)
    z = np.array(zn[:])
    for j, mu in enumerate(paper.control.rbf.centers):
        arg = -np.sum((z - mu) ** 2)
        if arg <= -40.0:  # the floor of tt_rastc.h: activations below 4.2e-18 are exactly 0
            assert phi[j] == 0.0
        else:  # relative error ~ eps * |argument|
            assert phi[j] == pytest.approx(np.exp(arg), rel=1e-13, abs=0)
    assert abs(phi[5] - np.exp(-(0.25 + 1.44 + 0.81 + 1 + 0.49 + 1 + 0))) < 1e-16  # mu = 1, by hand


def test_zero_rate_error_gives_finite_torque(paper):
    core = _core.load()
    p, s = _rastc(core, paper)
    status, u, out = _step(core, p, s, Z=(0.05, 0.0, -0.03), Omega=(0, 0, 0), yd=(0.05, 0.0, -0.03))
    assert status == _core.Status.OK
    assert np.all(np.array(out.e2[:]) == 0) and np.all(np.isfinite(u))


@settings(max_examples=300, deadline=None)
@given(Z=st.tuples(st.floats(-1.4, 1.4), st.floats(-1.4, 1.4), st.floats(-3.2, 3.2)),
       W=st.tuples(*[st.floats(-20, 20)] * 3), yd=st.tuples(*[st.floats(-1, 1)] * 3),
       precision=st.sampled_from(["float64", "float32"]))
def test_any_finite_input_gives_finite_torque(paper, Z, W, yd, precision):
    """No NaN out of finite input, in either precision, including from a disturbed state."""
    core = _core.load(precision)
    p, s = _rastc(core, paper)
    for _ in range(3):
        status, u, _ = _step(core, p, s, Z, W, yd)
        assert status == _core.Status.OK
        assert np.all(np.isfinite(u))

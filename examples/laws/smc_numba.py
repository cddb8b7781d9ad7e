"""The paper's traditional SMC as a numba ``cfunc``: the C loop calls it directly, at native speed.

    .venv/bin/tiltri run scenarios/paper.toml --controller examples/laws/smc_numba.py:make_smc

``smc_step`` has the step signature of the core (``tiltri.controllers.numba_step_signature()``:
params, state, meas, ref, dt, out). Every pointer is read as a packed array of doubles: meas is
[Z, Omega] (6), ref is [yd, yd_dot, yd_ddot] (9), out is [u, e1, e2, v, th1_hat, th2_hat, r,
theta_norm] (16), set to 0 by the loop before each call. ``make_smc`` gives the params (15
doubles: J, k0, k1, k2, eta) and the state at the start of every run (e0, 3 doubles), from the
scenario. The arithmetic is that of ``smc.py``, on flat arrays; it returns ``Status.ERR_SINGULAR``
at gimbal lock as the core's laws do. The cfunc is compiled once, when the module is imported.
"""

from __future__ import annotations

import math

import numba
import numpy as np

import tiltri
from tiltri.controllers import NativeLaw, Status, numba_step_signature

OK, SINGULAR = int(Status.OK), int(Status.ERR_SINGULAR)
GIMBAL_COS_MIN = 1e-6  # |cos theta| below this is gimbal lock (TT_GIMBAL_COS_MIN)


@numba.njit
def smc_kernel(p, e0, m, r, dt, o):
    """One sample: p = [J, k0, k1, k2, eta] (3 each), e0 the state, m, r, o as in the module doc."""
    sphi, cphi, sth, cth = math.sin(m[0]), math.cos(m[0]), math.sin(m[1]), math.cos(m[1])
    if abs(cth) < GIMBAL_COS_MIN:
        return SINGULAR
    secth = 1.0 / cth
    tth = sth * secth
    W0, W1, W2 = m[3], m[4], m[5]
    Zdot = (W0 + sphi * tth * W1 + cphi * tth * W2, cphi * W1 - sphi * W2, (sphi * W1 + cphi * W2) * secth)
    e1, w, wdot = np.empty(3), np.empty(3), np.empty(3)
    for i in range(3):
        e1[i] = m[i] - r[i]                                              # (11)
        w[i] = -p[3 + i] * e0[i] - p[6 + i] * e1[i] + r[3 + i]           # (13), the bracket
        wdot[i] = -p[3 + i] * e1[i] - p[6 + i] * (Zdot[i] - r[3 + i]) + r[6 + i]
    x2c = (w[0] - sth * w[2], cphi * w[1] + cth * sphi * w[2], -sphi * w[1] + cth * cphi * w[2])
    pd, td = Zdot[0], Zdot[1]
    x2c_dot = (-cth * td * w[2] + (wdot[0] - sth * wdot[2]),
               -sphi * pd * w[1] + (cth * cphi * pd - sth * sphi * td) * w[2] + (cphi * wdot[1] + cth * sphi * wdot[2]),
               -cphi * pd * w[1] + (-cth * sphi * pd - sth * cphi * td) * w[2] + (-sphi * wdot[1] + cth * cphi * wdot[2]))
    J0, J1, J2 = p[0], p[1], p[2]
    JW0, JW1, JW2 = J0 * W0, J1 * W1, J2 * W2
    f = (-(W1 * JW2 - W2 * JW1) * (1.0 / J0), -(W2 * JW0 - W0 * JW2) * (1.0 / J1),
         -(W0 * JW1 - W1 * JW0) * (1.0 / J2))                            # (4)
    RinvT_e1 = (e1[0], sphi * tth * e1[0] + cphi * e1[1] + sphi * secth * e1[2],
                cphi * tth * e1[0] - sphi * e1[1] + cphi * secth * e1[2])
    W = (W0, W1, W2)
    for i in range(3):
        e2 = W[i] - x2c[i]
        s = 1.0 if e2 > 0 else (-1.0 if e2 < 0 else 0.0)
        v = p[12 + i] * s
        o[i] = p[i] * (x2c_dot[i] - f[i] - p[9 + i] * e2 - RinvT_e1[i] - v)   # u
        o[3 + i], o[6 + i], o[9 + i] = e1[i], e2, v
    for i in range(3):
        e0[i] = e0[i] + dt * e1[i]
    return OK


@numba.cfunc(numba_step_signature())
def smc_step(params, state, meas, ref, dt, out):
    return smc_kernel(numba.carray(params, 15), numba.carray(state, 3), numba.carray(meas, 6),
                      numba.carray(ref, 9), dt, numba.carray(out, 16))


def make_smc(scenario: tiltri.Scenario) -> NativeLaw:
    """The law with the scenario's model inertia and gains (``[control]``, ``[control.smc]``)."""
    c = scenario.control
    params = np.concatenate([scenario.model_inertia, c.integral_gain_1_s2, c.attitude_gain_1_s, c.rate_gain_1_s,
                             c.smc.switching_gain_rad_s2])
    return NativeLaw(smc_step, params=params, state=np.zeros(3), name="smc_numba")

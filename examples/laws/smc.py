"""The paper's traditional SMC written as a user law in plain Python.

    .venv/bin/tiltri run scenarios/paper.toml --controller examples/laws/smc.py:make_smc

``make_smc`` is a factory: tiltri calls it with the Scenario and runs what it returns, an object
with ``init() -> state`` and ``step(state, meas, ref, dt) -> (state, out)``. The C loop calls
``step`` back at every sample (docs/user_laws.md); ``smc_numba.py`` and ``smc.c`` are the same
law at native speed. The arithmetic follows ``core/src/flight/outer.c`` and ``smc.c`` operation by
operation, so the three forms and the core's ``smc`` give the same trajectory. Like the core
law it reads the model inertia and the gains of ``[control]``; unlike it, it applies no
``torque_limit_n_m``.
"""

from __future__ import annotations

import math

import numpy as np

import tiltri


class SMC:
    """u = J (x2c_dot - f - k2 e2 - R^-T e1 - eta sign(e2)) on the outer loop (11)-(14)."""

    def __init__(self, J, k0, k1, k2, eta):
        self.J, self.k0, self.k1, self.k2, self.eta = (np.asarray(x, dtype=float) for x in (J, k0, k1, k2, eta))

    def init(self):
        return np.zeros(3)  # e0, the integral of e1 [rad s]

    def step(self, e0, meas, ref, dt):
        Z, W = meas.Z, meas.Omega
        J, k0, k1, k2 = self.J, self.k0, self.k1, self.k2
        sphi, cphi, sth, cth = math.sin(Z[0]), math.cos(Z[0]), math.sin(Z[1]), math.cos(Z[1])
        secth = 1.0 / cth
        tth = sth * secth
        # (5): Z_dot = R^-1 Omega
        Zdot = np.array([W[0] + sphi * tth * W[1] + cphi * tth * W[2], cphi * W[1] - sphi * W[2],
                         (sphi * W[1] + cphi * W[2]) * secth])
        e1 = Z - ref.yd                                   # (11)
        w = -k0 * e0 - k1 * e1 + ref.yd_dot               # (13), the bracket
        wdot = -k0 * e1 - k1 * (Zdot - ref.yd_dot) + ref.yd_ddot
        x2c = np.array([w[0] - sth * w[2], cphi * w[1] + cth * sphi * w[2], -sphi * w[1] + cth * cphi * w[2]])
        pd, td = Zdot[0], Zdot[1]
        x2c_dot = np.array([
            -cth * td * w[2] + (wdot[0] - sth * wdot[2]),
            -sphi * pd * w[1] + (cth * cphi * pd - sth * sphi * td) * w[2] + (cphi * wdot[1] + cth * sphi * wdot[2]),
            -cphi * pd * w[1] + (-cth * sphi * pd - sth * cphi * td) * w[2] + (-sphi * wdot[1] + cth * cphi * wdot[2])])
        e2 = W - x2c
        JW, g = J * W, 1.0 / J
        f = np.array([-(W[1] * JW[2] - W[2] * JW[1]) * g[0], -(W[2] * JW[0] - W[0] * JW[2]) * g[1],
                      -(W[0] * JW[1] - W[1] * JW[0]) * g[2]])  # (4)
        RinvT_e1 = np.array([e1[0], sphi * tth * e1[0] + cphi * e1[1] + sphi * secth * e1[2],
                             cphi * tth * e1[0] - sphi * e1[1] + cphi * secth * e1[2]])
        v = self.eta * np.sign(e2)
        u = J * (x2c_dot - f - k2 * e2 - RinvT_e1 - v)
        return e0 + dt * e1, tiltri.ControlOutput(u=u, e1=e1, e2=e2, v=v)


def make_smc(scenario: tiltri.Scenario) -> SMC:
    """The law with the scenario's model inertia and gains (``[control]``, ``[control.smc]``)."""
    c = scenario.control
    return SMC(scenario.model_inertia, c.integral_gain_1_s2, c.attitude_gain_1_s, c.rate_gain_1_s,
               c.smc.switching_gain_rad_s2)

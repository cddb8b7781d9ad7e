"""Independent plain-numpy transcription of the geometric attitude controller on SO(3).

T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on SE(3)",
IEEE CDC 2010, attitude part: (10) e_R, (11) e_Omega, (16) M (cited as L(10), L(11), L(16)).
Gains are diagonal: K_R = diag(k_R) [N m/rad], K_Omega = diag(k_Omega) [N m s/rad].

tiltri conventions (docs/model.md, "Signals and frames"): Z = [phi, theta, psi] ZYX Euler angles,
rotation body->world R(Z) = Rz(psi) Ry(theta) Rx(phi); body rates Omega = W(Z) Z_dot with W the
Euler-rate matrix of Chao et al. (2) (called R(Z) there and rot_R in numpy_loop.py; here W, so it
is not confused with the rotation matrix). The desired rotation and rates come from the Euler
command: Rd = R(yd), Omega_d = W(yd) yd_dot, Omega_d_dot = d/dt (W(yd) yd_dot).

The closed loop reuses the plant, RK4, command and digital loop (zero-order hold, substeps,
logging) of numpy_loop.py with this law in place of the paper's; the law has no internal state.
"""
import numpy as np

from reference.numpy_loop import _prepare, command, rk4_step


# ----------------------------------------------------------------------- SO(3) helpers
def hat(w):
    """hat(w) x = w x x.                                                         # L: hat map"""
    return np.array([[0.0, -w[2], w[1]],
                     [w[2], 0.0, -w[0]],
                     [-w[1], w[0], 0.0]])


def vee(S):
    """Inverse of hat on skew-symmetric matrices.                                # L: vee map"""
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def rot(Z):
    """Body->world rotation R(Z) = Rz(psi) Ry(theta) Rx(phi) (ZYX Euler)."""
    sp, cp = np.sin(Z[0]), np.cos(Z[0])
    st, ct = np.sin(Z[1]), np.cos(Z[1])
    ss, cs = np.sin(Z[2]), np.cos(Z[2])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
    Ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    Rz = np.array([[cs, -ss, 0.0], [ss, cs, 0.0], [0.0, 0.0, 1.0]])
    return Rz @ Ry @ Rx


def euler_rate_matrix(Z):
    """W(Z): Omega = W(Z) Z_dot (Chao et al. (2); not the rotation matrix)."""
    sp, cp = np.sin(Z[0]), np.cos(Z[0])
    st, ct = np.sin(Z[1]), np.cos(Z[1])
    return np.array([[1.0, 0.0, -st],
                     [0.0, cp, ct * sp],
                     [0.0, -sp, ct * cp]])


def euler_rate_matrix_dot(Z, Z_dot):
    """dW/dt along Z(t), analytic: (dW/dphi) phi_dot + (dW/dtheta) theta_dot (W has no psi)."""
    sp, cp = np.sin(Z[0]), np.cos(Z[0])
    st, ct = np.sin(Z[1]), np.cos(Z[1])
    pd, td = Z_dot[0], Z_dot[1]
    return np.array([[0.0, 0.0, -ct * td],
                     [0.0, -sp * pd, -st * sp * td + ct * cp * pd],
                     [0.0, -cp * pd, -st * cp * td - ct * sp * pd]])


def desired_rates(yd, yd_dot, yd_ddot):
    """Omega_d = W(yd) yd_dot and its time derivative W(yd) yd_ddot + W_dot(yd, yd_dot) yd_dot."""
    W = euler_rate_matrix(yd)
    Om_d = W @ yd_dot
    Om_d_dot = W @ yd_ddot + euler_rate_matrix_dot(yd, yd_dot) @ yd_dot
    return Om_d, Om_d_dot


def attitude_error_angle(R, Rd):
    """Angle [rad] of the rotation Rd^T R: arccos((trace(Rd^T R) - 1) / 2)."""
    c = 0.5 * (np.trace(Rd.T @ R) - 1.0)
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


# ----------------------------------------------------------------------- the law
def geometric_step(J, k_R, k_Omega, u_max, Z, Om, yd, yd_dot, yd_ddot):
    """One sample of the geometric attitude law; returns dict(u, e1, e2, v)."""
    J = np.asarray(J, dtype=float)                                               # J = diag(J), model inertia
    k_R, k_Om = np.asarray(k_R, dtype=float), np.asarray(k_Omega, dtype=float)  # K_R, K_Omega diagonal
    Z, Om = np.asarray(Z, dtype=float), np.asarray(Om, dtype=float)
    yd, yd_dot, yd_ddot = (np.asarray(a, dtype=float) for a in (yd, yd_dot, yd_ddot))
    R, Rd = rot(Z), rot(yd)                                                      # R, R_d in SO(3)
    Om_d, Om_d_dot = desired_rates(yd, yd_dot, yd_ddot)                          # Omega_d, Omega_d_dot
    RtRd = R.T @ Rd                                                              # R^T R_d, L(11), L(16)
    e_R = 0.5 * vee(Rd.T @ R - R.T @ Rd)                                         # L(10)
    e_Om = Om - RtRd @ Om_d                                                      # L(11)
    JOm = J * Om
    M = (-k_R * e_R - k_Om * e_Om                                                # L(16): -k_R e_R - k_Omega e_Omega
         + np.cross(Om, JOm)                                                     # L(16): + Omega x J Omega
         - J * (hat(Om) @ RtRd @ Om_d - RtRd @ Om_d_dot))                        # L(16): - J (hat(Om) R^T Rd Om_d - R^T Rd Om_d_dot)
    u = M.copy()
    if u_max is not None:
        lim = np.asarray(u_max, dtype=float)
        on = lim > 0.0                                                           # 0: no limit on that axis
        u[on] = np.clip(M[on], -lim[on], lim[on])                                # per-axis torque limit
    return dict(u=u, e1=Z - yd, e2=e_Om, v=e_R)                                  # telemetry: e1 Euler error, e2 = e_Omega, v = e_R


# ----------------------------------------------------------------------- loop
def simulate_geometric(cfg, k_R, k_Omega, u_max=None, command_fn=None):
    """Closed loop of numpy_loop.simulate_reference with the geometric law. cfg as there
    (tests/helpers.reference_cfg); optional cfg['J_model'] is the inertia the law assumes
    (default cfg['J'], the plant's); command_fn(c, t) -> (y_d, yd_dot, yd_ddot) replaces
    numpy_loop.command (raw steps, zero derivatives) when given."""
    command_fn = command if command_fn is None else command_fn
    J_model = np.asarray(cfg.get('J_model', cfg['J']), dtype=float)
    c = _prepare(cfg)
    h = c['plant_dt']
    m = int(round(c['controller_dt'] / h))
    Np = int(round(c['duration'] / h))
    N = Np // m
    X = np.concatenate([c['Z0'], c['Omega0'], [c['zeta0']]])
    out = {k: np.zeros((N + 1, 3)) for k in ('Z', 'Omega', 'u', 'e1', 'e2', 'v', 'y_d')}
    out.update({k: np.zeros(N + 1) for k in ('t', 'zeta')})
    for k in range(N + 1):
        i0 = k * m
        t_k = i0 * h
        y_d, yd_dot, yd_ddot = command_fn(c, t_k)
        g = geometric_step(J_model, k_R, k_Omega, u_max, X[0:3], X[3:6], y_d, yd_dot, yd_ddot)
        out['t'][k], out['Z'][k], out['Omega'][k], out['zeta'][k] = t_k, X[0:3], X[3:6], X[6]
        out['u'][k], out['e1'][k], out['e2'][k], out['v'][k], out['y_d'][k] = \
            g['u'], g['e1'], g['e2'], g['v'], y_d
        if k < N:
            for i in range(i0, i0 + m):
                X = rk4_step(c, i * h, X, g['u'], h)                             # ZOH over the sample
    return out


# ----------------------------------------------------------------------- self-test
def _smooth_command(t):
    """A smooth test trajectory yd(t) with its exact first and second derivatives."""
    a = np.array([0.4, -0.3, 0.7]); w = np.array([1.3, 0.7, 2.1]); p = np.array([0.2, 1.0, -0.5])
    b = np.array([0.1, 0.2, -0.3])
    yd = b + a * np.sin(w * t + p)
    return yd, a * w * np.cos(w * t + p), -a * w ** 2 * np.sin(w * t + p)


def _self_test():
    rng = np.random.default_rng(1)
    J = np.array([0.1, 0.2, 0.1])
    for _ in range(50):
        w = rng.normal(0, 1, 3)
        x = rng.normal(0, 1, 3)
        assert np.allclose(vee(hat(w)), w, rtol=0, atol=0)                        # vee(hat(w)) = w
        S = rng.normal(0, 1, (3, 3)); S = S - S.T
        assert np.array_equal(hat(vee(S)), S)                                    # hat(vee(S)) = S
        assert np.allclose(hat(w) @ x, np.cross(w, x), atol=1e-15)
        Z = rng.uniform([-3, -1.4, -3], [3, 1.4, 3])
        R = rot(Z)
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-14) and abs(np.linalg.det(R) - 1) < 1e-14
    # the body-rate convention: hat(W(Z) Z_dot) = R^T dR/dt along Z(t)
    for t in (0.0, 0.37, 1.9):
        Z, Z_dot, _ = _smooth_command(t)
        eps = 1e-6
        R_dot = (rot(_smooth_command(t + eps)[0]) - rot(_smooth_command(t - eps)[0])) / (2 * eps)
        assert np.allclose(vee(rot(Z).T @ R_dot), euler_rate_matrix(Z) @ Z_dot, atol=1e-8)
    # Omega_d_dot against a central difference of W(yd(t)) yd_dot(t)
    for t in (0.0, 0.5, 1.7, 3.1):
        yd, yd_dot, yd_ddot = _smooth_command(t)
        _, an = desired_rates(yd, yd_dot, yd_ddot)
        eps = 1e-5
        fp = desired_rates(*_smooth_command(t + eps))[0]
        fm = desired_rates(*_smooth_command(t - eps))[0]
        assert np.allclose(an, (fp - fm) / (2 * eps), rtol=1e-8, atol=1e-8)
    # zero errors on the desired trajectory
    k_R, k_Om = np.array([2.5, 5.0, 2.5]), np.array([1.0, 2.0, 1.0])
    for t in (0.0, 0.8, 2.2):
        yd, yd_dot, yd_ddot = _smooth_command(t)
        Om_d, Om_d_dot = desired_rates(yd, yd_dot, yd_ddot)
        g = geometric_step(J, k_R, k_Om, None, yd, Om_d, yd, yd_dot, yd_ddot)
        assert np.allclose(g['v'], 0.0, atol=1e-15) and np.allclose(g['e2'], 0.0, atol=1e-15)
        assert np.allclose(g['e1'], 0.0, atol=0)
        # on the trajectory M is the feed-forward J Omega_d_dot + Omega_d x J Omega_d
        assert np.allclose(g['u'], J * Om_d_dot + np.cross(Om_d, J * Om_d), atol=1e-14)
    # a pure rotation by a about body x: R = Rd Rx(a) -> e_R = [sin a, 0, 0]
    for a in (0.3, -1.1, 2.0, np.deg2rad(170.0)):
        yd = rng.uniform([-1, -0.8, -3], [1, 0.8, 3])
        Z = yd + np.array([a, 0.0, 0.0])                                          # Rx(phi) Rx(a) = Rx(phi + a)
        g = geometric_step(J, k_R, k_Om, None, Z, np.zeros(3), yd, np.zeros(3), np.zeros(3))
        assert np.allclose(g['v'], [np.sin(a), 0.0, 0.0], atol=1e-14)
        assert abs(attitude_error_angle(rot(Z), rot(yd)) - abs(a)) < 1e-7
    # the torque limit clips each axis with a positive limit, 0 leaves the axis free
    g = geometric_step(J, k_R, k_Om, [0.1, 0.0, 0.1], [1.0, 0.5, -1.0], np.zeros(3),
                       np.zeros(3), np.zeros(3), np.zeros(3))
    g0 = geometric_step(J, k_R, k_Om, None, [1.0, 0.5, -1.0], np.zeros(3),
                        np.zeros(3), np.zeros(3), np.zeros(3))
    assert np.array_equal(g['u'], [np.clip(g0['u'][0], -0.1, 0.1), g0['u'][1], np.clip(g0['u'][2], -0.1, 0.1)])
    return True


if __name__ == '__main__':
    print('self-test ok:', _self_test())

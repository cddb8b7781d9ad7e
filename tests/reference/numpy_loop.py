"""Independent plain-numpy reference of the closed-loop attitude simulation.

Transcribed from L. Chao et al., The Aeronautical Journal (2024), eqs. (1)-(27) and
Section 4, with the resolutions of docs/model.md, "Departures from the printed equations"
(cited as D1..D7), and the values of its table "Values the paper leaves open, fixed here"
(cited as V).  All quantities in SI.
Digital loop: plant by fixed-step RK4, controller sampled with zero-order hold and
its states advanced by one explicit Euler step per sample.
"""
import numpy as np


# ----------------------------------------------------------------------- kinematics
def rot_R(Z):
    """Omega = R(Z) Z_dot.                                                       # (1)-(2)"""
    sp, cp = np.sin(Z[0]), np.cos(Z[0])
    st, ct = np.sin(Z[1]), np.cos(Z[1])
    return np.array([[1.0, 0.0, -st],                                            # (2)
                     [0.0, cp, ct * sp],                                         # (2)
                     [0.0, -sp, ct * cp]])                                       # (2)


def rot_R_inv(Z):
    """Closed-form inverse of (2): Z_dot = R^-1 Omega.                           # (5)"""
    sp, cp = np.sin(Z[0]), np.cos(Z[0])
    st, ct = np.sin(Z[1]), np.cos(Z[1])
    return np.array([[1.0, sp * st / ct, cp * st / ct],                          # (2)^-1
                     [0.0, cp, -sp],                                             # (2)^-1
                     [0.0, sp / ct, cp / ct]])                                   # (2)^-1


def rot_R_partials(Z):
    """dR/dphi, dR/dtheta of (2); R does not depend on psi."""
    sp, cp = np.sin(Z[0]), np.cos(Z[0])
    st, ct = np.sin(Z[1]), np.cos(Z[1])
    dR_dphi = np.array([[0.0, 0.0, 0.0],
                        [0.0, -sp, ct * cp],
                        [0.0, -cp, -ct * sp]])                                   # d(2)/dphi
    dR_dth = np.array([[0.0, 0.0, -ct],
                       [0.0, 0.0, -st * sp],
                       [0.0, 0.0, -st * cp]])                                    # d(2)/dtheta
    return dR_dphi, dR_dth


def cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1],
                     a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


# ----------------------------------------------------------------------- plant
def disturbance(cfg, t):
    return cfg['dist_offset'] + cfg['dist_amp'] * np.sin(cfg['dist_freq'] * t + cfg['dist_phase'])  # (68)


def uncertainty(cfg, t, Z, Om, zeta):
    return -cfg['lambda_coef'] * Z * np.sin(cfg['lambda_freq'] * t) \
        + cfg['lambda_zeta'] * zeta * (Z + Om)                                   # (67)


def zeta_rate(cfg, t, Z, Om, zeta):
    return -cfg['zeta_decay'] * zeta + cfg['zeta_gain'] * (Z @ Z + Om @ Om) \
        + cfg['zeta_forcing_amp'] * np.sin(cfg['zeta_forcing_freq'] * t)         # (3),(5), V


def plant_rhs(cfg, t, X, u):
    Z, Om, zeta = X[0:3], X[3:6], X[6]
    J = cfg['J']
    tau = cfg['K_u'] * u + cfg['tau_f']                                          # (3)
    Om_dot = (tau + uncertainty(cfg, t, Z, Om, zeta) - disturbance(cfg, t)
              - cross(Om, J * Om)) / J                                           # (3)
    Z_dot = rot_R_inv(Z) @ Om                                                    # (3),(5)
    return np.concatenate([Z_dot, Om_dot, [zeta_rate(cfg, t, Z, Om, zeta)]])


def rk4_step(cfg, t, X, u, h):
    k1 = plant_rhs(cfg, t, X, u)
    k2 = plant_rhs(cfg, t + 0.5 * h, X + 0.5 * h * k1, u)
    k3 = plant_rhs(cfg, t + 0.5 * h, X + 0.5 * h * k2, u)
    k4 = plant_rhs(cfg, t + h, X + h * k3, u)
    return X + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


# ----------------------------------------------------------------------- reference
def command(cfg, t):
    n = int(np.sum(t > cfg['step_times']))                                       # (69), strict t > s
    return cfg['step_values'][n].copy(), np.zeros(3), np.zeros(3)                # V: y_d_dot = y_d_ddot = 0


# ----------------------------------------------------------------------- controller pieces
def tracking_error(Z, y_d):
    return Z - y_d                                                               # (11)


def virtual_control(cfg, Z, e0, e1, yd_dot):
    w = -cfg['k0'] * e0 - cfg['k1'] * e1 + yd_dot                                # (13)
    return w, rot_R(Z) @ w                                                       # (13)


def virtual_control_rate(cfg, Z, Om, w, e1, yd_dot, yd_ddot):
    Z_dot = rot_R_inv(Z) @ Om                                                    # (5)
    w_dot = -cfg['k0'] * e1 - cfg['k1'] * (Z_dot - yd_dot) + yd_ddot            # d/dt (13), e0_dot = e1, (12)
    dR_dphi, dR_dth = rot_R_partials(Z)
    return (dR_dphi * Z_dot[0] + dR_dth * Z_dot[1]) @ w + rot_R(Z) @ w_dot       # d/dt (13), V


def f_and_g(cfg, Om):
    J = cfg['J']
    return -cross(Om, J * Om) / J, 1.0 / J                                       # (4)


def rbf(cfg, Z, Om, e2, r):
    Z_N = np.concatenate([Z + Om, e2, [r]])                                      # (22), D3
    d2 = np.sum((Z_N[None, :] - cfg['mu'][:, None]) ** 2, axis=1)                # (23), scalar mu_j on all 7
    return np.exp(-d2 / cfg['sigma'] ** 2)                                       # (23)


def super_twisting_terms(cfg, e2):
    a, b = cfg['ups1'], cfg['ups2']
    n = np.sqrt(e2 @ e2)                                                         # D5, Euclidean norm
    s_half = e2 / np.sqrt(n) if n > 0.0 else np.zeros(3)                         # D5
    s_one = e2 / n if n > 0.0 else np.zeros(3)                                   # D5
    chi1 = a * s_half + b * e2                                                   # (25)
    chi2 = 0.5 * a ** 2 * s_one + 1.5 * a * b * s_half + b ** 2 * e2             # (25)
    return chi1, chi2


def th2_algebraic(cfg, th1):
    return cfg['kappa'] + 4.0 * cfg['eps1'] ** 2 + 2.0 * cfg['eps1'] * th1       # (26), D1


def th1_rate(cfg, th1, chi1, chi2):
    den = 1.0 + 4.0 * cfg['eps1'] ** 2
    return 2.0 * cfg['kappa'] / den * (chi1 @ chi2) - cfg['gamma_th1'] / den * th1   # (26)


def theta_rate(cfg, Theta, Phi, g, e2):
    return cfg['Gamma_Theta'] * (np.outer(Phi, g * e2) - cfg['lambda_Theta'] * Theta)  # (27), D6


def r_rate(cfg, r, Z, Om):
    return -cfg['gamma0'] * r + (Z @ Z + Om @ Om)                                # (16), rho = x^T x


def controller_step(cfg, ctrl, s, Z, Om, t):
    """Output at state s (sample k) and Euler-advanced state s_{k+1}."""
    y_d, yd_dot, yd_ddot = command(cfg, t)
    e1 = tracking_error(Z, y_d)                                                  # (11)
    w, x2c = virtual_control(cfg, Z, s['e0'], e1, yd_dot)                        # (13)
    e2 = Om - x2c                                                                # text before (13)
    x2c_dot = virtual_control_rate(cfg, Z, Om, w, e1, yd_dot, yd_ddot)
    f, g = f_and_g(cfg, Om)                                                      # (4)
    RmT_e1 = rot_R_inv(Z).T @ e1                                                 # D2
    J, dt = cfg['J'], cfg['controller_dt']
    new = {'e0': s['e0'] + dt * e1}                                              # (28): e0_dot = e1
    if ctrl == 'smc':
        v = cfg['eta'] * np.sign(e2)                                             # V SMC
        u = J * (x2c_dot - f - cfg['k2'] * e2 - RmT_e1 - v)                      # V SMC
        log = dict(v=v, th1_hat=0.0, th2_hat=0.0, r=0.0, Theta_hat=np.zeros_like(s['Theta']))
        new.update(th1=0.0, zint=s['zint'], Theta=s['Theta'], r=0.0)
        return u, e1, e2, y_d, log, new
    Phi = rbf(cfg, Z, Om, e2, s['r'])                                            # (22)-(23)
    chi1, chi2 = super_twisting_terms(cfg, e2)                                   # (25)
    th2 = th2_algebraic(cfg, s['th1'])                                           # (26), D1
    v = s['th1'] * chi1 + s['zint']                                              # (24)
    u = J * (-v - cfg['k2'] * e2 - RmT_e1 - f + x2c_dot)                         # (24), g^-1 = J
    if ctrl == 'rastc':
        u = u - s['Theta'].T @ Phi - 0.25 * g * e2                               # (24) CUC terms
        Theta_new = s['Theta'] + dt * theta_rate(cfg, s['Theta'], Phi, g, e2)    # (27)
    else:
        Theta_new = s['Theta']                                                   # V: no (27) without CUC
    new.update(th1=s['th1'] + dt * th1_rate(cfg, s['th1'], chi1, chi2),          # (26)
               zint=s['zint'] + dt * th2 * chi2,                                 # (24) integral term
               Theta=Theta_new,
               r=s['r'] + dt * r_rate(cfg, s['r'], Z, Om))                       # (16)
    log = dict(v=v, th1_hat=s['th1'], th2_hat=th2, r=s['r'], Theta_hat=s['Theta'].copy())
    return u, e1, e2, y_d, log, new


# ----------------------------------------------------------------------- loop
_VEC = ('J', 'Z0', 'Omega0', 'K_u', 'tau_f', 'dist_amp', 'dist_freq', 'dist_phase', 'dist_offset',
        'step_times', 'step_values', 'k0', 'k1', 'k2', 'mu', 'Theta0', 'eta')


def _prepare(cfg):
    c = {k: (np.asarray(v, dtype=float) if k in _VEC else float(v)) for k, v in cfg.items()
         if k in _VEC or np.isscalar(v)}
    c['step_times'] = np.atleast_1d(c['step_times'])
    c['step_values'] = np.atleast_2d(c['step_values'])
    return c


def simulate_reference(cfg, controller):
    if controller not in ('rastc', 'rastc_nocuc', 'smc'):
        raise ValueError(controller)
    c = _prepare(cfg)
    h = c['plant_dt']
    m = int(round(c['controller_dt'] / h))
    Np = int(round(c['duration'] / h))
    N = Np // m
    nh = c['mu'].shape[0]
    X = np.concatenate([c['Z0'], c['Omega0'], [c['zeta0']]])
    s = dict(e0=np.zeros(3), th1=c['th1_0'], zint=np.zeros(3), Theta=c['Theta0'].reshape(nh, 3).copy(),
             r=c['r0'])
    out = {k: np.zeros((N + 1, 3)) for k in ('Z', 'Omega', 'u', 'e1', 'e2', 'v', 'y_d')}
    out.update({k: np.zeros(N + 1) for k in ('t', 'zeta', 'th1_hat', 'th2_hat', 'r')})
    out['Theta_hat'] = np.zeros((N + 1, nh, 3))
    for k in range(N + 1):
        i0 = k * m
        t_k = i0 * h
        u, e1, e2, y_d, log, s_next = controller_step(c, controller, s, X[0:3], X[3:6], t_k)
        out['t'][k], out['Z'][k], out['Omega'][k], out['zeta'][k] = t_k, X[0:3], X[3:6], X[6]
        out['u'][k], out['e1'][k], out['e2'][k], out['y_d'][k] = u, e1, e2, y_d
        for key, val in log.items():
            out[key][k] = val
        if k < N:
            for i in range(i0, i0 + m):
                X = rk4_step(c, i * h, X, u, h)                                  # ZOH over the sample
        s = s_next
    return out


def paper_cfg():
    d = np.deg2rad
    return {
        'duration': 20.0, 'plant_dt': 1e-3, 'controller_dt': 1e-3,
        'J': [0.1, 0.2, 0.1],                                                    # (66)
        'Z0': list(d([-2.0, 2.0, 0.0])), 'Omega0': [0.0, 0.0, 0.0], 'zeta0': 0.0,   # Sec. 4, V
        'K_u': [0.9, 0.9, 0.9], 'tau_f': [0.15, 0.15, 0.15],                     # Sec. 4
        'dist_amp': [0.5, 0.5, 0.5], 'dist_freq': [0.5, 0.5, 0.5],
        'dist_phase': [0.0, np.pi / 2, 0.0], 'dist_offset': [0.0, 0.0, 0.0],     # (68)
        'lambda_coef': 2.0, 'lambda_freq': 1.0, 'lambda_zeta': 1.0,              # (67)
        'zeta_decay': 1.0, 'zeta_gain': 1.0, 'zeta_forcing_amp': 0.5, 'zeta_forcing_freq': 1.0,  # V
        'step_times': [10.0],
        'step_values': [list(d([3.0, 0.0, -2.0])), list(d([-3.0, 3.0, 4.0]))],   # (69)
        'k0': [10.0, 10.0, 5.0], 'k1': [20.0, 20.0, 10.0], 'k2': [10.0, 10.0, 5.0],   # (70)
        'ups1': 2.0, 'ups2': 1.0, 'kappa': 1.0, 'eps1': 0.2, 'gamma_th1': 10.0, 'th1_0': 0.0,
        'Gamma_Theta': 20.0, 'lambda_Theta': 0.01, 'sigma': 1.0,
        'mu': [-5.0, -4.0, -3.0, -2.0, -1.0, 1.0, 2.0, 3.0, 4.0, 5.0],
        'Theta0': np.zeros((10, 3)).tolist(),
        'gamma0': 0.5, 'r0': 1.0,                                                # V
        'eta': [10.0, 10.0, 10.0],                                               # V SMC
    }


def _self_test():
    rng = np.random.default_rng(0)
    for _ in range(100):
        Z = rng.uniform(-1.2, 1.2, 3)
        assert np.allclose(rot_R_inv(Z), np.linalg.inv(rot_R(Z)), rtol=1e-12, atol=1e-12)
        dphi, dth = rot_R_partials(Z)
        eps = 1e-6
        for j, dR in ((0, dphi), (1, dth)):
            dz = np.zeros(3); dz[j] = eps
            assert np.allclose((rot_R(Z + dz) - rot_R(Z - dz)) / (2 * eps), dR, atol=1e-8)
        dz = np.array([0.0, 0.0, 1e-3])
        assert np.array_equal(rot_R(Z), rot_R(Z + dz))                           # no psi dependence
    c = _prepare(paper_cfg())                                                    # x2c_dot vs finite difference
    Z, Om, e0, y_d = rng.normal(0, 0.3, 3), rng.normal(0, 0.5, 3), rng.normal(0, 0.1, 3), np.zeros(3)
    x2c_of = lambda Z, e0: virtual_control(c, Z, e0, Z - y_d, np.zeros(3))[1]
    w, _ = virtual_control(c, Z, e0, Z - y_d, np.zeros(3))
    an = virtual_control_rate(c, Z, Om, w, Z - y_d, np.zeros(3), np.zeros(3))
    dt = 1e-6
    Zd, e0d = rot_R_inv(Z) @ Om, Z - y_d
    num = (x2c_of(Z + dt * Zd, e0 + dt * e0d) - x2c_of(Z - dt * Zd, e0 - dt * e0d)) / (2 * dt)
    assert np.allclose(an, num, rtol=1e-6, atol=1e-6)
    chi1, chi2 = super_twisting_terms({'ups1': 2.0, 'ups2': 1.0}, np.zeros(3))
    assert not chi1.any() and not chi2.any()
    return True


if __name__ == '__main__':
    print('self-test ok:', _self_test())

"""Independent plain-numpy reference of the rotor-level tilt tri-rotor vehicle.

The rotational part is the paper's (2), (3), (5), (67), (68), as in numpy_loop.py, with the
body torque produced by three rotors (thrust, reaction torque, tilt servos, motor lag, faults).
The labels (E1)..(E16) below are cited on the lines that implement them.  SI units throughout.

State x (20) = [p (3) NED position, v (3) NED velocity, Z = [phi, theta, psi] (3) ZYX Euler
angles, Omega = [p, q, r] (3) body rates, zeta (1) unmodeled-dynamics state,
w (3) rotor speeds, alpha (3) tilt angles, soc (1) the battery's state of charge (constant
without a battery)].  A 19-entry initial state (no soc) starts at soc0.

(E1)  p_dot = v
(E2)  v_dot = g e3 + (1/m) R_nb(Z) F,  e3 = (0, 0, 1),  R_nb = Rz(psi) Ry(theta) Rx(phi) (body FRD -> NED)
(E3)  Z_dot = R(Z)^-1 Omega, R(Z) of (2): Omega = R(Z) Z_dot                              (2), (5)
(E4)  J Omega_dot = M + Lambda - Omega x (J Omega) - d_tau,  J = diag(J1, J2, J3)          (3)
(E5)  Lambda = -c_L Z sin(w_L t) + c_z zeta (Z + Omega)                                    (67)
      d_tau_i = offset_i + amp_i sin(freq_i t + phase_i)                                    (68)
      zeta_dot = -a zeta + b (Z.Z + Omega.Omega) + zeta_forcing_amp sin(zeta_forcing_freq t)
(E6)  a_i(alpha_i) = cos(alpha_i) a0_i + sin(alpha_i) (h_i x a0_i)     (h_i = 0: no servo)
(E7)  T_i = eta_i k_f w_i |w_i|                                        (eta_i = 1 healthy)
(E8)  F = sum_i T_i a_i,  M = sum_i [T_i (r_i x a_i) - s_i eta_i k_m w_i |w_i| a_i]
(E9)  w_i_dot = (wc_i - w_i) / tau,  tau = tau_up if wc_i > w_i else tau_down,
      wc_i = command clipped to [w_min, w_max]
(E10) alpha_i_dot = clip((ac_i - alpha_i) / tau_s, -rate_i, rate_i),
      ac_i = command clipped to [tilt_min_i, tilt_max_i];  a rotor without hinge: alpha_i = 0
(E11) faults from an onset: rotor (eta_i replaced); servo stuck (alpha_i_dot = 0, at its angle
      at onset, or at a given angle, to which alpha_i jumps at onset); servo bias (the servo
      tracks clip(ac_i + bias_i) to the limits); servo rate (rate_i replaced)
(E12) faults are piecewise constant: a change applies from the first plant step whose start
      time t_i = i h is >= its onset, and is held over that RK4 step
(E13) ideal actuators: at each controller sample w = wc and alpha = ac exactly (no lag, no
      clipping, w may be negative; faults of (E11) still act: eta scales thrust, a stuck servo
      is not moved, a biased one is set to ac + bias); w_dot = alpha_dot = 0 in the integration
(E14) digital loop: commands (wc, ac) = commands(t_k, x_k) at t_k = k substeps h, held over
      `substeps` classic RK4 steps of h
(E15) allocation: v = pinv(B) [T; M], B the linear map from the virtual inputs
      v_i = (T_i cos alpha_i, T_i sin alpha_i) (tilting rotor) or v_i = T_i (fixed rotor)
      to [T = -F_z; M]; T_i = hypot, alpha_i = atan2, w_i = sign(T_i) sqrt(|T_i| / k_f)
(E16) hover trim: the direction of v from (E15) for [m g, 0, 0, 0]; scaled so that |F| = m g
      and the attitude (phi, theta, psi = 0) turned so that R_nb F = -m g e3.  Where F has no
      horizontal part this is (E15) for [m g, 0, 0, 0] itself; in general it is (E15) for
      [m g cos(phi) cos(theta), 0, 0, 0].

The world terms (tt_vehicle.h, tt_wind.h), each absent unless its switch is on ('drag',
'rotor_inertia'):
(E17) air-relative velocity in body axes u = R_nb(Z)' (v - w_air), w_air the wind of (E22) at
      the start of the plant step, held over it; at hub i: u_i = u + Omega x r_i
(E18) rotor (H-force) drag, at the hub, in the rotor plane: D_i = -k_h |w_i| (u_i - (u_i . a_i) a_i);
      F += sum D_i,  M += sum r_i x D_i
(E19) body drag at the CG, per body axis: D_b = -rho/2 C_dA (.) u |u|;  F += D_b
(E20) rotor angular momentum h = J_r sum s_i w_i a_i, with a_i_dot = alpha_i_dot (cos(alpha_i)
      (h_i x a0_i) - sin(alpha_i) a0_i):  M -= J_r sum s_i (w_i_dot a_i + w_i a_i_dot) + Omega x h
      (w_i_dot, alpha_i_dot those of (E9), (E10), (E13) at the same stage)
(E21) accelerometer: the specific force f = (F + D) / m in body axes: rotors and drag (E18),
      (E19), not gravity
(E22) wind w_air(t_k) = mean + T_nh [u_k, v_k, w_k] + sum_j g_j(t_k), t_k = k h the start of plant
      step k; T_nh's columns: u along the mean wind's horizontal direction (north without one),
      v horizontal to its right, w down
(E23) Dryden low-altitude scales (h_ft the altitude in feet): L_w = h, L_u = L_v = h_ft /
      (0.177 + 0.000823 h_ft)^1.2 ft; sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w /
      (0.177 + 0.000823 h_ft)^0.4; tau = L / V
(E24) shaping filters as state-space realisations driven by unit white noise n, x' = A x + B n,
      y = c C x: u: A = [-a], B = [1], C = [1]; v and w: A = [-a 1; 0 -a], B = [0; 1],
      C = [(1 - sqrt(3)) a^2, sqrt(3) a] (so that C (s - A)^-1 B = (1 + sqrt(3) tau s) / (1 + tau s)^2
      up to a gain), a = 1 / tau; c = sigma / sqrt(C P C'), P the stationary covariance,
      A P + P A' + B B' = 0
(E25) exact discretisation at h (Van Loan): expm([[-A, B B'], [0, A']] h) = [[., G], [0, Phi']],
      Phi = e^{A h}, Q_h = Phi G;  x_{k+1} = Phi x_k + chol(Q_h) n_{k+1},  x_0 = chol(P) n_0
(E26) the normals n_k: the counter-based ones of the wind's seed, stream 0 for u, 1 and 2 for v,
      3 and 4 for w, counter k (supplied by the caller: cfg['wind']['normal'](seed, stream, k))
(E27) gust j: g_j(t) = peak_j (1 - cos(2 pi (t - start_j) / duration_j)) / 2 on
      [start_j, start_j + duration_j], else 0

The battery and the ground (tt_vehicle.h, 'battery' and 'ground' switches; absent when off):
(E28) open-circuit voltage E = cells E_cell(soc), E_cell linear between the 21 points of OCV_CELL
      at soc = 0, 0.05, ..., 1, soc clipped to [0, 1]
(E29) motor power P = sum_i eta_i k_m |w_i|^3 / eta_m (shaft power over efficiency);
      E' = E - R i_aux;  V = (E' + sqrt(E'^2 - 4 R P)) / 2, or E' / 2 where E'^2 <= 4 R P;
      I = P / V + i_aux;  each motor's current P_i / V
(E30) soc_dot = -I / (3600 capacity), I of (E29) at the stage's state (every RK4 stage)
(E31) top speed: the speed command is clipped to [w_min, min(w_max, KV pi/30 V)], KV in rpm/V,
      V of (E29) at the state the plant step starts from (eta of that step), held over the step
(E32) ground: the plane lies ground_height below the start (NED down p_z(0) + ground_height);
      the first plant step whose end state has p_z at or below it ends the run at that state,
      at t = (i + 1) h: 'landed' where |v| <= land_speed and acos(cos(phi) cos(theta)) <= land_tilt,
      else 'crashed'
"""
import numpy as np
import scipy.linalg

from . import numpy_loop

G0 = 9.80665
E3 = np.array([0.0, 0.0, 1.0])

# state layout
P, V, ZE, OM, ZETA, W, ALPHA, SOC = (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), 12,
                                     slice(13, 16), slice(16, 19), 19)
NX = 20

# (E28) a LiPo cell's open-circuit voltage [V] at soc = 0, 0.05, ..., 1 (docs/vehicle.md)
OCV_CELL = np.array([3.27, 3.61, 3.69, 3.71, 3.73, 3.75, 3.77, 3.79, 3.80, 3.82, 3.84, 3.85, 3.87, 3.91,
                     3.95, 3.98, 4.02, 4.08, 4.11, 4.15, 4.20])
OCV_SOC = np.linspace(0.0, 1.0, 21)


# ----------------------------------------------------------------------- kinematics
def cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1],
                     a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def rot_nb(Z):
    """Body (FRD) to NED: R_nb = Rz(psi) Ry(theta) Rx(phi).                      # (E2)"""
    cf, sf = np.cos(Z[0]), np.sin(Z[0])
    ct, st = np.cos(Z[1]), np.sin(Z[1])
    cp, sp = np.cos(Z[2]), np.sin(Z[2])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]])             # (E2)
    Ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])             # (E2)
    Rz = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])             # (E2)
    return Rz @ Ry @ Rx                                                          # (E2)


# the paper's kinematics (2) and its inverse: the same transcription as the attitude plant's
rot_R, rot_R_inv = numpy_loop.rot_R, numpy_loop.rot_R_inv


# ----------------------------------------------------------------------- airframes
def airframe(name):
    """The three airframes: shared mass, inertia, rotors; they differ in their hinges."""
    d = np.deg2rad
    r = np.array([[0.25, -0.433, 0.0], [0.25, 0.433, 0.0], [-0.5, 0.0, 0.0]])  # rotor positions, body FRD
    hinge = np.zeros((3, 3))
    tilt_min, tilt_max = np.zeros(3), np.zeros(3)
    if name == 'tricopter_tail':
        hinge[2] = [1.0, 0.0, 0.0]                                               # tail tilts about body x
        tilt_min[2], tilt_max[2] = d(-45.0), d(45.0)
    elif name == 'tilt_front':
        hinge[0] = hinge[1] = [0.0, -1.0, 0.0]                                   # front two tilt forward
        tilt_min[:2], tilt_max[:2] = d(-10.0), d(90.0)
    elif name == 'tilt_all':
        hinge = r / np.linalg.norm(r, axis=1)[:, None]                           # each about its arm
        tilt_min[:], tilt_max[:] = d(-45.0), d(45.0)
    else:
        raise ValueError(name)
    k_f = 2.0e-5
    return {
        'name': name,
        'mass': 2.5, 'J': np.array([0.1, 0.2, 0.1]),
        'k_f': k_f, 'k_m': 0.06 * k_f,
        'w_min': 100.0, 'w_max': 1000.0, 'tau_up': 0.0125, 'tau_down': 0.025,
        'tau_s': 0.02,
        'rotor_pos': r,
        'rotor_axis0': np.tile([0.0, 0.0, -1.0], (3, 1)),                        # a0_i, thrust up
        'hinge': hinge,
        'spin': np.array([1.0, -1.0, 1.0]),
        'tilt_min': tilt_min, 'tilt_max': tilt_max,
        'tilt_rate': np.full(3, d(300.0)),
    }


# the paper's uncertainty and disturbance values, (67), (68) and numpy_loop.paper_cfg
PAPER_UNCERTAINTY = {
    'dist_amp': [0.5, 0.5, 0.5], 'dist_freq': [0.5, 0.5, 0.5],
    'dist_phase': [0.0, np.pi / 2, 0.0], 'dist_offset': [0.0, 0.0, 0.0],         # (68)
    'lambda_coef': 2.0, 'lambda_freq': 1.0, 'lambda_zeta': 1.0,                  # (67)
    'zeta_decay': 1.0, 'zeta_gain': 1.0, 'zeta_forcing_amp': 0.5, 'zeta_forcing_freq': 1.0,
}


def vehicle_cfg(name, **overrides):
    """Airframe plus simulation settings; uncertainty and disturbance off unless overridden."""
    c = airframe(name)
    c.update({
        'g': G0,                                                                 # set 0.0 to switch gravity off
        'dist_amp': np.zeros(3), 'dist_freq': np.zeros(3), 'dist_phase': np.zeros(3),
        'dist_offset': np.zeros(3),
        'lambda_coef': 0.0, 'lambda_freq': 0.0, 'lambda_zeta': 0.0,
        'zeta_decay': 0.0, 'zeta_gain': 0.0, 'zeta_forcing_amp': 0.0, 'zeta_forcing_freq': 0.0,
        'plant_dt': 1e-3, 'substeps': 1, 'duration': 1.0,
        'x0': np.zeros(NX - 1),                                                  # soc: soc0
        'ideal_actuators': False,
        'faults': [],
        'drag': False, 'rotor_inertia': False,                                   # (E17)-(E20) off
        'rho': 1.225, 'k_h': 0.0, 'cda': np.zeros(3), 'J_r': 0.0,
        'wind': None,                                                            # (E22): still air
        'battery': False, 'cells': 6, 'capacity': 10.0, 'resistance': 0.025,   # (E28)-(E31) off
        'soc0': 1.0, 'i_aux': 0.5, 'kv': 600.0, 'eta_m': 0.8,
        'ground': False, 'ground_height': 10.0, 'land_speed': 1.0,              # (E32) off
        'land_tilt': np.deg2rad(10.0),
    })
    c.update(overrides)
    return c


_VEC = ('J', 'rotor_pos', 'rotor_axis0', 'hinge', 'spin', 'tilt_min', 'tilt_max', 'tilt_rate',
        'dist_amp', 'dist_freq', 'dist_phase', 'dist_offset', 'x0', 'cda')


def _prepare(cfg):
    c = dict(cfg)
    for k in _VEC:
        c[k] = np.array(c[k], dtype=float)
    c['has_servo'] = np.linalg.norm(c['hinge'], axis=1) > 0.0                    # (E6), (E10)
    c['tilt_dir'] = np.array([cross(c['hinge'][i], c['rotor_axis0'][i]) for i in range(3)])   # h_i x a0_i
    for f in c['faults']:
        if f['type'].startswith('servo') and not c['has_servo'][f['rotor']]:
            raise ValueError(f"servo fault on rotor {f['rotor']}, which has no servo")
    return c


# ----------------------------------------------------------------------- rotors
def thrust_axes(c, alpha):
    """Row i: a_i(alpha_i).                                                      # (E6)"""
    return np.cos(alpha)[:, None] * c['rotor_axis0'] + np.sin(alpha)[:, None] * c['tilt_dir']   # (E6)


def rotor_wrench(c, w, alpha, eta):
    """Body force F and moment M of the three rotors.                            # (E7), (E8)"""
    a = thrust_axes(c, alpha)                                                    # (E6)
    T = eta * c['k_f'] * w * np.abs(w)                                           # (E7)
    Q = c['spin'] * eta * c['k_m'] * w * np.abs(w)                               # (E8) reaction torque s_i eta_i k_m w|w|
    F = np.zeros(3)
    M = np.zeros(3)
    for i in range(3):
        F = F + T[i] * a[i]                                                      # (E8)
        M = M + T[i] * cross(c['rotor_pos'][i], a[i]) - Q[i] * a[i]              # (E8)
    return F, M


# ----------------------------------------------------------------------- uncertainty
def disturbance(c, t):
    return c['dist_offset'] + c['dist_amp'] * np.sin(c['dist_freq'] * t + c['dist_phase'])   # (E5), (68)


def uncertainty(c, t, Z, Om, zeta):
    return -c['lambda_coef'] * Z * np.sin(c['lambda_freq'] * t) \
        + c['lambda_zeta'] * zeta * (Z + Om)                                     # (E5), (67)


def zeta_rate(c, t, Z, Om, zeta):
    return -c['zeta_decay'] * zeta + c['zeta_gain'] * (Z @ Z + Om @ Om) \
        + c['zeta_forcing_amp'] * np.sin(c['zeta_forcing_freq'] * t)             # (E5)


# ----------------------------------------------------------------------- the air and the rotors' inertia
def air_velocity(c, x, wind):
    """u = R_nb' (v - w_air), body axes.                                         # (E17)"""
    return rot_nb(x[ZE]).T @ (x[V] - wind)                                       # (E17)


def drag_wrench(c, x, wind):
    """Rotor and body drag: force (body) and moment about the CG.                # (E17)-(E19)"""
    u = air_velocity(c, x, wind)                                                 # (E17)
    a = thrust_axes(c, x[ALPHA])                                                 # (E6)
    F, M = np.zeros(3), np.zeros(3)
    for i in range(3):
        ui = u + cross(x[OM], c['rotor_pos'][i])                                 # (E17) hub i
        D = -c['k_h'] * abs(x[W][i]) * (ui - (ui @ a[i]) * a[i])                 # (E18)
        F = F + D                                                                # (E18)
        M = M + cross(c['rotor_pos'][i], D)                                      # (E18)
    F = F - 0.5 * c['rho'] * c['cda'] * u * np.sqrt(u @ u)                       # (E19)
    return F, M


def rotor_momentum(c, w, alpha):
    """h = J_r sum s_i w_i a_i, body axes.                                       # (E20)"""
    return c['J_r'] * (c['spin'] * w) @ thrust_axes(c, alpha)                    # (E20)


def rotor_inertia_moment(c, x, w_dot, alpha_dot):
    """-(J_r sum s_i (w_i_dot a_i + w_i a_i_dot) + Omega x h).                   # (E20)"""
    w, alpha = x[W], x[ALPHA]
    a = thrust_axes(c, alpha)                                                    # (E6)
    a_dot = alpha_dot[:, None] * (np.cos(alpha)[:, None] * c['tilt_dir']
                                  - np.sin(alpha)[:, None] * c['rotor_axis0'])   # (E20) d a_i / dt
    h_dot = c['J_r'] * ((c['spin'] * w_dot) @ a + (c['spin'] * w) @ a_dot)       # (E20) in body axes
    return -(h_dot + cross(x[OM], rotor_momentum(c, w, alpha)))                  # (E20)


def specific_force(cfg, x, wind=np.zeros(3), eta=np.ones(3)):
    """What the accelerometer reads, body axes [m/s^2].                          # (E21)"""
    c = _prepare(cfg)
    F, _ = rotor_wrench(c, x[W], x[ALPHA], eta)                                  # (E8)
    if c['drag']:
        F = F + drag_wrench(c, x, np.asarray(wind, dtype=float))[0]              # (E18), (E19)
    return F / c['mass']                                                         # (E21)


# ----------------------------------------------------------------------- battery
def open_circuit_voltage(c, soc):
    """E = cells E_cell(soc) [V].                                                # (E28)"""
    return c['cells'] * np.interp(min(max(soc, 0.0), 1.0), OCV_SOC, OCV_CELL)   # (E28)


def pack(c, x, eta):
    """Pack voltage V [V], current I [A] and each motor's current (3,) [A] at state x.  # (E29)"""
    Pm = eta * c['k_m'] * np.abs(x[W]) ** 3 / c['eta_m']                         # (E29) per motor
    P_tot = np.sum(Pm)
    E1 = open_circuit_voltage(c, x[SOC]) - c['resistance'] * c['i_aux']          # (E29) E'
    disc = E1 * E1 - 4.0 * c['resistance'] * P_tot
    V_pack = 0.5 * (E1 + np.sqrt(disc)) if disc > 0.0 else 0.5 * E1              # (E29)
    return V_pack, P_tot / V_pack + c['i_aux'], Pm / V_pack                      # (E29)


def soc_rate(c, x, eta):
    return -pack(c, x, eta)[1] / (3600.0 * c['capacity'])                        # (E30)


def top_speed(c, x, eta):
    """The highest speed a motor reaches from state x: w_max, or KV V below it.  # (E31)"""
    if not c['battery']:
        return c['w_max']
    return min(c['w_max'], c['kv'] * np.pi / 30.0 * pack(c, x, eta)[0])          # (E31) rpm/V -> rad/s/V


def ground_status(c, x):
    """'landed' or 'crashed' for an end state at or below the plane, else None.  # (E32)"""
    if not c['ground'] or x[P][2] < c['ground_down']:
        return None
    tilt = np.arccos(np.clip(np.cos(x[ZE][0]) * np.cos(x[ZE][1]), -1.0, 1.0))   # (E32)
    slow = np.sqrt(x[V] @ x[V]) <= c['land_speed']                               # (E32)
    return 'landed' if slow and tilt <= c['land_tilt'] else 'crashed'            # (E32)


# ----------------------------------------------------------------------- wind
FT = 0.3048                                                                      # [m]


def dryden_scales(altitude, w20):
    """Scale lengths L_u, L_v, L_w [m] and intensities sigma_u, sigma_v, sigma_w [m/s].  # (E23)"""
    h_ft = altitude / FT
    d = 0.177 + 0.000823 * h_ft                                                  # (E23)
    L_uv = h_ft / d**1.2 * FT                                                    # (E23)
    s_w = 0.1 * w20                                                              # (E23)
    s_uv = s_w / d**0.4                                                          # (E23)
    return np.array([L_uv, L_uv, altitude]), np.array([s_uv, s_uv, s_w])


def dryden_realisation(order, tau, sigma):
    """(A, B, C) of (E24), C scaled for the stationary standard deviation sigma, and P."""
    a = 1.0 / tau
    if order == 1:
        A, B, Cm = np.array([[-a]]), np.array([[1.0]]), np.array([1.0])         # (E24) u
    else:
        A = np.array([[-a, 1.0], [0.0, -a]])                                     # (E24) v, w
        B = np.array([[0.0], [1.0]])
        Cm = np.array([(1.0 - np.sqrt(3.0)) * a * a, np.sqrt(3.0) * a])          # (E24)
    P = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)                      # (E24) A P + P A' + B B' = 0
    return A, B, Cm * (sigma / np.sqrt(Cm @ P @ Cm)), P                          # (E24)


def van_loan(A, B, h):
    """Phi = e^{A h} and Q_h = int_0^h e^{A s} B B' e^{A' s} ds.                 # (E25)"""
    n = A.shape[0]
    Mx = np.zeros((2 * n, 2 * n))
    Mx[:n, :n], Mx[:n, n:], Mx[n:, n:] = -A, B @ B.T, A.T                        # (E25)
    E = scipy.linalg.expm(Mx * h)                                                # (E25)
    Phi = E[n:, n:].T                                                            # (E25)
    return Phi, Phi @ E[:n, n:]                                                  # (E25)


def wind_directions(mean):
    """Columns of T_nh: u, v, w in NED.                                          # (E22)"""
    n = np.hypot(mean[0], mean[1])
    cu, su = (mean[0] / n, mean[1] / n) if n > 0 else (1.0, 0.0)                 # (E22) north without one
    return np.array([[cu, -su, 0.0], [su, cu, 0.0], [0.0, 0.0, 1.0]])           # (E22)


def gust(g, t):
    """The 1-cosine gust g (dict start, duration, peak) at t.                    # (E27)"""
    r = (t - g['start']) / g['duration']
    if 0.0 <= r <= 1.0:
        return np.asarray(g['peak'], dtype=float) * 0.5 * (1.0 - np.cos(2.0 * np.pi * r))   # (E27)
    return np.zeros(3)


def wind_series(wind, h, n):
    """w_air(t_k) for k = 0..n-1 at plant step h (NED, (n, 3)).                  # (E22)-(E27)

    wind: 'mean' (3,), 'w20', 'altitude', 'speed', 'seed', 'gusts' [dicts start, duration,
    peak], 'normal' (callable(seed, stream, k) -> the normal of (E26)).
    """
    mean = np.asarray(wind['mean'], dtype=float)
    out = np.tile(mean, (n, 1))
    if wind['w20'] > 0:
        L, sigma = dryden_scales(wind['altitude'], wind['w20'])                  # (E23)
        Tnh = wind_directions(mean)
        normal, seed = wind['normal'], wind['seed']
        for q, (order, streams) in enumerate([(1, [0]), (2, [1, 2]), (2, [3, 4])]):   # (E26) u; v; w
            A, B, Cm, P = dryden_realisation(order, L[q] / wind['speed'], sigma[q])
            Phi, Q = van_loan(A, B, h)                                           # (E25)
            LQ, LP = np.linalg.cholesky(Q), np.linalg.cholesky(P)                # lower factors
            x = LP @ np.array([normal(seed, st, 0) for st in streams])           # (E25) stationary start
            y = np.zeros(n)
            for k in range(n):
                y[k] = Cm @ x                                                    # (E24)
                x = Phi @ x + LQ @ np.array([normal(seed, st, k + 1) for st in streams])   # (E25), (E26)
            out += y[:, None] * Tnh[:, q]                                        # (E22)
    for g in wind.get('gusts', ()):
        out += np.array([gust(g, k * h) for k in range(n)])                      # (E27) at t_k = k h
    return out


# ----------------------------------------------------------------------- faults
def fault_state(c, t):
    """Fault values in force over a plant step starting at t.                    # (E11), (E12)"""
    fs = {'eta': np.ones(3), 'stuck': np.zeros(3, dtype=bool), 'bias': np.zeros(3),
          'rate': c['tilt_rate'].copy()}
    for f in sorted(c['faults'], key=lambda f: f['onset']):                      # later onset overrides
        if t >= f['onset']:                                                      # (E12)
            i = f['rotor']
            if f['type'] == 'rotor':
                fs['eta'][i] = f['eta']                                          # (E11) effectiveness
            elif f['type'] == 'servo_stuck':
                fs['stuck'][i] = True                                            # (E11) stuck
            elif f['type'] == 'servo_bias':
                fs['bias'][i] = f['bias']                                        # (E11) bias
            elif f['type'] == 'servo_rate':
                fs['rate'][i] = f['rate']                                        # (E11) reduced rate
            else:
                raise ValueError(f['type'])
    return fs


def _stuck_jumps(c, t, x, done):
    """A servo stuck at a given angle jumps to it at the first step at or after onset.  # (E11)"""
    for n, f in enumerate(c['faults']):
        if f['type'] == 'servo_stuck' and f.get('angle') is not None and n not in done and t >= f['onset']:
            x[ALPHA][f['rotor']] = f['angle']                                    # (E11), (E12)
            done.add(n)
    return x


def held_inputs(c, wc, ac, fs, wind=np.zeros(3), top=None):
    """What the plant sees over one RK4 step (the wind of (E22) and the top speed of (E31) held).  # (E9)-(E11)"""
    top = c['w_max'] if top is None else top
    wc_cl = np.clip(wc, c['w_min'], min(c['w_max'], top))                       # (E9), (E31)
    ac_cl = np.clip(ac, c['tilt_min'], c['tilt_max'])                            # (E10)
    target = np.clip(ac_cl + fs['bias'], c['tilt_min'], c['tilt_max'])          # (E11) bias
    moving = c['has_servo'] & ~fs['stuck']                                       # (E10), (E11) stuck
    return {'wc': wc_cl, 'target': target, 'rate': fs['rate'], 'eta': fs['eta'], 'moving': moving,
            'wind': np.asarray(wind, dtype=float)}


# ----------------------------------------------------------------------- plant
def vehicle_rhs(c, t, x, u):
    """x_dot for the held inputs u of held_inputs()."""
    v, Z, Om, zeta, w, alpha = x[V], x[ZE], x[OM], x[ZETA], x[W], x[ALPHA]
    J = c['J']
    F, M = rotor_wrench(c, w, alpha, u['eta'])                                   # (E6)-(E8)
    if c['ideal_actuators']:
        w_dot = np.zeros(3)                                                      # (E13)
        alpha_dot = np.zeros(3)                                                  # (E13)
    else:
        tau = np.where(u['wc'] > w, c['tau_up'], c['tau_down'])                  # (E9)
        w_dot = (u['wc'] - w) / tau                                              # (E9)
        alpha_dot = np.where(u['moving'],
                             np.clip((u['target'] - alpha) / c['tau_s'], -u['rate'], u['rate']),
                             0.0)                                                # (E10), (E11)
    if c['drag']:
        Fd, Md = drag_wrench(c, x, u['wind'])                                    # (E17)-(E19)
        F, M = F + Fd, M + Md
    if c['rotor_inertia']:
        M = M + rotor_inertia_moment(c, x, w_dot, alpha_dot)                     # (E20)
    p_dot = v                                                                    # (E1)
    v_dot = c['g'] * E3 + rot_nb(Z) @ F / c['mass']                              # (E2)
    Z_dot = rot_R_inv(Z) @ Om                                                    # (E3), (5)
    Om_dot = (M + uncertainty(c, t, Z, Om, zeta) - cross(Om, J * Om)
              - disturbance(c, t)) / J                                           # (E4), (3)
    zeta_dot = zeta_rate(c, t, Z, Om, zeta)                                      # (E5)
    soc_dot = soc_rate(c, x, u['eta']) if c['battery'] else 0.0                  # (E30)
    return np.concatenate([p_dot, v_dot, Z_dot, Om_dot, [zeta_dot], w_dot, alpha_dot, [soc_dot]])


def rk4_step(c, t, x, u, h):
    k1 = vehicle_rhs(c, t, x, u)
    k2 = vehicle_rhs(c, t + 0.5 * h, x + 0.5 * h * k1, u)
    k3 = vehicle_rhs(c, t + 0.5 * h, x + 0.5 * h * k2, u)
    k4 = vehicle_rhs(c, t + h, x + h * k3, u)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)                       # (E14)


def simulate_vehicle(cfg, commands):
    """Digital loop of (E14).  commands(t, x) -> (wc (3,), ac (3,)).

    Returns the samples k = 0..N at t_k = k substeps plant_dt: 't', 'x' (the state the
    commands were computed from), 'wc', 'ac' (the commands as returned), 'eta' (in force
    over the step starting at t_k), 'wind' (w_air(t_k) of (E22); 0 without drag), with a
    battery 'voltage', 'current', 'motor_current' (E29) and 'top' (E31) at x_k, and
    'status' ('completed', or of (E32) where the ground ended the run: the samples then stop
    at the last one before the contact step), 't_stop', 'x_stop' (the contact state).
    """
    c = _prepare(cfg)
    h = c['plant_dt']
    m = int(c['substeps'])
    N = int(round(c['duration'] / h)) // m
    x = _full_state(c, c['x0'])
    x[ALPHA] = np.where(c['has_servo'], x[ALPHA], 0.0)                           # (E10) no hinge: alpha = 0
    c['ground_down'] = x[P][2] + c['ground_height']                              # (E32) set at the start
    out = {'t': np.zeros(N + 1), 'x': np.zeros((N + 1, NX)),
           'wc': np.zeros((N + 1, 3)), 'ac': np.zeros((N + 1, 3)), 'eta': np.zeros((N + 1, 3)),
           'voltage': np.zeros(N + 1), 'current': np.zeros(N + 1), 'motor_current': np.zeros((N + 1, 3)),
           'top': np.full(N + 1, c['w_max'])}
    jumped = set()
    airy = c['drag'] and c['wind'] is not None                                   # the wind acts through the drag
    wind = wind_series(c['wind'], h, N * m + 1) if airy else np.zeros((N * m + 1, 3))   # (E22) per plant step
    out['wind'] = wind[::m]                                                      # at the samples
    for k in range(N + 1):
        i0 = k * m
        t_k = i0 * h
        wc, ac = commands(t_k, x.copy())                                         # (E14) sample
        wc, ac = np.array(wc, dtype=float), np.array(ac, dtype=float)
        out['t'][k], out['x'][k], out['wc'][k], out['ac'][k] = t_k, x, wc, ac
        out['eta'][k] = fault_state(c, t_k)['eta']
        if c['battery']:
            out['voltage'][k], out['current'][k], out['motor_current'][k] = pack(c, x, out['eta'][k])   # (E29)
            out['top'][k] = top_speed(c, x, out['eta'][k])                       # (E31)
        if k == N:
            break
        for i in range(i0, i0 + m):                                              # (E14) hold over substeps
            t_i = i * h
            fs = fault_state(c, t_i)                                             # (E12)
            x = _stuck_jumps(c, t_i, x, jumped)                                  # (E11)
            if c['ideal_actuators'] and i == i0:
                x[W] = wc                                                        # (E13)
                moving = c['has_servo'] & ~fs['stuck']
                x[ALPHA] = np.where(moving, ac + fs['bias'], x[ALPHA])           # (E13)
            top = top_speed(c, x, fs['eta'])                                     # (E31) at the step's start
            x = rk4_step(c, t_i, x, held_inputs(c, wc, ac, fs, wind[i], top), h)  # (E14), (E22), (E31)
            status = ground_status(c, x)                                         # (E32) at the step's end
            if status is not None:
                for key in ('t', 'x', 'wc', 'ac', 'eta', 'voltage', 'current', 'motor_current', 'top'):
                    out[key] = out[key][:k + 1]
                out['wind'] = out['wind'][:k + 1]
                out.update(status=status, t_stop=(i + 1) * h, x_stop=x)
                return out
    out.update(status='completed', t_stop=N * m * h, x_stop=x)
    return out


def _full_state(c, x):
    """A 19-entry state (no soc) completed with soc0.                            # (E30)"""
    x = np.array(x, dtype=float)
    return np.append(x, c['soc0']) if len(x) == NX - 1 else x.copy()


# ----------------------------------------------------------------------- allocation
def virtual_input_map(cfg):
    """B6 (6 x n): [F; M] = B6 v, and the layout [(rotor, 0 cos | 1 sin), ...].  # (E15)

    T_i a_i = v_c a0_i + v_s (h_i x a0_i), and the reaction torque is (k_m/k_f) s_i T_i a_i,
    so each virtual input enters F and M linearly.
    """
    c = _prepare(cfg)
    kappa = c['k_m'] / c['k_f']
    cols, layout = [], []
    for i in range(3):
        dirs = [c['rotor_axis0'][i]] + ([c['tilt_dir'][i]] if c['has_servo'][i] else [])
        for j, d in enumerate(dirs):
            cols.append(np.concatenate([d, cross(c['rotor_pos'][i], d)
                                        - c['spin'][i] * kappa * d]))            # (E8) per unit input
            layout.append((i, j))
    return np.array(cols).T, layout


def wrench_map(cfg):
    """B (4 x n): [T = -F_z; M] = B v.                                           # (E15)"""
    B6, layout = virtual_input_map(cfg)
    return np.vstack([-B6[2], B6[3:6]]), layout


def virtual_to_rotor(cfg, v, layout):
    """Thrusts and tilts from the virtual inputs.                                # (E15)"""
    vc, vs = np.zeros(3), np.zeros(3)
    for val, (i, j) in zip(v, layout):
        if j == 0:
            vc[i] = val
        else:
            vs[i] = val
    has_servo = np.linalg.norm(np.asarray(cfg['hinge'], dtype=float), axis=1) > 0.0
    T = np.where(has_servo, np.hypot(vc, vs), vc)                                # (E15)
    alpha = np.where(has_servo, np.arctan2(vs, vc), 0.0)                         # (E15)
    return T, alpha


def speed_from_thrust(cfg, T):
    return np.sign(T) * np.sqrt(np.abs(T) / cfg['k_f'])                          # (E15), inverse of (E7)


def allocate(cfg, demand):
    """Commands (wc, ac) for the wrench demand [T; M] (4,), minimum-norm.       # (E15)"""
    B, layout = wrench_map(cfg)
    v = np.linalg.pinv(B) @ np.asarray(demand, dtype=float)                      # (E15)
    T, alpha = virtual_to_rotor(cfg, v, layout)
    return speed_from_thrust(cfg, T), alpha


def hover_trim(cfg):
    """Hover trim of (E16): rotor commands, thrusts, attitude, body force."""
    mg = cfg['mass'] * cfg['g']
    B6, layout = virtual_input_map(cfg)
    B = np.vstack([-B6[2], B6[3:6]])
    v_hat = np.linalg.pinv(B) @ np.array([mg, 0.0, 0.0, 0.0])                    # (E15) for [m g, 0, 0, 0]
    F_hat = B6[0:3] @ v_hat
    v = v_hat * (mg / np.linalg.norm(F_hat))                                     # (E16) |F| = m g, M = 0 kept
    F = B6[0:3] @ v
    phi = np.arctan2(-F[1], -F[2])                                               # (E16) R_nb F = -m g e3
    theta = np.arctan2(F[0], np.hypot(F[1], F[2]))                               # (E16)
    T, alpha = virtual_to_rotor(cfg, v, layout)
    return {'wc': speed_from_thrust(cfg, T), 'ac': alpha, 'T': T, 'alpha': alpha,
            'Z': np.array([phi, theta, 0.0]), 'F': F, 'v': v, 'layout': layout}


def hover_state(cfg):
    """State at the hover trim, lag states at their commands."""
    tr = hover_trim(cfg)
    x = np.zeros(NX)
    x[SOC] = cfg.get('soc0', 1.0)
    x[ZE] = tr['Z']
    x[W] = tr['wc']
    x[ALPHA] = tr['ac']
    return x


def state_rate(cfg, t, x, wc, ac, wind=np.zeros(3)):
    """x_dot at (t, x) for held commands (wc, ac), faults of cfg in force at t, wind held."""
    c = _prepare(cfg)
    fs = fault_state(c, t)
    x = _full_state(c, x)
    return vehicle_rhs(c, t, x, held_inputs(c, wc, ac, fs, wind, top_speed(c, x, fs['eta'])))


# ----------------------------------------------------------------------- self-test
def _self_test():
    rng = np.random.default_rng(1)
    for _ in range(100):
        Z = rng.uniform(-1.2, 1.2, 3)
        assert np.allclose(rot_R_inv(Z), np.linalg.inv(rot_R(Z)), rtol=1e-12, atol=1e-12)
        Rn = rot_nb(Z)
        assert np.allclose(Rn.T @ Rn, np.eye(3), atol=1e-14) and np.isclose(np.linalg.det(Rn), 1.0)
    for name in ('tricopter_tail', 'tilt_front', 'tilt_all'):
        cfg = vehicle_cfg(name)
        c = _prepare(cfg)
        for i in range(3):                                                       # a0 unit, hinge unit and perpendicular
            assert np.isclose(np.linalg.norm(c['rotor_axis0'][i]), 1.0)
            if c['has_servo'][i]:
                assert np.isclose(np.linalg.norm(c['hinge'][i]), 1.0)
                assert abs(c['hinge'][i] @ c['rotor_axis0'][i]) < 1e-15
        for _ in range(20):                                                      # B6 reproduces (E8)
            w = rng.uniform(100.0, 1000.0, 3)
            alpha = np.where(c['has_servo'], rng.uniform(-0.7, 0.7, 3), 0.0)
            F, M = rotor_wrench(c, w, alpha, np.ones(3))
            B6, layout = virtual_input_map(cfg)
            T = c['k_f'] * w * w
            v = np.array([T[i] * (np.cos(alpha[i]) if j == 0 else np.sin(alpha[i])) for i, j in layout])
            assert np.allclose(B6 @ v, np.concatenate([F, M]), rtol=1e-13, atol=1e-12)
        demand = np.array([cfg['mass'] * G0, 0.3, -0.2, 0.1])
        wc, ac = allocate(cfg, demand)
        F, M = rotor_wrench(c, wc, ac, np.ones(3))
        assert np.allclose(np.concatenate([[-F[2]], M]), demand, rtol=0.0, atol=1e-12)
        x = hover_state(cfg)
        tr = hover_trim(cfg)
        xd = state_rate(cfg, 0.0, x, tr['wc'], tr['ac'])
        assert np.all(np.abs(xd[3:]) < 1e-12)
    return True


if __name__ == '__main__':
    print('self-test ok:', _self_test())

/*
 * tt_eskf.h - navigation filter (flight software): an error-state extended Kalman filter (ESKF)
 * in the form of J. Sola, "Quaternion kinematics for the error-state Kalman filter" (2017),
 * sections 5-7, on an IMU (gyro + accelerometer), GNSS position and velocity, a barometric height
 * and a magnetometer heading, with the delayed time horizon and output predictor of PX4's EKF2.
 *
 * Frames and conventions
 *   world NED (z down), body FRD; q = [w, x, y, z] Hamilton, scalar first, rotating body to NED,
 *   v_NED = R(q) v_body with R(q) as in tt_mahony.h. Gravity g_vec = (0, 0, +g) in NED. The
 *   accelerometer reads the specific force f = R^T (a - g_vec): (0, 0, -g) at rest level.
 *   Z = [phi, theta, psi] ZYX Euler angles of q (tt_mahony.h): phi = atan2(r32, r33),
 *   theta = atan2(-r31, |(r11, r21)|), psi = atan2(r21, r11).
 *   q{theta} (a rotation vector theta [rad], Sola (101)): [cos(|theta|/2), sin(|theta|/2) theta/|theta|],
 *   [1, theta/2] below |theta| = 1e-10 rad (float: 1e-5 rad; then equal to the closed form to the
 *   last bit). R{theta} = R(q{theta}). [a]x: the skew matrix with [a]x b = a x b.
 *
 * Nominal state x = (q, v [m/s], p [m], b_g [rad/s], b_a [m/s^2], b_p [m], b_b [m]), all at the
 * filter's horizon; b_p (NED) is the GNSS position's bias, b_b the barometer's (height up positive,
 * in the sense of the height). Error state dx (19) = (dtheta [rad], dv [m/s], dp [m], db_g [rad/s],
 * db_a [m/s^2], db_p [m], db_b [m]); dtheta is the LOCAL (body-frame) attitude error, Sola's choice:
 * q_true = q (x) q{dtheta}. Covariance P of dx, 19x19, in that order (index 0-2 dtheta, 3-5 dv, 6-8
 * dp, 9-11 db_g, 12-14 db_a, 15-17 db_p, 18 db_b).
 *
 * Coloured measurement noise by state augmentation: a GNSS receiver's slow position error (its
 * wander: atmosphere, orbits, multipath) and a barometer's drift are each a first-order Gauss-Markov
 * process of std sigma and correlation time tau, b' = -b / tau + w, which the filter carries as a
 * state (a white model cannot hold them: over a flight they are biases). Axis sigmas: (sigma_h,
 * sigma_h, sigma_v) = (gnss_wander_h, gnss_wander_h, gnss_wander_v) for b_p with tau_p =
 * gnss_wander_tau; sigma_b = baro_bias_std for b_b with tau_b = baro_bias_tau (a tau long against
 * the flight makes it a random walk of density sigma sqrt(2 / tau), a constant bias in the limit).
 * A bias state of sigma = 0 is inert: its row and column of P stay exactly 0 and its estimate 0, so
 * that with the four sigmas 0 the first 15 states give the 15-state filter's numbers (bit for bit:
 * every term the four add to a sum is an exact zero; tests/test_eskf.c checks it against the
 * 15-state build's recorded output).
 *
 * Prediction with one IMU sample (gyro w_m [rad/s], accel a_m [m/s^2], dt [s]); R = R(q) before the
 * step, w = w_m - b_g, a = a_m - b_a (Sola (260), the explicit Euler form of the nominal):
 *   p <- p + v dt + 1/2 (R a + g_vec) dt^2,   v <- v + (R a + g_vec) dt,
 *   q <- q (x) q{w dt}, then q / |q|;  b_g, b_a constant;
 *   b_p,i <- phi_p b_p,i,  b_b <- phi_b b_b,   phi = exp(-dt / tau) of each bias (its exact
 *   discretisation over dt).
 * Error state (Sola (268)-(269), local error): dx <- F dx + noise, F = I except
 *   F[dtheta, dtheta] = R{w dt}^T,  F[dtheta, db_g] = -I dt,
 *   F[dv, dtheta] = -R [a]x dt,     F[dv, db_a] = -R dt,     F[dp, dv] = I dt,
 *   F[db_p, db_p] = phi_p I3,       F[db_b, db_b] = phi_b,
 *   P <- F P F^T + Q,  Q = diag(Ng^2 dt I3, Na^2 dt I3, 0, Nbg^2 dt I3, Nba^2 dt I3,
 *                             sigma_h^2 c_p, sigma_h^2 c_p, sigma_v^2 c_p, sigma_b^2 c_b),
 *   c = 1 - exp(-2 dt / tau) = 1 - phi^2: the Gauss-Markov process's exact covariance step, from 0
 *   P_bb(t) = sigma^2 (1 - exp(-2 t / tau)), at sigma^2 stationary,
 * with the densities Ng = gyro_noise [rad/s/sqrt(Hz)], Na = accel_noise [m/s^2/sqrt(Hz)], Nbg =
 * gyro_bias_rw [rad/s^2/sqrt(Hz)], Nba = accel_bias_rw [m/s^3/sqrt(Hz)] (a density N of white noise
 * gives a per-sample variance (N/sqrt(dt))^2 dt^2 = N^2 dt: Sola's sigma^2 dt^2 with sigma the
 * per-sample std). Then P <- (P + P^T)/2. The bias states couple to nothing in F, so the step is
 * computed by blocks, with F15 the first 15 rows and columns of F and c, d bias indices:
 *   P15 <- F15 P15 F15^T + Q15          (the 15-state filter's dense product, unchanged),
 *   P[0:15, c] <- phi_c F15 P[0:15, c]  (F15's structural non-zeros only: 45 a column),
 *   P[c, d] <- phi_c phi_d P[c, d] + Q[c, c] [c = d];  a state with sigma = 0 is skipped (kept 0).
 * The code multiplies by m1 = phi - 1 = expm1(-dt / tau) and m2 = phi^2 - 1 = expm1(-2 dt / tau),
 * which keep their relative precision however long tau is against dt (phi itself rounds to 1 in
 * float at dt / tau < 3e-8, and its rounding compounds over the steps): x <- x + m1 x for the
 * estimates and the cross block, P[c, d] <- P[c, d] + (m1_c + m1_d + m1_c m1_d) P[c, d] (c != d),
 * P[c, c] <- P[c, c] + m2 (P[c, c] - sigma_c^2) (the same step, stationary at sigma^2 exactly).
 *
 * Scalar update (every measurement is fused as a sequence of scalars, each a complete ESKF update):
 * a row H (1x19) and a measurement noise variance r^2, innovation y = z - h(x):
 *   S = H P H^T + r^2,   test ratio = y^2 / (gate^2 S);   rejected (nothing fused) when > 1 or S
 *   is not positive; else K = P H^T / S, dx = K y,
 *   P <- (I - K H) P (I - K H)^T + r^2 K K^T   (Joseph form);
 * injection (Sola 7.1): q <- q (x) q{dtheta}, q / |q|; v += dv; p += dp; b_g += db_g; b_a += db_a;
 * b_p += db_p; b_b += db_b;
 * reset (Sola 7.2, local error): dx <- 0, P <- G P G^T, G = blockdiag(I3 - [dtheta/2]x, I16);
 * then P <- (P + P^T)/2.
 * A scalar whose result (x or P) is not finite is not fused (counted as rejected).
 * The measurements (the next scalar sees the state the previous one left):
 *   GNSS position pos [m, NED]: 3 scalars i = N, E, D, h = p_i + b_p,i, H = e(dp_i) + e(db_p,i),
 *     r = gnss_pos [m] (the white part of the receiver's error);
 *   GNSS velocity vel [m/s, NED]: 3 scalars, h = v_i, H = e(dv_i), r = gnss_vel [m/s] (after pos);
 *   barometer height_up [m] (up positive): h = -p_D + b_b, H = -e(dp_D) + e(db_b), r = baro [m];
 *   magnetometer heading yaw_meas [rad] (yaw only: the heading the magnetometer's body-frame
 *     field gives after declination; no 3-axis field): h = psi(q), y wrapped to [-pi, pi]
 *     (atan2(sin, cos)); with R = R(q), n = r11^2 + r21^2 (the small-angle change of psi for
 *     R <- R (I + [dtheta]x)):
 *       H[dtheta] = (0, (r21 r13 - r11 r23)/n, (r11 r22 - r21 r12)/n),  r = mag_yaw [rad];
 *     not fused (rejected) when n < 1e-6 (gimbal lock: no heading).
 * Observability: the GNSS sees p + b_p and the baro -p_D + b_b; the IMU ties p to its own past. So
 * the biases are told from the position by their priors and correlation times, and the baro's from
 * the GNSS height (b_p,D + b_b is what the two see together): with a vertical wander far above the
 * baro's bias, b_b stays near its prior. The position's std then holds the wander's share, and the
 * position error, the receiver's bias the filter cannot tell, stays inside it.
 * Innovation, S and test ratio of each scalar are kept per kind (the last update of that kind).
 * A GNSS measurement counts as rejected when any of its 6 scalars is; gnss_run counts the GNSS
 * measurements rejected in a row (0 after one with none rejected).
 *
 * Delayed time horizon and output predictor (PX4 EKF2's scheme). The filter (x, P) runs D = delay
 * samples behind the newest IMU sample: each IMU sample goes into a ring buffer of the last D samples
 * (gyro, accel, dt); the sample that leaves it (the oldest, once it holds more than D) predicts the
 * filter, which so advances its horizon by one sample. A measurement handed in with a delay of d
 * samples (0 <= d <= D: it was valid d samples before the newest IMU sample) waits in its kind's
 * queue (TT_ESKF_QUEUE entries, first in first out) for n - d horizon advances (n = samples in the
 * buffer then), so it is fused with the filter at its time of validity; with n - d <= 0 (only while
 * the buffer fills after init, validity before the horizon) it is fused at once. At each advance the
 * queues are served GNSS, baro, mag, each fusing every entry at its front that is due. A full queue
 * drops the new measurement (counted in dropped). The output predictor is re-propagation: after any
 * fusion the output nominal (q_o, v_o, p_o) is the horizon's (q, v, p) propagated by the nominal
 * equations above through the buffered samples, oldest first, with the horizon's b_g, b_a; without
 * a fusion it is propagated by the new sample alone, which gives the same numbers bit for bit (the
 * horizon's step and the output's are the same arithmetic). D = 0: no buffer, output = filter.
 * D must not change while the filter runs (reset after changing it).
 *
 * Health (state and output): status, a word of TT_ESKF_* bits:
 *   TT_ESKF_TILT_UNALIGNED  sqrt(max(P00, P11)) > tilt_align_std (roll/pitch error std in body)
 *   TT_ESKF_GNSS_REJECTED   gnss_run >= gnss_reject_k
 *   TT_ESKF_COV_BOUND       some error state's std sqrt(P_ii) > the std_max_* of its block (the
 *                           15 first: a bias state's std never exceeds its sigma, P_bb <= sigma^2
 *                           from the start by the prediction's form, and an update only lowers it)
 *   TT_ESKF_NONFINITE       the last call was refused for a NaN/Inf input (cleared by the next
 *                           accepted call; counted in nonfinite)
 * and per kind k (0 GNSS position, 1 GNSS velocity, 2 baro, 3 mag) fused[k] and rejected[k]
 * (scalars), dropped[k] (measurements; kinds 0, 1 count GNSS measurements); the last innovation,
 * its variance S and test ratio of each scalar.
 *
 * Initialisation: x = (q0 / |q0| (NULL: identity), v0, p0 (NULL: 0), 0, 0, 0, 0), P = diag(
 * init_att_std^2 I3, init_vel_std^2 I3, init_pos_std^2 I3, init_gyro_bias_std^2 I3,
 * init_accel_bias_std^2 I3, sigma_h^2, sigma_h^2, sigma_v^2, sigma_b^2): the biases start at their
 * stationary distribution (the processes have run long before the filter starts), buffer and
 * queues empty, output = x.
 *
 * Memory (the state, TT_ESKF_MAX_DELAY = 64, TT_ESKF_QUEUE = 16): 4288 B in float32, 8296 B in
 * double (test_eskf prints sizeof; the 15-state filter's were 3728 B / 7176 B); P is 1444 B / 2888 B
 * of it, the IMU buffer 1820 B / 3640 B.
 * Cost: a prediction is the dense 15x15 F15 P15 F15^T (6750 multiply-adds, as the 15-state
 * filter's) and the bias blocks, 4 x (45 + 15) + 16 = 256 more (4 %; a dense 19x19 product would
 * be 13718); a scalar update is O(19^2) (about 5 x 19^2 multiply-adds: the Joseph form's two
 * outer products, the reset, the symmetrisation; the products with H over its non-zeros).
 */
#ifndef TILTRI_TT_ESKF_H
#define TILTRI_TT_ESKF_H

#include "tiltri/tt_params.h"
#include "tiltri/tt_config.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_ESKF_N 19          /* error-state dimension: 15 of the IMU's kinematics, 4 sensor biases */
#define TT_ESKF_MAX_DELAY 64  /* most samples the horizon may lag (D) */
#define TT_ESKF_QUEUE 16      /* measurements of one kind waiting for the horizon */
#define TT_ESKF_KINDS 4       /* 0 GNSS position, 1 GNSS velocity, 2 baro, 3 mag */

/* bits of the status word */
#define TT_ESKF_TILT_UNALIGNED 1
#define TT_ESKF_GNSS_REJECTED 2
#define TT_ESKF_COV_BOUND 4
#define TT_ESKF_NONFINITE 8

#define TT_TABLE_tt_eskf_params(PARAM, MEMBER)                                                                   \
    PARAM(S, tt_real, gyro_noise, 1, 1, "rad/s/sqrt(Hz)", (3e-3), 0, TT_INF, TT_OPEN, "navigation.gyro_noise_rad_s_sqrthz",                      \
      "gyro white-noise density Ng")                                                                             \
    PARAM(S, tt_real, accel_noise, 1, 1, "m/s^2/sqrt(Hz)", (3e-2), 0, TT_INF, TT_OPEN, "navigation.accel_noise_m_s2_sqrthz",                     \
      "accelerometer white-noise density Na")                                                                    \
    PARAM(S, tt_real, gyro_bias_rw, 1, 1, "rad/s^2/sqrt(Hz)", (1e-5), 0, TT_INF, TT_HI_OPEN, "navigation.gyro_bias_rw_rad_s2_sqrthz",               \
      "gyro bias random-walk density Nbg (0: constant bias)")                                                    \
    PARAM(S, tt_real, accel_bias_rw, 1, 1, "m/s^3/sqrt(Hz)", (1e-4), 0, TT_INF, TT_HI_OPEN, "navigation.accel_bias_rw_m_s3_sqrthz",                \
      "accelerometer bias random-walk density Nba (0: constant bias)")                                          \
    PARAM(S, tt_real, gnss_pos, 1, 1, "m", (0.5), 0, TT_INF, TT_OPEN, "navigation.gnss_position_m", "GNSS position noise std, per axis")  \
    PARAM(S, tt_real, gnss_vel, 1, 1, "m/s", (0.3), 0, TT_INF, TT_OPEN, "navigation.gnss_velocity_m_s", "GNSS velocity noise std, per axis") \
    PARAM(S, tt_real, baro, 1, 1, "m", (1.0), 0, TT_INF, TT_OPEN, "navigation.baro_m", "barometric height noise std")            \
    PARAM(S, tt_real, mag_yaw, 1, 1, "rad", (0.05), 0, TT_INF, TT_OPEN, "navigation.mag_heading_deg", "magnetometer heading noise std")    \
    PARAM(S, tt_real, gnss_wander_h, 1, 1, "m", (2.0), 0, TT_INF, TT_HI_OPEN, "navigation.gnss_wander_h_m",                               \
      "GNSS position bias b_p std sigma_h, N and E (Gauss-Markov; 0: no bias state). 2 m: a u-blox M8 class receiver") \
    PARAM(S, tt_real, gnss_wander_v, 1, 1, "m", (4.0), 0, TT_INF, TT_HI_OPEN, "navigation.gnss_wander_v_m",                               \
      "GNSS position bias std sigma_v, down (0: none). 4 m: twice the horizontal, a VDOP about twice the HDOP") \
    PARAM(S, tt_real, gnss_wander_tau, 1, 1, "s", (100), 0, TT_INF, TT_OPEN, "navigation.gnss_wander_tau_s",                             \
      "GNSS position bias correlation time tau_p")                                                                \
    PARAM(S, tt_real, baro_bias_std, 1, 1, "m", (0.5), 0, TT_INF, TT_HI_OPEN, "navigation.baro_bias_std_m",                               \
      "barometer bias b_b std sigma_b (Gauss-Markov; 0: no bias state). 0.5 m: weather and temperature over a flight") \
    PARAM(S, tt_real, baro_bias_tau, 1, 1, "s", (300), 0, TT_INF, TT_OPEN, "navigation.baro_bias_tau_s",                                  \
      "barometer bias correlation time tau_b (long: a random walk of density sigma_b sqrt(2 / tau_b))")           \
    PARAM(S, tt_real, gate, 1, 1, "-", (5), 0, TT_INF, TT_OPEN, "navigation.gate_sigma",                                             \
      "innovation gate in standard deviations: rejected when y^2 > gate^2 S")                                   \
    PARAM(S, tt_real, init_att_std, 1, 1, "rad", (0.1), 0, TT_INF, TT_OPEN, "navigation.initial_attitude_std_deg", "initial attitude error std")   \
    PARAM(S, tt_real, init_vel_std, 1, 1, "m/s", (0.5), 0, TT_INF, TT_OPEN, "navigation.initial_velocity_std_m_s", "initial velocity error std")   \
    PARAM(S, tt_real, init_pos_std, 1, 1, "m", (1.0), 0, TT_INF, TT_OPEN, "navigation.initial_position_std_m", "initial position error std")     \
    PARAM(S, tt_real, init_gyro_bias_std, 1, 1, "rad/s", (0.01), 0, TT_INF, TT_OPEN, "navigation.initial_gyro_bias_std_deg_s",                        \
      "initial gyro bias std (the estimate starts at 0)")                                                        \
    PARAM(S, tt_real, init_accel_bias_std, 1, 1, "m/s^2", (0.2), 0, TT_INF, TT_OPEN, "navigation.initial_accel_bias_std_m_s2",                        \
      "initial accelerometer bias std (the estimate starts at 0)")                                               \
    PARAM(S, int, delay, 1, 1, "-", (32), 0, TT_ESKF_MAX_DELAY, TT_CLOSED, "",                                   \
      "delay horizon D [samples]: the filter runs D IMU samples behind the newest, in [0, 64]")                  \
    PARAM(S, tt_real, g, 1, 1, "m/s^2", (9.80665), 0, TT_INF, TT_OPEN, "", "gravity, along +z of NED")          \
    PARAM(S, tt_real, tilt_align_std, 1, 1, "rad", (0.05235987755982988), 0, TT_INF, TT_OPEN, "navigation.tilt_aligned_std_deg",              \
      "tilt counts as aligned once the roll and pitch error std are below this (3 deg, as EKF2)")                                \
    PARAM(S, int, gnss_reject_k, 1, 1, "-", (10), 1, 1000000, TT_CLOSED, "navigation.gnss_reject_count",                                     \
      "GNSS measurements rejected in a row that raise TT_ESKF_GNSS_REJECTED")                                    \
    PARAM(S, tt_real, std_max_att, 1, 1, "rad", (0.5), 0, TT_INF, TT_OPEN, "navigation.std_max_attitude_deg",                                    \
      "attitude error std bound: TT_ESKF_COV_BOUND above it")                                                     \
    PARAM(S, tt_real, std_max_vel, 1, 1, "m/s", (20), 0, TT_INF, TT_OPEN, "navigation.std_max_velocity_m_s", "velocity error std bound")         \
    PARAM(S, tt_real, std_max_pos, 1, 1, "m", (200), 0, TT_INF, TT_OPEN, "navigation.std_max_position_m", "position error std bound")          \
    PARAM(S, tt_real, std_max_gyro_bias, 1, 1, "rad/s", (0.05), 0, TT_INF, TT_OPEN, "navigation.std_max_gyro_bias_deg_s", "gyro bias std bound")    \
    PARAM(S, tt_real, std_max_accel_bias, 1, 1, "m/s^2", (1), 0, TT_INF, TT_OPEN, "navigation.std_max_accel_bias_m_s2", "accel bias std bound")
TT_STRUCT(tt_eskf_params);

#define TT_TABLE_tt_eskf_state(PARAM, MEMBER)                                                                    \
    MEMBER(V, tt_real, q, 4, 1, "-", "attitude at the horizon, body FRD to NED, [w, x, y, z], unit")             \
    MEMBER(V, tt_real, v, 3, 1, "m/s", "velocity at the horizon, NED")                                           \
    MEMBER(V, tt_real, p, 3, 1, "m", "position at the horizon, NED")                                             \
    MEMBER(V, tt_real, bg, 3, 1, "rad/s", "gyro bias estimate, FRD")                                             \
    MEMBER(V, tt_real, ba, 3, 1, "m/s^2", "accelerometer bias estimate, FRD")                                    \
    MEMBER(V, tt_real, bp, 3, 1, "m", "GNSS position bias estimate, NED")                                        \
    MEMBER(S, tt_real, bb, 1, 1, "m", "barometer bias estimate (height up)")                                     \
    MEMBER(A, tt_real, P, TT_ESKF_N, TT_ESKF_N, "rad; m/s; m; rad/s; m/s^2; m; m (products)",                  \
      "error-state covariance at the horizon, order dtheta, dv, dp, db_g, db_a, db_p, db_b")                     \
    MEMBER(A, tt_real, buf, TT_ESKF_MAX_DELAY + 1, 7, "rad/s; m/s^2; s",                                         \
      "IMU ring buffer: gyro (3), accel (3), dt per sample")                                                     \
    MEMBER(S, int, buf_head, 1, 1, "-", "index of the oldest buffered sample")                                   \
    MEMBER(S, int, buf_n, 1, 1, "-", "samples in the buffer (<= D)")                                             \
    MEMBER(V, tt_real, oq, 4, 1, "-", "output predictor: attitude now")                                          \
    MEMBER(V, tt_real, ov, 3, 1, "m/s", "output predictor: velocity now")                                        \
    MEMBER(V, tt_real, op, 3, 1, "m", "output predictor: position now")                                          \
    MEMBER(V, tt_real, gyro_last, 3, 1, "rad/s", "newest gyro sample")                                           \
    MEMBER(A, tt_real, gq, TT_ESKF_QUEUE, 6, "m; m/s", "GNSS queue: position (3), velocity (3)")                 \
    MEMBER(V, int, g_wait, TT_ESKF_QUEUE, 1, "-", "horizon advances each GNSS entry still waits")               \
    MEMBER(V, tt_real, bq, TT_ESKF_QUEUE, 1, "m", "baro queue: height up")                                       \
    MEMBER(V, int, b_wait, TT_ESKF_QUEUE, 1, "-", "horizon advances each baro entry still waits")               \
    MEMBER(V, tt_real, mq, TT_ESKF_QUEUE, 1, "rad", "mag queue: heading")                                        \
    MEMBER(V, int, m_wait, TT_ESKF_QUEUE, 1, "-", "horizon advances each mag entry still waits")                \
    MEMBER(V, int, q_head, 3, 1, "-", "front of each queue (GNSS, baro, mag)")                                   \
    MEMBER(V, int, q_n, 3, 1, "-", "entries in each queue")                                                      \
    MEMBER(S, int, status, 1, 1, "-", "health word, TT_ESKF_* bits (the health members from here on)")         \
    MEMBER(V, int, fused, TT_ESKF_KINDS, 1, "-", "scalars fused per kind (GNSS pos, GNSS vel, baro, mag)")       \
    MEMBER(V, int, rejected, TT_ESKF_KINDS, 1, "-", "scalars rejected per kind")                                \
    MEMBER(V, int, dropped, TT_ESKF_KINDS, 1, "-", "measurements dropped (queue full, delay out of range)")     \
    MEMBER(S, int, gnss_run, 1, 1, "-", "GNSS measurements rejected in a row")                                   \
    MEMBER(S, int, nonfinite, 1, 1, "-", "calls refused for a NaN/Inf input")                                    \
    MEMBER(V, tt_real, innov_pos, 3, 1, "m", "last GNSS position innovations")                                  \
    MEMBER(V, tt_real, var_pos, 3, 1, "m^2", "their variances S")                                                \
    MEMBER(V, tt_real, ratio_pos, 3, 1, "-", "their test ratios")                                                \
    MEMBER(V, tt_real, innov_vel, 3, 1, "m/s", "last GNSS velocity innovations")                                \
    MEMBER(V, tt_real, var_vel, 3, 1, "m^2/s^2", "their variances S")                                            \
    MEMBER(V, tt_real, ratio_vel, 3, 1, "-", "their test ratios")                                                \
    MEMBER(S, tt_real, innov_baro, 1, 1, "m", "last baro innovation")                                           \
    MEMBER(S, tt_real, var_baro, 1, 1, "m^2", "its variance S")                                                  \
    MEMBER(S, tt_real, ratio_baro, 1, 1, "-", "its test ratio")                                                  \
    MEMBER(S, tt_real, innov_mag, 1, 1, "rad", "last heading innovation")                                       \
    MEMBER(S, tt_real, var_mag, 1, 1, "rad^2", "its variance S")                                                 \
    MEMBER(S, tt_real, ratio_mag, 1, 1, "-", "its test ratio")
TT_STRUCT(tt_eskf_state);

#define TT_TABLE_tt_eskf_output(PARAM, MEMBER)                                                                   \
    MEMBER(V, tt_real, Z, 3, 1, "rad", "Euler ZYX [phi, theta, psi] of the output-predicted attitude")           \
    MEMBER(V, tt_real, Omega, 3, 1, "rad/s", "bias-corrected body rate, newest gyro - b_g")                      \
    MEMBER(V, tt_real, q, 4, 1, "-", "output-predicted attitude quaternion")                                    \
    MEMBER(V, tt_real, pos, 3, 1, "m", "output-predicted position, NED")                                         \
    MEMBER(V, tt_real, vel, 3, 1, "m/s", "output-predicted velocity, NED")                                       \
    MEMBER(V, tt_real, gyro_bias, 3, 1, "rad/s", "gyro bias estimate")                                           \
    MEMBER(V, tt_real, accel_bias, 3, 1, "m/s^2", "accelerometer bias estimate")                                 \
    MEMBER(V, tt_real, gnss_bias, 3, 1, "m", "GNSS position bias estimate b_p, NED")                             \
    MEMBER(S, tt_real, baro_bias, 1, 1, "m", "barometer bias estimate b_b (height up)")                          \
    MEMBER(V, tt_real, std, TT_ESKF_N, 1, "rad; m/s; m; rad/s; m/s^2; m; m",                                      \
      "sqrt of P's diagonal (at the horizon), the error state's order")                                           \
    MEMBER(V, tt_real, innov_pos, 3, 1, "m", "last GNSS position innovations")                                  \
    MEMBER(V, tt_real, var_pos, 3, 1, "m^2", "their variances S")                                                \
    MEMBER(V, tt_real, ratio_pos, 3, 1, "-", "their test ratios")                                                \
    MEMBER(V, tt_real, innov_vel, 3, 1, "m/s", "last GNSS velocity innovations")                                \
    MEMBER(V, tt_real, var_vel, 3, 1, "m^2/s^2", "their variances S")                                            \
    MEMBER(V, tt_real, ratio_vel, 3, 1, "-", "their test ratios")                                                \
    MEMBER(S, tt_real, innov_baro, 1, 1, "m", "last baro innovation")                                           \
    MEMBER(S, tt_real, var_baro, 1, 1, "m^2", "its variance S")                                                  \
    MEMBER(S, tt_real, ratio_baro, 1, 1, "-", "its test ratio")                                                  \
    MEMBER(S, tt_real, innov_mag, 1, 1, "rad", "last heading innovation")                                       \
    MEMBER(S, tt_real, var_mag, 1, 1, "rad^2", "its variance S")                                                 \
    MEMBER(S, tt_real, ratio_mag, 1, 1, "-", "its test ratio")                                                   \
    MEMBER(V, int, fused, TT_ESKF_KINDS, 1, "-", "scalars fused per kind")                                       \
    MEMBER(V, int, rejected, TT_ESKF_KINDS, 1, "-", "scalars rejected per kind")                                \
    MEMBER(V, int, dropped, TT_ESKF_KINDS, 1, "-", "measurements dropped per kind")                              \
    MEMBER(S, int, status, 1, 1, "-", "health word, TT_ESKF_* bits")
TT_STRUCT(tt_eskf_output);

/* Validate: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member: a noise, std,
 * correlation time or gate not positive and finite ("gyro_noise", "accel_noise", "gnss_pos",
 * "gnss_vel", "baro", "mag_yaw", "gnss_wander_tau", "baro_bias_tau", "gate", "init_att_std",
 * "init_vel_std", "init_pos_std", "init_gyro_bias_std", "init_accel_bias_std", "g",
 * "tilt_align_std", "std_max_att", "std_max_vel", "std_max_pos", "std_max_gyro_bias",
 * "std_max_accel_bias"), a random walk or bias std negative or not finite ("gyro_bias_rw",
 * "accel_bias_rw", "gnss_wander_h", "gnss_wander_v", "baro_bias_std"), "delay" outside
 * [0, TT_ESKF_MAX_DELAY], "gnss_reject_k" < 1. */
tt_status tt_eskf_check(const tt_eskf_params *p, const char **field);

/* Validate p (tt_eskf_check), then tt_eskf_reset. */
tt_status tt_eskf_init(const tt_eskf_params *p, tt_eskf_state *s, const tt_real q0[4], const tt_real p0[3],
                       const tt_real v0[3]);

/* The initial state of the header's "Initialisation" from q0 (NULL: identity; normalised), p0 [m]
 * and v0 [m/s] (NULL: 0). TT_ERR_INPUT_NONFINITE for NaN/Inf in them or |q0| = 0 (s untouched). */
tt_status tt_eskf_reset(const tt_eskf_params *p, tt_eskf_state *s, const tt_real q0[4], const tt_real p0[3],
                        const tt_real v0[3]);

/* One IMU sample: gyro [rad/s] and accel (specific force) [m/s^2] in FRD, dt > 0 [s] since the last
 * one. Buffers it, advances the horizon with the sample that leaves the buffer, fuses the queued
 * measurements that are due and updates the output predictor. Errors: TT_ERR_NULL, TT_ERR_DT
 * (dt <= 0 or not finite), TT_ERR_INPUT_NONFINITE (NaN/Inf in gyro or accel: the filter (every
 * member before status) untouched; status gets TT_ESKF_NONFINITE), TT_ERR_OUTPUT_NONFINITE (the
 * horizon's prediction overflowed: that sample is not applied to the horizon). */
tt_status tt_eskf_predict(const tt_eskf_params *p, tt_eskf_state *s, const tt_real gyro[3], const tt_real accel[3],
                          tt_real dt);

/* A GNSS fix: position [m] and velocity [m/s], NED, valid delay_samples IMU samples before the newest
 * one. Errors: TT_ERR_NULL, TT_ERR_INPUT_NONFINITE (as above), TT_ERR_PARAM when delay_samples is
 * outside [0, D] (dropped, counted). A rejected (gated) fix is TT_OK: see rejected and status. */
tt_status tt_eskf_fuse_gnss(const tt_eskf_params *p, tt_eskf_state *s, const tt_real pos[3], const tt_real vel[3],
                            int delay_samples);

/* A barometric height, up positive [m], referred to the same origin as -p_D. As tt_eskf_fuse_gnss. */
tt_status tt_eskf_fuse_baro(const tt_eskf_params *p, tt_eskf_state *s, tt_real height_up, int delay_samples);

/* A magnetometer heading [rad] (yaw psi of the body x axis from north, declination applied). As
 * tt_eskf_fuse_gnss. */
tt_status tt_eskf_fuse_mag_yaw(const tt_eskf_params *p, tt_eskf_state *s, tt_real yaw_meas, int delay_samples);

/* The navigation solution now (output predictor), the horizon's biases (IMU and sensors) and std
 * devs, and the health. */
void tt_eskf_output_get(const tt_eskf_params *p, const tt_eskf_state *s, tt_eskf_output *out);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_ESKF_H */

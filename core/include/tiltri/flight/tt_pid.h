/*
 * tt_pid.h - PX4-style attitude cascade on the Euler attitude Z of the paper:
 * an attitude P loop giving a body-rate setpoint, then a rate PID per axis.
 *
 * Attitude loop (per axis i, e1 = Z - y_d [rad]):
 *   Zdot_sp_i = y_d_dot_i - w_i att_p_i e1_i,    w = (1, 1, yaw_weight)       [rad/s]
 *   w_sp      = clip(R(Z) Zdot_sp, +-rate_max)   R of (2), Omega = R(Z) Z_dot  [rad/s]
 * yaw_weight is the yaw error's share of the setpoint (PX4's MC_YAW_WEIGHT): the yaw axis
 * closes its error with the gain yaw_weight att_p_2. (PX4 also divides the yaw gain by the
 * weight to restore the small-error response while it mixes quaternions; on Euler angles the
 * two would cancel exactly, so here the weight just scales the yaw error.) R(Z) is applied
 * forward, never inverted, so the law has no gimbal-lock singularity and never returns
 * TT_ERR_SINGULAR.
 *
 * Rate loop (per axis i, rate error e_w = w_sp - Omega [rad/s]):
 *   v_i = K_p e_w_i + I_i - K_d d(Omega_f,i)/dt + K_ff w_sp_i               [rad/s^2]
 *   u_i = J_i v_i, then clipped to +-outer.u_max_i                          [N m]
 *   I_i(n+1) = clip(I_i(n) + dt K_i e_w_i(n), +-int_max_i)                 [rad/s^2]
 * so for constant K_i, I = K_i int e_w dt: u = J (K_p e_w + K_i int e_w - K_d dOmega_f/dt + K_ff w_sp).
 * The integrator holds the K_i-weighted integral (as PX4's rate controller), so int_max bounds
 * the integral's contribution to v. The torque of sample n uses I(n); I then advances by one
 * explicit Euler step.
 *
 * D term: on the measured rate, not on the error (no derivative kick from the setpoint).
 * Omega_f is Omega through a second-order Butterworth low-pass (bilinear transform with
 * prewarping, the design of tt_lpf.h) of cutoff d_cutoff_hz at the sample rate 1/dt, with
 * W = tan(pi f_c dt), c = 1 + sqrt(2) W + W^2:
 *   Omega_f(n) = b0 (Omega(n) + 2 Omega(n-1) + Omega(n-2)) - a1 Omega_f(n-1) - a2 Omega_f(n-2),
 *   b0 = W^2/c, a1 = 2 (W^2 - 1)/c, a2 = (1 - sqrt(2) W + W^2)/c   (direct form I),
 * and d(Omega_f)/dt = (Omega_f(n) - Omega_f(n-1))/dt, the backward difference. The
 * coefficients are formed from dt at every step. d_cutoff_hz = 0: no filter, Omega_f = Omega.
 * The first valid step after init/reset primes the filter at rest at the measured Omega, so
 * the D term starts at 0 (no kick from the initial rate).
 *
 * Saturation: u is clipped by tt_saturate(&outer); with outer.anti_windup = 1 the integrator
 * of a saturated axis is held when its update would push the axis further into saturation
 * (du_i/dI_i = J_i > 0, tt_winds_up with the sign of K_i e_w_i). PX4's i-factor (integration
 * reduced at large rate errors) and its thrust-dependent gain scaling are not modelled.
 *
 * Telemetry (tt_output): e1 = Z - y_d [rad]; e2 = Omega - w_sp [rad/s] (the rate error with
 * the paper's sign, = -e_w); v = the rate PID's output per unit inertia before the torque
 * limit [rad/s^2]; th1_hat, th2_hat, r, theta_norm = 0.
 *
 * Of outer only J, u_max and anti_windup are read (k0, k1, k2 are neither read nor checked).
 *
 * Linearised single axis (J theta_ddot = u, one axis moving, y_d a step, no filter, no limit):
 * the continuous closed loop of the error x = theta - y_d is
 *   (1 + K_d) s^3 + K_p s^2 + (K_p att_p + K_i) s + K_i att_p = 0;
 * the sampled law adds a fast pole near z = -K_d from the backward-difference D term (the
 * acceleration it differentiates is one sample old). test_pid identifies the slow discrete
 * poles from a simulated step and compares them with the roots of this polynomial.
 */
#ifndef TILTRI_TT_PID_H
#define TILTRI_TT_PID_H

#include "tiltri/tt_params.h"
#include "tiltri/flight/tt_outer.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_TABLE_tt_pid_params(PARAM, MEMBER)                                                                    \
    MEMBER(S, tt_outer_params, outer, 1, 1, "", "J [kg m^2], u_max [N m], anti_windup read; k0, k1, k2 unused")  \
    PARAM(V, tt_real, att_p, 3, 1, "1/s", (10, 10, 10), 0, TT_INF, TT_HI_OPEN, "control.pid.attitude_p_1_s",     \
      "attitude P gain per axis, >= 0")                                                                          \
    PARAM(S, tt_real, yaw_weight, 1, 1, "-", (1), 0, 1, TT_CLOSED, "control.pid.yaw_weight",                     \
      "yaw error's share of the rate setpoint, in [0, 1]")                                                       \
    PARAM(V, tt_real, rate_max, 3, 1, "rad/s", (3.8, 3.8, 3.5), 0, TT_INF, TT_HI_OPEN,                           \
      "control.pid.rate_max_rad_s", "body-rate setpoint limit, >= 0; 0: no limit")                               \
    PARAM(V, tt_real, rate_p, 3, 1, "1/s", (30, 30, 20), 0, TT_INF, TT_HI_OPEN, "control.pid.rate_p_1_s",        \
      "K_p on the rate error, >= 0")                                                                             \
    PARAM(V, tt_real, rate_i, 3, 1, "1/s^2", (60, 60, 40), 0, TT_INF, TT_HI_OPEN, "control.pid.rate_i_1_s2",     \
      "K_i on the rate error, >= 0")                                                                             \
    PARAM(V, tt_real, rate_d, 3, 1, "-", (0.05, 0.05, 0), 0, TT_INF, TT_HI_OPEN, "control.pid.rate_d",           \
      "K_d on d(Omega_f)/dt, >= 0")                                                                              \
    PARAM(V, tt_real, rate_ff, 3, 1, "1/s", (0, 0, 0), 0, TT_INF, TT_HI_OPEN, "control.pid.rate_ff_1_s",         \
      "K_ff on the rate setpoint, >= 0")                                                                         \
    PARAM(V, tt_real, int_max, 3, 1, "rad/s^2", (20, 20, 20), 0, TT_INF, TT_HI_OPEN,                             \
      "control.pid.integrator_limit_rad_s2", "integrator limit |I_i| <= int_max_i, >= 0; 0: off")                \
    PARAM(S, tt_real, d_cutoff_hz, 1, 1, "Hz", (30), 0, TT_INF, TT_HI_OPEN, "control.pid.d_cutoff_hz",           \
      "D-term low-pass cutoff, >= 0; 0: no filter; must be below the Nyquist frequency 1/(2 dt) of every step")
TT_STRUCT(tt_pid_params);

typedef struct {
    tt_real integ[3];  /* rate integrator I = int K_i e_w dt                      [rad/s^2] */
    tt_real x1[3];     /* Omega(n-1), filter input delay                          [rad/s]   */
    tt_real x2[3];     /* Omega(n-2)                                              [rad/s]   */
    tt_real y1[3];     /* Omega_f(n-1), filter output delay                       [rad/s]   */
    tt_real y2[3];     /* Omega_f(n-2)                                            [rad/s]   */
    tt_real u_last[3]; /* last valid torque, held when a step fails               [N m]     */
    tt_real primed;    /* 0 until the first valid step, then 1 (a tt_real so that the
                        * struct has no padding and reset restores it byte for byte) [-]    */
} tt_pid_state;

/* Validate params: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member
 * ("outer.J", "outer.u_max", "outer.anti_windup", "att_p", "yaw_weight", "rate_max", "rate_p",
 * "rate_i", "rate_d", "rate_ff", "int_max", "d_cutoff_hz"). */
tt_status tt_pid_check(const tt_pid_params *p, const char **field);
/* Validate params (tt_pid_check); on success set *s to the initial state. */
tt_status tt_pid_init(const tt_pid_params *p, tt_pid_state *s);
/* Back to the initial state (integrator 0, filter unprimed, held torque 0). */
void tt_pid_reset(const tt_pid_params *p, tt_pid_state *s);
/* One sample of dt [s]. Errors: TT_ERR_NULL, TT_ERR_DT, TT_ERR_INPUT_NONFINITE (tt_inputs_check),
 * TT_ERR_PARAM when d_cutoff_hz >= 1/(2 dt) (no discrete Butterworth there),
 * TT_ERR_OUTPUT_NONFINITE. On any error the state is untouched and out->u holds the last
 * valid torque. */
tt_status tt_pid_step(const tt_pid_params *p, tt_pid_state *s, const tt_meas *m, const tt_ref *ref,
                      tt_real dt, tt_output *out);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_PID_H */

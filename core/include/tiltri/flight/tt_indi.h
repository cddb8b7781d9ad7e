/*
 * tt_indi.h - incremental nonlinear dynamic inversion (INDI) attitude law of E. J. J. Smeur,
 * Q. P. Chu, G. C. H. E. de Croon, "Adaptive incremental nonlinear dynamic inversion for attitude
 * control of micro air vehicles", J. Guidance, Control, and Dynamics 39(3) (2016), on the
 * paper's outer loop (errors (11)-(14), tt_outer_eval).
 *
 * Virtual control: the angular acceleration command of the SMC baseline without its switching
 * term and without the model's gyroscopic f (the measured acceleration already contains it),
 *
 *   nu = x2c_dot - k2 e2 - R^-T e1                                           [rad/s^2]
 *
 * so that an exact inversion gives e2_dot = -k2 e2 - R^-T e1, the closed loop of (24) with v = 0.
 * Increment, with the control effectiveness G = J^-1 of the model (J of tt_outer_params):
 *
 *   u = u_f + G^-1 (nu - Omega_dot_f) = u_f + J (nu - Omega_dot_f),
 *
 * where Omega_dot_f is the first difference (Omega_f[k] - Omega_f[k-1]) / dt of the rate passed
 * through a second-order Butterworth low-pass H, and u_f is the torque applied over the last
 * sample, u[k-1] (the law's own last output after saturation), passed through the same H with
 * its own delay elements. Both signals therefore carry the same lag: Omega[k] - Omega[k-1] is
 * the response to u[k-1], and J Omega_dot_f - u_f is H applied to what the torque does not
 * explain (gyroscopic terms, disturbances, faults), which the increment cancels without a model
 * of it. On the first sample after reset there is no previous rate: both filters start at rest
 * (at Omega[0] and at u_last = 0) and Omega_dot_f = 0.
 *
 * The filter, per axis and per signal: the bilinear transform of the analog Butterworth
 * prototype with the cutoff prewarped (the design of tt_lpf.h), W = tan(pi f_c dt),
 * c = 1 + sqrt(2) W + W^2, b0 = W^2/c, a1 = 2 (W^2 - 1)/c, a2 = (1 - sqrt(2) W + W^2)/c,
 * direct form II: w[n] = x[n] - a1 w[n-1] - a2 w[n-2], y[n] = b0 (w[n] + 2 w[n-1] + w[n-2]).
 * The sample rate is 1/dt of each step. cutoff_hz = 0, or a cutoff at or above the Nyquist
 * frequency 1/(2 dt), means pass-through (y = x bit for bit, the delay elements are not touched):
 * no filter lag, the plain one-sample INDI. Switching between filtering and pass-through at run
 * time should be followed by tt_indi_reset.
 *
 * Torque limit and anti-windup (tt_outer_params): u is clipped to u_max, and the increment is
 * always computed from the saturated torque actually applied (u_last feeds the torque filter),
 * so the law never accumulates a torque it cannot deliver. With anti_windup, e0_i is held on a
 * saturated axis when it would drive u_i further into saturation (du_i/de0_i < 0, as in SMC).
 *
 * Telemetry: out->v = Omega_dot_f - J^-1 u_f [rad/s^2], the sensor-based estimate of the
 * acceleration the torque does not explain (f plus disturbance, filtered); u = J (nu - v).
 * out->th1_hat = out->th2_hat = out->r = out->theta_norm = 0.
 */
#ifndef TILTRI_TT_INDI_H
#define TILTRI_TT_INDI_H

#include "tiltri/tt_params.h"
#include "tiltri/flight/tt_outer.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_TABLE_tt_indi_params(PARAM, MEMBER)                                                              \
    MEMBER(S, tt_outer_params, outer, 1, 1, "", "J (also G^-1), k0, k1, k2, u_max, anti_windup")            \
    PARAM(S, tt_real, cutoff_hz, 1, 1, "Hz", (30), 0, TT_INF, TT_HI_OPEN, "control.indi.filter_cutoff_hz",  \
      "-3 dB frequency of the rate and torque low-pass; 0 or >= 1/(2 dt): none")
TT_STRUCT(tt_indi_params);

typedef struct {
    tt_real e0[3];        /* e0 = integral of e1, (13)                              [rad s]   */
    tt_real om_w1[3];     /* rate filter delay element w[n-1] per axis              [rad/s]   */
    tt_real om_w2[3];     /* rate filter delay element w[n-2] per axis              [rad/s]   */
    tt_real u_w1[3];      /* torque filter delay element w[n-1] per axis            [N m]     */
    tt_real u_w2[3];      /* torque filter delay element w[n-2] per axis            [N m]     */
    tt_real om_f_prev[3]; /* filtered rate at the previous sample                   [rad/s]   */
    tt_real u_last[3];    /* last valid (saturated, applied) torque                 [N m]     */
    tt_real primed;       /* 1 once a previous sample exists, 0 after reset         [-]       */
} tt_indi_state;

/* Validate params: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the first rejected
 * member ("cutoff_hz": negative or not finite; "outer.J", ...). */
tt_status tt_indi_check(const tt_indi_params *p, const char **field);

/* Validate params (tt_indi_check); on success set *s to the initial state. */
tt_status tt_indi_init(const tt_indi_params *p, tt_indi_state *s);

/* Back to the initial state (every member 0; p assumed validated). */
void tt_indi_reset(const tt_indi_params *p, tt_indi_state *s);

/* One sample at step dt [s] (sample rate 1/dt): torque from the measurement and the filter
 * states, then the filters and e0 advanced. On any error the state is left untouched and
 * out->u holds the last valid torque. */
tt_status tt_indi_step(const tt_indi_params *p, tt_indi_state *s, const tt_meas *m, const tt_ref *ref,
                       tt_real dt, tt_output *out);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_INDI_H */

/*
 * tt_stsmc.h - fixed-gain super-twisting sliding-mode control on the paper's rate error e2.
 *
 * Same outer loop as RASTC (tt_outer_eval: e1, e0, x2c of (13), e2 = Omega - x2c, x2c_dot,
 * f of (4), R^-T e1), sliding variable s = e2, and per axis i (componentwise: each axis has
 * its own |e2_i|^(1/2) and sign(e2_i), unlike RASTC's chi of (25), which uses the Euclidean
 * norm of the vector e2):
 *
 *   v_i     = k1_i |e2_i|^(1/2) sign(e2_i) + z_i                          [rad/s^2]
 *   z_i'    = k2_i sign(e2_i),  sign(0) = 0,  z(0) = 0                     [rad/s^3]
 *   u_i     = J_i (x2c_dot_i - f_i - outer.k2_i e2_i - (R^-T e1)_i - v_i)  [N m]
 *
 * outer.k2 is the linear term on e2 (as in RASTC and SMC). The torque of sample n uses z(n)
 * and e0(n); both then advance by one explicit Euler step of dt. u is clipped by
 * tt_saturate(&outer); with outer.anti_windup = 1 a saturated axis holds z_i (du_i/dz_i = -J_i)
 * and e0_i (du_i/de0_i < 0) when their update would push it further into saturation.
 *
 * Closed loop: with Omega_dot = f + J^-1 u + d, e2' = -outer.k2 e2 - R^-T e1 - v + d, i.e.
 * per axis the super-twisting form s' = -k1 |s|^(1/2) sign(s) + w, w' = -k2 sign(s) + d'
 * (w = d - z) plus the linear terms.
 *
 * Gains. For a perturbation with |d'| <= L [rad/s^3] the sufficient condition of
 * A. Levant, "Sliding order and sliding accuracy in sliding mode control", Int. J. Control
 * 58(6), 1993 (restated in Levant, "Robust exact differentiation via sliding mode technique",
 * Automatica 34(3), 1998, with alpha = k2, lambda = k1, C = L) is
 *
 *   k2 > L   and   k1^2 >= 4 L (k2 + L) / (k2 - L),
 *
 * checked by tt_stsmc_levant_ok(). It is conservative; J. A. Moreno and M. Osorio, "Strict
 * Lyapunov functions for the super-twisting algorithm", IEEE Trans. Autom. Control 57(4),
 * 2012, prove finite-time convergence with a quadratic strict Lyapunov function and give
 * less conservative regions (their condition is not coded here). The common practical choice
 * k1 = 1.5 L^(1/2), k2 = 1.1 L (Levant 1998) does NOT meet the sufficient condition above;
 * it is known to work by simulation. Under sampling with step dt the attained accuracy is
 * |s| = O(dt^2) (Levant 1993; test_stsmc measures the constant for its example).
 *
 * Telemetry (tt_output): e1 = Z - y_d [rad], e2 = Omega - x2c [rad/s], v = the super-twisting
 * term above [rad/s^2]; th1_hat, th2_hat, r, theta_norm = 0.
 */
#ifndef TILTRI_TT_STSMC_H
#define TILTRI_TT_STSMC_H

#include "tiltri/tt_params.h"
#include "tiltri/flight/tt_outer.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_TABLE_tt_stsmc_params(PARAM, MEMBER)                                                                 \
    MEMBER(S, tt_outer_params, outer, 1, 1, "", "J, k0, k1 (x2c), k2 (linear term on e2), u_max, anti_windup")  \
    PARAM(V, tt_real, k1, 3, 1, "rad^(1/2)/s^(3/2)", (8, 8, 8), 0, TT_INF, TT_OPEN, "control.stsmc.k1",         \
      "gain on |e2|^(1/2) sign(e2)")                                                                            \
    PARAM(V, tt_real, k2, 3, 1, "rad/s^3", (10, 10, 10), 0, TT_INF, TT_OPEN, "control.stsmc.k2",                \
      "gain of z' = k2 sign(e2)")
TT_STRUCT(tt_stsmc_params);

typedef struct {
    tt_real e0[3];     /* integral of e1, (13)                              [rad s]   */
    tt_real z[3];      /* super-twisting integral term                      [rad/s^2] */
    tt_real u_last[3]; /* last valid torque, held when a step fails         [N m]     */
} tt_stsmc_state;

/* Validate params: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member
 * ("outer.J", "outer.k1", ..., "k1", "k2"). */
tt_status tt_stsmc_check(const tt_stsmc_params *p, const char **field);
/* Validate params (tt_stsmc_check); on success set *s to the initial state (all zero). */
tt_status tt_stsmc_init(const tt_stsmc_params *p, tt_stsmc_state *s);
/* Back to the initial state. */
void tt_stsmc_reset(const tt_stsmc_params *p, tt_stsmc_state *s);
/* One sample of dt [s]. Errors: TT_ERR_NULL, TT_ERR_DT, TT_ERR_INPUT_NONFINITE, TT_ERR_SINGULAR
 * (gimbal lock, from tt_outer_eval), TT_ERR_OUTPUT_NONFINITE. On any error the state is
 * untouched and out->u holds the last valid torque. */
tt_status tt_stsmc_step(const tt_stsmc_params *p, tt_stsmc_state *s, const tt_meas *m,
                        const tt_ref *ref, tt_real dt, tt_output *out);

/* The scalar super-twisting step the law runs on each axis: *v = k1 |s|^(1/2) sign(s) + z,
 * *z_next = z + dt k2 sign(s) (explicit Euler), sign(0) = 0. Exposed for tests. */
void tt_stsmc_twist(tt_real k1, tt_real k2, tt_real s, tt_real z, tt_real dt, tt_real *v, tt_real *z_next);

/* 1 when (k1, k2) meet Levant's sufficient condition above for |d'| <= L (L >= 0), else 0. */
int tt_stsmc_levant_ok(tt_real k1, tt_real k2, tt_real L);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_STSMC_H */

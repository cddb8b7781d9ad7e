/*
 * tt_astsmc.h - adaptive-gain super-twisting sliding-mode control (ASTSMC) of Y. Shtessel,
 * M. Taleb, F. Plestan, "A novel adaptive-gain supertwisting sliding mode controller:
 * methodology and application", Automatica 48(5) (2012), on the sliding variable s = e2 of the
 * paper's outer loop (errors (11)-(14), tt_outer_eval):
 *
 *   v_i     = alpha_i |e2_i|^(1/2) sign(e2_i) + z_i,        z_i_dot = beta_i sign(e2_i),
 *   u       = J (x2c_dot - f - k2 e2 - R^-T e1 - v),        sign(0) = 0,
 *
 * applied componentwise: each axis i is a scalar super-twisting algorithm on e2_i with its own
 * gain alpha_i and integral z_i (the constants below are shared by the three axes). Gain law of
 * the cited paper, per axis:
 *
 *   alpha_i_dot = omega1 sqrt(gamma1/2) sign(|e2_i| - mu)   while alpha_i > alpha_m,
 *               = eta                                       while alpha_i <= alpha_m,
 *   beta_i      = 2 eps alpha_i + lambda + 4 eps^2          (algebraic in alpha_i).
 *
 * So the gain rises while the axis is outside the sliding band |e2_i| <= mu and falls inside it:
 * it settles at the smallest value that holds the band against the present disturbance, instead
 * of the worst-case gain a fixed-gain super-twisting needs. Discretisation: explicit Euler with the
 * derivatives at the current sample; an Euler step that would take alpha_i from above alpha_m to
 * below it ends at alpha_m, so alpha_i >= alpha_m > 0 always (alpha_0 >= alpha_m is required).
 *
 * Units (e2 in rad/s, v and z in rad/s^2): alpha, alpha_m and eps in rad^(1/2)/s^(3/2); beta and
 * lambda in rad/s^3; the adaptation rate omega1 sqrt(gamma1/2) and eta in rad^(1/2)/s^(5/2).
 *
 * Torque limit and anti-windup (tt_outer_params): u is clipped to u_max; with anti_windup, on a
 * saturated axis i the integral e0_i, the super-twisting integral z_i and an increase of alpha_i
 * are held whenever they would drive u_i further into saturation (du_i/de0_i < 0,
 * du_i/dz_i = -J_i, du_i/dalpha_i = -J_i |e2_i|^(1/2) sign(e2_i)); a decrease of alpha_i is never held.
 *
 * Use: tt_astsmc_init() once (validates params and sets the initial state), tt_astsmc_step() each
 * sample, tt_astsmc_reset() to restart from the initial state.
 */
#ifndef TILTRI_TT_ASTSMC_H
#define TILTRI_TT_ASTSMC_H

#include "tiltri/tt_params.h"
#include "tiltri/flight/tt_outer.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_TABLE_tt_astsmc_params(PARAM, MEMBER)                                                                 \
    MEMBER(S, tt_outer_params, outer, 1, 1, "", "J, k0, k1, k2, u_max, anti_windup shared with the other laws")  \
    PARAM(S, tt_real, alpha_0, 1, 1, "rad^(1/2)/s^(3/2)", (0.5), 0, TT_INF, TT_OPEN,                             \
      "control.astsmc.initial_gain", "initial gain alpha_i(0) >= alpha_m, every axis")                           \
    PARAM(S, tt_real, omega1, 1, 1, "rad^(1/2)/s^(5/2)", (20), 0, TT_INF, TT_OPEN, "control.astsmc.omega1",      \
      "with gamma1, the rate of alpha's rise and fall, |alpha_dot| = omega1 sqrt(gamma1/2) outside the floor")   \
    PARAM(S, tt_real, gamma1, 1, 1, "-", (2), 0, TT_INF, TT_OPEN, "control.astsmc.gamma1",                       \
      "Lyapunov weight of the gain error; enters only through sqrt(gamma1/2)")                                   \
    PARAM(S, tt_real, mu, 1, 1, "rad/s", (0.01), 0, TT_INF, TT_OPEN, "control.astsmc.band_rad_s",                \
      "half-width of the sliding band |e2_i| <= mu the gain adapts to")                                          \
    PARAM(S, tt_real, alpha_m, 1, 1, "rad^(1/2)/s^(3/2)", (0.05), 0, TT_INF, TT_OPEN,                            \
      "control.astsmc.gain_floor", "floor of the gain alpha_m; at or below it alpha rises at eta")               \
    PARAM(S, tt_real, eta, 1, 1, "rad^(1/2)/s^(5/2)", (1), 0, TT_INF, TT_OPEN, "control.astsmc.floor_rate",      \
      "rate at which alpha leaves the floor alpha_m")                                                            \
    PARAM(S, tt_real, eps, 1, 1, "rad^(1/2)/s^(3/2)", (0.5), 0, TT_INF, TT_OPEN, "control.astsmc.eps",           \
      "couples beta to alpha, beta = 2 eps alpha + lambda + 4 eps^2")                                            \
    PARAM(S, tt_real, lambda, 1, 1, "rad/s^3", (0.5), 0, TT_INF, TT_OPEN, "control.astsmc.lambda",               \
      "offset of beta over 2 eps alpha + 4 eps^2")
TT_STRUCT(tt_astsmc_params);

typedef struct {
    tt_real e0[3];     /* e0 = integral of e1, (13)                                      [rad s] */
    tt_real z[3];      /* super-twisting integral z_i                                  [rad/s^2] */
    tt_real alpha[3];  /* adaptive gain alpha_i                              [rad^(1/2)/s^(3/2)] */
    tt_real u_last[3]; /* last valid torque, held when a step fails                        [N m] */
} tt_astsmc_state;

/* Validate params: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the first rejected
 * member ("omega1", "alpha_0", "outer.k1", ...). alpha_0 must be finite and >= alpha_m. */
tt_status tt_astsmc_check(const tt_astsmc_params *p, const char **field);

/* Validate params (tt_astsmc_check); on success set *s to the initial state. */
tt_status tt_astsmc_init(const tt_astsmc_params *p, tt_astsmc_state *s);

/* Back to the initial state of p (p assumed validated): e0 = z = 0, alpha_i = alpha_0, u_last = 0. */
void tt_astsmc_reset(const tt_astsmc_params *p, tt_astsmc_state *s);

/* One sample: torque from the current state, then one explicit Euler step of dt [s] of e0, z and
 * alpha. Telemetry: out->v = v [rad/s^2]; out->th1_hat = the largest alpha_i [rad^(1/2)/s^(3/2)] and
 * out->th2_hat = its beta [rad/s^3], both before the update; out->r = out->theta_norm = 0.
 * On any error the state is left untouched and out->u holds the last valid torque. */
tt_status tt_astsmc_step(const tt_astsmc_params *p, tt_astsmc_state *s, const tt_meas *m,
                         const tt_ref *ref, tt_real dt, tt_output *out);

/* The scalar algorithm of one axis, used by tt_astsmc_step and exposed for tests. */
/* v = alpha |s|^(1/2) sign(s) + z                                                  [rad/s^2] */
tt_real tt_astsmc_v(tt_real alpha, tt_real z, tt_real s);
/* beta = 2 eps alpha + lambda + 4 eps^2                                            [rad/s^3] */
tt_real tt_astsmc_beta(const tt_astsmc_params *p, tt_real alpha);
/* One Euler step of dt [s] of *alpha and *z at sliding variable s [rad/s]: z += dt beta(alpha)
 * sign(s) unless hold_z; alpha += dt alpha_dot (floored at alpha_m, see above), except that an
 * increase is dropped when hold_alpha_up. */
void tt_astsmc_advance(const tt_astsmc_params *p, tt_real s, tt_real dt, int hold_z, int hold_alpha_up,
                       tt_real *alpha, tt_real *z);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_ASTSMC_H */

/*
 * tt_outer.h - the attitude (outer) loop shared by every law in the paper:
 * errors (11)-(14), the virtual rate command x2c (13), its exact time
 * derivative, and the model terms f (4) and R^-T e1 used by the inner loop.
 */
#ifndef TILTRI_TT_OUTER_H
#define TILTRI_TT_OUTER_H

#include "tiltri/tt_params.h"
#include "tiltri/tt_check.h"
#include "tiltri/tt_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Gains and model shared by the laws. Diagonal matrices are stored as their diagonals. */
#define TT_TABLE_tt_outer_params(PARAM, MEMBER)                                                                         \
    PARAM(V, tt_real, J, 3, 1, "kg m^2", (1), 0, TT_INF, TT_OPEN, "control.model_inertia_kg_m2",                        \
      "model inertia diag(J); defaults to vehicle.inertia_kg_m2")                                                       \
    PARAM(V, tt_real, k0, 3, 1, "1/s^2", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "control.integral_gain_1_s2",                         \
      "integral gain k0 on e0, (13)")                                                                                   \
    PARAM(V, tt_real, k1, 3, 1, "1/s", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "control.attitude_gain_1_s",                            \
      "proportional gain k1 on e1, (13)")                                                                               \
    PARAM(V, tt_real, k2, 3, 1, "1/s", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "control.rate_gain_1_s",                                \
      "rate-error gain k2 on e2, (24)")                                                                                 \
    PARAM(V, tt_real, u_max, 3, 1, "N m", (0), 0, TT_INF, TT_HI_OPEN, "control.torque_limit_n_m",                       \
      "torque limit per axis, |u_i| <= u_max_i; 0 (the key absent): no limit")                                          \
    PARAM(S, int, anti_windup, 1, 1, "-", (1), 0, 1, TT_CLOSED, "control.anti_windup",                                  \
      "1: while an axis saturates, integral and adaptive states that would drive it further into saturation are held")
TT_STRUCT(tt_outer_params);

/* Everything the inner loop needs from the outer loop at one sample. */
typedef struct {
    tt_real e1[3];      /* Z - y_d                               [rad]     */
    tt_real e2[3];      /* Omega - x2c                           [rad/s]   */
    tt_real x2c_dot[3]; /* exact d/dt of x2c (chain rule)        [rad/s^2] */
    tt_real f[3];       /* -J^-1 (Omega x J Omega), (4)          [rad/s^2] */
    tt_real g[3];       /* g = J^-1, diagonal, (4)               [1/(kg m^2)] */
    tt_real RinvT_e1[3];/* R^-T e1 (docs/model.md D2)                   [rad]     */
} tt_outer_terms;

/* The checks every law makes before it computes: TT_ERR_DT for dt <= 0 or non-finite,
 * TT_ERR_INPUT_NONFINITE for NaN/Inf in the measurement or the reference, else TT_OK. */
tt_status tt_inputs_check(const tt_meas *m, const tt_ref *ref, tt_real dt);

/* On a failed step: the output holds the last valid torque. */
static inline void tt_hold(const tt_real u_last[3], tt_output *out)
{
    out->u[0] = u_last[0];
    out->u[1] = u_last[1];
    out->u[2] = u_last[2];
}

/* Check the shared gains: J, k0, k1, k2 positive and finite, u_max >= 0, anti_windup 0/1.
 * On TT_ERR_PARAM, *field (when field is not NULL) names the rejected member, e.g. "outer.k1". */
tt_status tt_outer_params_check(const tt_outer_params *p, const char **field);

/* Evaluate the outer loop at one sample, given the integral e0 [rad s].
 * Returns TT_ERR_SINGULAR at gimbal lock (|cos theta| < TT_GIMBAL_COS_MIN). */
tt_status tt_outer_eval(const tt_outer_params *p, const tt_real e0[3], const tt_meas *m,
                        const tt_ref *ref, tt_outer_terms *o);

/* Clip u to the limits of p. sat[i] is +1 / -1 where axis i hit its upper / lower limit,
 * 0 elsewhere. Returns 1 when any axis saturated. */
int tt_saturate(const tt_outer_params *p, tt_real u[3], int sat[3]);

/* sign(x) with sign(0) = 0, as every sliding-mode law here uses it. */
static inline tt_real tt_sign(tt_real x) { return x > 0 ? TT_R(1.0) : (x < 0 ? TT_R(-1.0) : TT_R(0.0)); }

/* Anti-windup test: 1 when a state change whose effect on u_i has the sign of
 * du_sign drives the saturated axis i further into saturation. */
static inline int tt_winds_up(const int sat[3], int i, tt_real du_sign)
{
    return (sat[i] > 0 && du_sign > 0) || (sat[i] < 0 && du_sign < 0);
}

/* 1 when the three values are finite and positive: the check of a vector of gains. */
int tt_positive3(const tt_real v[3]);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_OUTER_H */

/*
 * tt_types.h - the signals exchanged between a flight stack and a controller.
 *
 * Frames: Z = [phi, theta, psi] are roll, pitch, yaw Euler angles (ZYX);
 * Omega is the body angular rate [p, q, r] in the body frame; Omega = R(Z) Z_dot,
 * R of eq. (2). Torques are body-frame moments about the centre of gravity.
 */
#ifndef TILTRI_TT_TYPES_H
#define TILTRI_TT_TYPES_H

#include "tiltri/tt_config.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What the attitude estimator provides each sample. */
typedef struct {
    tt_real Z[3];     /* attitude [phi, theta, psi]            [rad]   */
    tt_real Omega[3]; /* body angular rate [p, q, r]            [rad/s] */
} tt_meas;

/* What the guidance layer commands each sample. */
typedef struct {
    tt_real yd[3];      /* commanded attitude y_d                [rad]     */
    tt_real yd_dot[3];  /* its first time derivative             [rad/s]   */
    tt_real yd_ddot[3]; /* its second time derivative            [rad/s^2] */
} tt_ref;

/* What a controller step returns. Only u is needed in flight; the rest is
 * telemetry for logging and analysis. */
typedef struct {
    tt_real u[3];    /* commanded body torque u                 [N m]     */
    tt_real e1[3];   /* attitude error e1 = Z - y_d, (11)       [rad]     */
    tt_real e2[3];   /* rate error e2 = Omega - x2c, (13)       [rad/s]   */
    tt_real v[3];    /* robust term: super-twisting v (24), or the SMC switching term [rad/s^2] */
    tt_real th1_hat; /* adaptive super-twisting gain, (26)      [-]       */
    tt_real th2_hat; /* second gain, algebraic in th1_hat       [-]       */
    tt_real r;       /* dynamic signal r, (16); mixes rad^2 and (rad/s)^2, so unitless [-] */
    tt_real theta_norm; /* Frobenius norm of the NN weights Theta_hat  [N m]     */
} tt_output;

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_TYPES_H */

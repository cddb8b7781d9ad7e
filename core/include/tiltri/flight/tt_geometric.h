/*
 * tt_geometric.h - geometric attitude tracking on SO(3): the attitude part of
 * T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on SE(3)",
 * IEEE Conference on Decision and Control, 2010, eqs. (10), (11) and (16).
 *
 * The errors are taken on rotation matrices, not Euler angles: with R = R(Z) and Rd = R(y_d)
 * the body-to-NED rotations of the ZYX angles (R = Rz(psi) Ry(theta) Rx(phi)),
 *
 *   Omega_d     = W(y_d) y_d'                            W: Euler rates -> body rates, (2)
 *   Omega_d'    = W(y_d) y_d'' + W'(y_d, y_d') y_d'
 *   e_R         = 1/2 vee(Rd^T R - R^T Rd)                                      (10)  [-]
 *   e_Omega     = Omega - R^T Rd Omega_d                                        (11)  [rad/s]
 *   u = M       = -K_R e_R - K_Omega e_Omega + Omega x J Omega
 *                 - J (hat(Omega) R^T Rd Omega_d - R^T Rd Omega_d')             (16)  [N m]
 *
 * with K_R = diag(k_R), K_Omega = diag(k_Omega) (the paper's scalars, one per axis here). The
 * error function 1/2 tr(I - Rd^T R) decreases along the closed loop from any attitude error
 * below 180 deg (Lee et al., Proposition 1: almost global, exponential where the error function
 * is below 2): no Euler-angle singularity enters the law, only the reference's W(y_d). The law
 * has no integral term, so a constant disturbance torque d leaves an error of about |d| / k_R.
 * u is clipped by tt_saturate(&outer); outer.k0, k1, k2 are not used.
 *
 * Telemetry (tt_output): e1 = Z - y_d [rad] (the Euler error every law reports), e2 = e_Omega
 * [rad/s], v = e_R [-]; th1_hat, th2_hat, r, theta_norm = 0.
 */
#ifndef TILTRI_TT_GEOMETRIC_H
#define TILTRI_TT_GEOMETRIC_H

#include "tiltri/tt_params.h"
#include "tiltri/flight/tt_outer.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Defaults (hand-set, not tuned): natural frequency 20 rad/s and damping 0.9 on the paper's
 * J = diag(0.1, 0.2, 0.1), K_R = 400 J, K_Omega = 36 J. Without an integral term the law needs
 * that stiffness against the paper's uncertainty Lambda = -2 Z sin t (2 N m/rad): at 5 rad/s
 * (K_R = 25 J) the paper scenario diverges, at 20 rad/s its ISE is 21 deg^2 s. */
#define TT_TABLE_tt_geometric_params(PARAM, MEMBER)                                                        \
    MEMBER(S, tt_outer_params, outer, 1, 1, "", "J [kg m^2], u_max [N m], anti_windup read; k0, k1, k2 unused") \
    PARAM(V, tt_real, k_R, 3, 1, "N m/rad", (40, 80, 40), 0, TT_INF, TT_OPEN, "control.geometric.k_r_n_m_rad", \
          "attitude gain K_R = diag(k_R) on e_R, (16)")                                                   \
    PARAM(V, tt_real, k_Omega, 3, 1, "N m s/rad", (3.6, 7.2, 3.6), 0, TT_INF, TT_OPEN,                          \
          "control.geometric.k_omega_n_m_s_rad", "rate gain K_Omega = diag(k_Omega) on e_Omega, (16)")
TT_STRUCT(tt_geometric_params);

#define TT_TABLE_tt_geometric_state(PARAM, MEMBER) \
    MEMBER(V, tt_real, u_last, 3, 1, "N m", "last valid torque, held when a step fails")
TT_STRUCT(tt_geometric_state);

/* Validate params: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member
 * ("outer.J", ..., "k_R", "k_Omega"). */
tt_status tt_geometric_check(const tt_geometric_params *p, const char **field);
/* Validate params (tt_geometric_check); on success set *s to the initial state. */
tt_status tt_geometric_init(const tt_geometric_params *p, tt_geometric_state *s);
/* Back to the initial state (no torque held). */
void tt_geometric_reset(const tt_geometric_params *p, tt_geometric_state *s);
/* One sample of dt [s] (the law has no dynamics; dt is checked as every law's). Errors:
 * TT_ERR_NULL, TT_ERR_DT, TT_ERR_INPUT_NONFINITE, TT_ERR_OUTPUT_NONFINITE; on any error the
 * state is untouched and out->u holds the last valid torque. */
tt_status tt_geometric_step(const tt_geometric_params *p, tt_geometric_state *s, const tt_meas *m,
                            const tt_ref *ref, tt_real dt, tt_output *out);

/* R(Z) = Rz(psi) Ry(theta) Rx(phi), body to NED, row-major. Exposed for tests. */
void tt_geometric_rotation(const tt_real Z[3], tt_real R[3][3]);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_GEOMETRIC_H */

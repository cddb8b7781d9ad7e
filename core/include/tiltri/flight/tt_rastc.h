/*
 * tt_rastc.h - NN-based robust adaptive super-twisting fault-tolerant control
 * (RASTC), Chao, Bai, Wang, Yin, The Aeronautical Journal (2024), eqs (11)-(27),
 * with the resolutions of docs/model.md (th2_hat algebraic, R^-T e1 cross term,
 * Phi evaluated at Z_N = [Z + Omega; e2; r]).
 *
 * With cuc = 0 the same code is the paper's "RASTC without CUC" baseline:
 * (24) without -Theta_hat^T Phi and -(1/4) g e2, and no weight law (27).
 *
 * Use: tt_rastc_init() once (validates params and sets the initial state),
 * tt_rastc_step() each sample, tt_rastc_reset() to restart from the initial state.
 */
#ifndef TILTRI_TT_RASTC_H
#define TILTRI_TT_RASTC_H

#include "tiltri/tt_params.h"
#include "tiltri/flight/tt_outer.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_RBF_MAX_NODES 16 /* capacity of the hidden layer                  */
#define TT_RBF_INPUTS 7     /* Z_N = [Z + Omega (3); e2 (3); r (1)], docs/model.md D3 */

/* Numerical floors that keep the law out of work and arithmetic that cannot change its
 * result: an activation exp(arg) with arg <= TT_PHI_LOG_MIN (4.2e-18: below the resolution of
 * either precision next to the O(1) terms it is added to) is 0 without calling exp(), and a
 * weight below TT_WEIGHT_FLUSH [N m] is 0, so that no product is a subnormal number (slow on
 * x86 and on some FPUs). |e2|^2 is formed directly only for max|e2_i| inside
 * (TT_CHI_DIRECT_MIN, TT_CHI_DIRECT_MAX) [rad/s], scaled outside. */
#define TT_PHI_LOG_MIN TT_R(-40.0) /* exp(-40) = 4.2e-18 */
#ifdef TT_SINGLE_PRECISION
#define TT_WEIGHT_FLUSH TT_R(1e-18)
#define TT_CHI_DIRECT_MIN TT_R(1e-15)
#define TT_CHI_DIRECT_MAX TT_R(1e15)
#else
#define TT_WEIGHT_FLUSH TT_R(1e-150)
#define TT_CHI_DIRECT_MIN TT_R(1e-120)
#define TT_CHI_DIRECT_MAX TT_R(1e120)
#endif

#define TT_TABLE_tt_rastc_params(PARAM, MEMBER)                                                                  \
    MEMBER(S, tt_outer_params, outer, 1, 1, "", "J, k0, k1, k2 shared with the baselines")                       \
    /* super-twisting (25)-(26) */                                                                               \
    PARAM(S, tt_real, ups1, 1, 1, "-", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "control.super_twisting.upsilon1",               \
      "upsilon1 > 0, gain on e2/|e2|^(1/2)")                                                                     \
    PARAM(S, tt_real, ups2, 1, 1, "-", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "control.super_twisting.upsilon2",               \
      "upsilon2 > 0, gain on e2")                                                                                \
    PARAM(S, tt_real, kappa, 1, 1, "-", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "control.super_twisting.kappa",                 \
      "kappa > 0 in (26)")                                                                                       \
    PARAM(S, tt_real, eps1, 1, 1, "-", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "control.super_twisting.epsilon1",               \
      "epsilon1 > 0 in (26)")                                                                                    \
    PARAM(S, tt_real, gamma_th1, 1, 1, "1/s", (TT_REQUIRED), 0, TT_INF, TT_HI_OPEN,                                        \
      "control.super_twisting.gain_leakage_1_s", "leakage gamma_theta1 >= 0 of th1_hat, (26)")                   \
    PARAM(S, tt_real, th1_0, 1, 1, "-", (0), 0, TT_INF, TT_HI_OPEN, "control.super_twisting.initial_gain",       \
      "th1_hat(0) >= 0")                                                                                         \
    /* RBF network (22)-(23), (27) */                                                                            \
    PARAM(S, int, n_nodes, 1, 1, "-", (1), 1, TT_RBF_MAX_NODES, TT_CLOSED, "",                                   \
      "hidden nodes: the number of control.rbf.centers")                                                         \
    PARAM(V, tt_real, mu, TT_RBF_MAX_NODES, 1, "-", (0), -TT_INF, TT_INF, TT_OPEN, "",                           \
      "scalar centre of node j on all 7 inputs: control.rbf.centers")                                            \
    PARAM(S, tt_real, sigma, 1, 1, "-", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "control.rbf.width", "Gaussian width > 0")      \
    PARAM(S, tt_real, Gamma_Theta, 1, 1, "-", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "control.rbf.learning_rate",              \
      "learning rate Gamma_Theta > 0, (27)")                                                                     \
    PARAM(S, tt_real, lambda_Theta, 1, 1, "-", (TT_REQUIRED), 0, TT_INF, TT_HI_OPEN, "control.rbf.weight_leakage",         \
      "sigma-modification leakage >= 0, (27)")                                                                   \
    PARAM(A, tt_real, Theta0, TT_RBF_MAX_NODES, 3, "N m", (0), -TT_INF, TT_INF, TT_OPEN, "",                     \
      "Theta_hat(0): control.rbf.initial_weight in every element")                                               \
    /* dynamic signal (16) */                                                                                    \
    PARAM(S, tt_real, gamma0, 1, 1, "1/s", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "control.dynamic_signal.decay_1_s",          \
      "decay rate gamma0 > 0")                                                                                   \
    PARAM(S, tt_real, r0, 1, 1, "-", (TT_REQUIRED), 0, TT_INF, TT_HI_OPEN, "control.dynamic_signal.initial", "r(0) >= 0")  \
    PARAM(S, int, cuc, 1, 1, "-", (1), 0, 1, TT_CLOSED, "",                                                      \
      "1: coupled-uncertainty compensation on (rastc); 0: off (rastc_nocuc), set by the law")
TT_STRUCT(tt_rastc_params);

#define TT_TABLE_tt_rastc_state(PARAM, MEMBER)                                            \
    MEMBER(V, tt_real, e0, 3, 1, "rad s", "e0 = integral of e1, (13)")                    \
    MEMBER(S, tt_real, th1_hat, 1, 1, "-", "adaptive gain, (26)")                         \
    MEMBER(V, tt_real, zint, 3, 1, "rad/s^2", "integral term of v, (24)")                 \
    MEMBER(A, tt_real, Theta_hat, TT_RBF_MAX_NODES, 3, "N m", "NN weights, (27)")         \
    MEMBER(S, tt_real, r, 1, 1, "-", "dynamic signal, (16)")                              \
    MEMBER(V, tt_real, u_last, 3, 1, "N m", "last valid torque, held when a step fails")
TT_STRUCT(tt_rastc_state);

/* Validate params: TT_OK, or TT_ERR_PARAM with *field (when field is not NULL) naming the
 * first rejected member ("kappa", "outer.k1", ...). */
tt_status tt_rastc_check(const tt_rastc_params *p, const char **field);

/* Validate params (tt_rastc_check); on success set *s to the initial state. */
tt_status tt_rastc_init(const tt_rastc_params *p, tt_rastc_state *s);

/* Back to the initial state of p (p assumed validated by tt_rastc_init). */
void tt_rastc_reset(const tt_rastc_params *p, tt_rastc_state *s);

/* One sample: compute the torque from the current state, then advance the
 * controller states by one explicit Euler step of dt [s].
 * On any error the state is left untouched and out->u holds the last valid torque. */
tt_status tt_rastc_step(const tt_rastc_params *p, tt_rastc_state *s, const tt_meas *m,
                        const tt_ref *ref, tt_real dt, tt_output *out);

/* Gaussian activations Phi_j(Z_N), (23), j = 0..n_nodes-1. Exposed for tests. */
void tt_rbf_phi(const tt_rastc_params *p, const tt_real zn[TT_RBF_INPUTS], tt_real phi[TT_RBF_MAX_NODES]);

/* chi1, chi2 of (25) with the Euclidean norm of e2; both 0 at e2 = 0.
 * Scaled so that neither |e2|^2 underflows nor overflows. Exposed for tests. */
void tt_st_chi(tt_real ups1, tt_real ups2, const tt_real e2[3], tt_real chi1[3], tt_real chi2[3]);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_RASTC_H */

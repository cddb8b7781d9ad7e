/*
 * tt_plant.h - the simulated tilt tri-rotor attitude dynamics, eqs (1)-(5) and
 * (66)-(68) of Chao et al. (2024), with the unmodeled dynamics of docs/model.md V:
 *
 *   tau       = K_u u + tau_f                                   (3) actuator faults
 *   J Omega_dot = tau + Lambda - Omega x J Omega - d_tau         (3)
 *   Z_dot     = R(Z)^-1 Omega                                    (1)-(2)
 *   Lambda    = -c_L Z sin(w_L t) + c_z zeta (Z + Omega)         (67), coefficients as parameters
 *   d_tau_i   = offset_i + amp_i sin(freq_i t + phase_i)         (68) is one instance
 *   zeta_dot  = -a zeta + b (Z^T Z + Omega^T Omega) + F sin(w_z t)   docs/model.md V
 *
 * The plant always integrates in double, whatever tt_real is.
 */
#ifndef TILTRI_TT_PLANT_H
#define TILTRI_TT_PLANT_H

#include "tiltri/tt_params.h"
#include "tiltri/tt_config.h"
#include "tiltri/sim/tt_plant_model.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_PLANT_NX 7 /* [Z (3) rad, Omega (3) rad/s, zeta (1)] */
#define TT_FAULT_MAX_EVENTS 16 /* fault changes in flight */

#define TT_TABLE_tt_plant_params(PARAM, MEMBER)                                                                     \
    PARAM(V, double, J, 3, 1, "kg m^2", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "vehicle.inertia_kg_m2",                 \
          "J = diag(...), (66)")                                                                                    \
    PARAM(V, double, K_u, 3, 1, "-", (1), 0, 1, TT_LO_OPEN, "actuator_fault.effectiveness", "K_u from t = 0, (3)")  \
    PARAM(V, double, tau_f, 3, 1, "N m", (0), -TT_INF, TT_INF, TT_OPEN, "actuator_fault.bias_torque_n_m",           \
          "tau_f from t = 0, (3)")                                                                                  \
    /* Faults that start in flight: from fault_t[k] on, K_u and tau_f are fault_K_u[k] and                          \
     * fault_tau_f[k] (full vectors; k ascending in time). A change applies from the first plant step               \
     * that starts at or after fault_t[k]: faults are constant over a step (actuator_fault.events). */              \
    MEMBER(S, int, n_faults, 1, 1, "", "0..TT_FAULT_MAX_EVENTS")                                                    \
    MEMBER(V, double, fault_t, TT_FAULT_MAX_EVENTS, 1, "s", "onset times, increasing")                              \
    MEMBER(A, double, fault_K_u, TT_FAULT_MAX_EVENTS, 3, "-", "effectiveness from then")                            \
    MEMBER(A, double, fault_tau_f, TT_FAULT_MAX_EVENTS, 3, "N m", "additive fault from then")                       \
    /* d_tau_i = offset_i + amplitude_i sin(frequency_i t + phase_i), (68) */                                       \
    PARAM(V, double, dist_amp, 3, 1, "N m", (0), -TT_INF, TT_INF, TT_OPEN, "disturbance.amplitude_n_m",             \
          "amplitude_i")                                                                                            \
    PARAM(V, double, dist_freq, 3, 1, "rad/s", (0), 0, TT_INF, TT_HI_OPEN, "disturbance.frequency_rad_s",           \
          "frequency_i")                                                                                            \
    PARAM(V, double, dist_phase, 3, 1, "rad", (0), -TT_INF, TT_INF, TT_OPEN, "disturbance.phase_deg", "phase_i")    \
    PARAM(V, double, dist_offset, 3, 1, "N m", (0), -TT_INF, TT_INF, TT_OPEN, "disturbance.offset_n_m", "offset_i") \
    /* Lambda = -coefficient Z sin(frequency t) + zeta_coupling zeta (Z + Omega), (67) */                           \
    PARAM(S, double, lambda_coef, 1, 1, "N m/rad", (0), -TT_INF, TT_INF, TT_OPEN, "uncertainty.coefficient",        \
          "c_L, the 2 of (67)")                                                                                     \
    PARAM(S, double, lambda_freq, 1, 1, "rad/s", (1), 0, TT_INF, TT_HI_OPEN, "uncertainty.frequency_rad_s",         \
          "w_L, the 1 rad/s of sin(t) in (67)")                                                                     \
    PARAM(S, double, lambda_zeta, 1, 1, "N m s/rad", (0), -TT_INF, TT_INF, TT_OPEN,                                 \
          "uncertainty.zeta_coupling", "c_z, the gain of zeta (Z + Omega) in (67)")                                 \
    /* zeta_dot = -decay zeta + state_gain x'x + forcing_amplitude sin(forcing_frequency t) */                      \
    PARAM(S, double, zeta_decay, 1, 1, "1/s", (1), 0, TT_INF, TT_OPEN, "unmodeled_dynamics.decay_1_s", "a")         \
    PARAM(S, double, zeta_gain, 1, 1, "1/s", (0), -TT_INF, TT_INF, TT_OPEN, "unmodeled_dynamics.state_gain", "b")   \
    PARAM(S, double, zeta_forcing_amp, 1, 1, "1/s", (0), -TT_INF, TT_INF, TT_OPEN,                                  \
          "unmodeled_dynamics.forcing_amplitude", "F")                                                              \
    PARAM(S, double, zeta_forcing_freq, 1, 1, "rad/s", (0), 0, TT_INF, TT_HI_OPEN,                                  \
          "unmodeled_dynamics.forcing_frequency_rad_s", "w_z")
TT_STRUCT(tt_plant_params);

/* Time-only inputs of the plant at one instant. */
typedef struct {
    double d_tau[3];        /* disturbance torque                          [N m]    */
    double sin_lambda;      /* sin(w_L t)                                  [-]      */
    double zeta_forcing;    /* F sin(w_z t)                                [1/s]    */
} tt_plant_exo;

/* Check parameters: J > 0, K_u in (0, 1] (also in every fault change), fault times
 * increasing, zeta_decay > 0, everything finite. */
tt_status tt_plant_params_check(const tt_plant_params *p);

/* The time-only inputs at time t [s]. */
void tt_plant_exogenous(const tt_plant_params *p, double t, tt_plant_exo *e);

/* The time-only inputs on the grid t_k = k * half [s], k = 0, 1, 2, ..., for a fixed-step
 * integrator (half = h / 2 for RK4). Each of the five sinusoids, with step angle
 * theta = w half, follows the exact recurrence sin(a + theta) = 2 cos(theta) sin(a) - sin(a - theta)
 * in Reinsch's form s_{k+1} = s_k + d_{k+1}, d_{k+1} = d_k - 4 sin^2(theta/2) s_k where
 * cos(theta) >= 0 (well conditioned for the small theta of a fine grid), and in the plain form
 * otherwise; both are re-anchored on libm every TT_EXO_ANCHOR samples. The values agree with
 * sin() to the rounding of its argument w t + phase (tested), at two multiply-adds per sinusoid
 * and sample instead of a sin(). */
#define TT_EXO_ANCHOR 32
typedef struct {
    double half;        /* grid spacing                                    [s]   */
    long k;             /* index of the current sample                           */
    double coef[5];     /* 4 sin^2(theta/2) (Reinsch) or 2 cos(theta) (plain)    */
    double sh[5];       /* sin(theta/2), kept for the anchors                    */
    int reinsch[5];     /* which form                                            */
    double cur[5];      /* sin(w t_k + phase)                                    */
    double aux[5];      /* Reinsch: d_k = s_k - s_{k-1}; plain: s_{k-1}          */
} tt_plant_exo_seq;

/* Start the grid at t = 0; *e receives the inputs at t = 0. */
void tt_plant_exo_seq_init(const tt_plant_params *p, double half, tt_plant_exo_seq *q, tt_plant_exo *e);
/* Advance to the next grid time; *e receives the inputs there. */
void tt_plant_exo_seq_next(const tt_plant_params *p, tt_plant_exo_seq *q, tt_plant_exo *e);

/* The effectiveness and additive fault in force at time t [s]. */
void tt_plant_faults(const tt_plant_params *p, double t, const double **K_u, const double **tau_f);

/* dx/dt at state x with torque command u [N m] held, faults as in force at t_fault [s]. */
void tt_plant_deriv(const tt_plant_params *p, double t_fault, const tt_plant_exo *e,
                    const double x[TT_PLANT_NX], const double u[3], double dx[TT_PLANT_NX]);

/* One classic RK4 step of size h [s] from time t [s], u held.
 * e0 holds the exogenous inputs at t; on return *e1 holds them at t + h (e0 == e1 allowed).
 * Returns TT_ERR_PLANT_NONFINITE if the new state is not finite (x is still overwritten). */
tt_status tt_plant_rk4_step(const tt_plant_params *p, double t, double h, const double u[3],
                            const tt_plant_exo *e0, tt_plant_exo *e1, double x[TT_PLANT_NX]);

/* The same step with the exogenous inputs at t, t + h/2 and t + h supplied by the caller. */
tt_status tt_plant_rk4_step_exo(const tt_plant_params *p, double t, double h, const double u[3],
                                const tt_plant_exo *e0, const tt_plant_exo *em, const tt_plant_exo *e1,
                                double x[TT_PLANT_NX]);

/* The torque-level plant behind the plant interface: params tt_plant_params, input the torque
 * command u (3) [N m], work area tt_attitude_work. */
typedef struct {
    tt_plant_exo_seq seq; /* the time-only inputs on the RK4 stage grid */
    tt_plant_exo exo;     /* their values at the start of the next step */
    /* sin and cos of roll and pitch of the state the last step ended at, for the next step's
     * first stage and for the truth; used only while x[0..1] are bit for bit trig_at */
    int trig_ok;          /* 1: trig holds those of trig_at (0 after start)                [-]   */
    double trig_at[2];    /* the roll and pitch they were computed at                      [rad] */
    double trig[4];       /* sin phi, cos phi, sin theta, cos theta                        [-]   */
} tt_attitude_work;

extern const tt_plant_model tt_attitude_model;

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_PLANT_H */

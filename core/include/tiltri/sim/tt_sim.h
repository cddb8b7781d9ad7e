/*
 * tt_sim.h - the digital closed loop, the one loop of the project for every plant
 * (tt_plant_model.h): plant by fixed-step RK4, controller sampled every `substeps`
 * plant steps with zero-order hold on the plant input.
 *
 * Sample k (k = 0..n_samples) is at t_k = k * substeps * plant_dt. At each
 * sample the controller reads the plant's attitude block and the command,
 * returns u_k and advances its own states once; the actuation stage (none:
 * the plant input is u_k; the vehicle: thrust command and allocator) turns it
 * into the plant input; row k of the log is written; then the plant integrates
 * to t_{k+1} with that input held. The run stops early, with a status and the
 * time and plant state at the stop, when the controller or the actuation fails
 * or the plant state becomes non-finite.
 */
#ifndef TILTRI_TT_SIM_H
#define TILTRI_TT_SIM_H

#include "tiltri/tt_params.h"
#include "tiltri/sim/tt_command.h"
#include "tiltri/world/tt_plant.h"
#include "tiltri/sim/tt_plant_model.h"
#include "tiltri/sim/tt_sensing.h"
#include "tiltri/flight/tt_rastc.h"
#include "tiltri/flight/tt_smc.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Any controller: the laws of the core, or one supplied from outside (a Python prototype through
 * the binding, or a user's compiled law: docs/user_laws.md). The loop sets every member of *out
 * to 0 before each call, so a law may fill u alone; TT_OK, or any other status to stop the run. */
typedef tt_status (*tt_ctrl_step_fn)(const void *params, void *state, const tt_meas *m,
                                     const tt_ref *ref, tt_real dt, tt_output *out);

#define TT_TABLE_tt_controller(PARAM, MEMBER)                                                                 \
    MEMBER(S, tt_ctrl_step_fn, step, 1, 1, "", "")                                                            \
    MEMBER(S, const void *, params, 1, 1, "", "")                                                             \
    MEMBER(S, void *, state, 1, 1, "", "")                                                                    \
    MEMBER(S, const tt_real *, weights, 1, 1, "", "optional values logged each sample (NN weights), or NULL") \
    MEMBER(S, int, n_weights, 1, 1, "", "how many")
TT_STRUCT(tt_controller);

/* Fill c with the RASTC (or RASTC without CUC, by p->cuc) adapter; weights = Theta_hat. */
void tt_controller_rastc(tt_controller *c, const tt_rastc_params *p, tt_rastc_state *s);
/* Fill c with the SMC adapter; no weights. */
void tt_controller_smc(tt_controller *c, const tt_smc_params *p, tt_smc_state *s);

#define TT_TABLE_tt_sim_params(PARAM, MEMBER)                                                                                                        \
    MEMBER(S, double, plant_dt, 1, 1, "s", "RK4 step h > 0")                                                                                         \
    MEMBER(S, int, substeps, 1, 1, "", "plant steps per controller sample, >= 1")                                                                    \
    MEMBER(S, long, n_samples, 1, 1, "", "samples after t = 0; the log has n_samples + 1 rows")                                                      \
    MEMBER(S, tt_command, command, 1, 1, "", "attitude command")                                                                                     \
    MEMBER(S, int, compute_delay, 1, 1, "",                                                                                                          \
      "1: the input computed at sample k acts from sample k + 1 (one sample of computation delay; the first input acts over the first two samples)") \
    PARAM(S, double, theta_max, 1, 1, "rad", (1.5533430342749532), 0, 1.5707963267948966, TT_CLOSED,                                                 \
      "simulation.max_pitch_deg",                                                                                                                    \
      "the run stops (TT_ERR_ENVELOPE) when |pitch| reaches it, short of the Euler kinematics' singularity at 90 deg; 0: no bound")
TT_STRUCT(tt_sim_params);

/* Caller-owned output buffers; any pointer may be NULL to skip it. Row k of a signal starts
 * at ptr + k * stride (stride 0: packed, i.e. 3 for vectors, 1 for scalars, n_weights for the
 * weights); a stride that interleaves every signal in one row-major table writes a single
 * memory stream, which is faster than many. */
#define TT_TABLE_tt_log(PARAM, MEMBER)                                                                 \
    MEMBER(S, long, stride, 1, 1, "", "doubles from one row to the next; 0: packed")                   \
    MEMBER(S, double *, t, 1, 1, "s", "(rows)        sample time")                                     \
    MEMBER(S, double *, Z, 1, 1, "rad", "(rows, 3)     attitude")                                      \
    MEMBER(S, double *, Omega, 1, 1, "rad/s", "(rows, 3)     body rate")                               \
    MEMBER(S, double *, zeta, 1, 1, "-", "(rows)        unmodeled dynamics state")                     \
    MEMBER(S, double *, y_d, 1, 1, "rad", "(rows, 3)     command")                                     \
    MEMBER(S, double *, u, 1, 1, "N m", "(rows, 3)     commanded torque")                              \
    MEMBER(S, double *, e1, 1, 1, "rad", "(rows, 3)")                                                  \
    MEMBER(S, double *, e2, 1, 1, "rad/s", "(rows, 3)")                                                \
    MEMBER(S, double *, v, 1, 1, "rad/s^2", "(rows, 3)     robust term")                               \
    MEMBER(S, double *, th1_hat, 1, 1, "-", "(rows)")                                                  \
    MEMBER(S, double *, th2_hat, 1, 1, "-", "(rows)")                                                  \
    MEMBER(S, double *, r, 1, 1, "-", "(rows)        dynamic signal")                                  \
    MEMBER(S, double *, theta_norm, 1, 1, "N m", "(rows)     |Theta_hat|_F")                           \
    MEMBER(S, double *, weights, 1, 1, "", "(rows, n_weights) or NULL")                                \
    /* the plant's record (tt_plant_record) and the actuation's (tt_actuation_record) */               \
    MEMBER(S, double *, position, 1, 1, "m", "(rows, 3)  NED position")                                \
    MEMBER(S, double *, velocity, 1, 1, "m/s", "(rows, 3)  NED velocity")                              \
    MEMBER(S, double *, rotor_speed, 1, 1, "rad/s", "(rows, 3)")                                       \
    MEMBER(S, double *, tilt, 1, 1, "rad", "(rows, 3)")                                                \
    MEMBER(S, double *, thrust, 1, 1, "N", "(rows, 3)")                                                \
    MEMBER(S, double *, wrench, 1, 1, "N, N m", "(rows, 4)  [T; tau] produced")                        \
    MEMBER(S, double *, wind, 1, 1, "m/s", "(rows, 3)  the wind at the vehicle, NED")                  \
    MEMBER(S, double *, airspeed, 1, 1, "m/s", "(rows)     |v - wind|")                                 \
    MEMBER(S, double *, battery_voltage, 1, 1, "V", "(rows)     the pack's voltage")                    \
    MEMBER(S, double *, battery_current, 1, 1, "A", "(rows)     the pack's current")                    \
    MEMBER(S, double *, battery_soc, 1, 1, "-", "(rows)     its state of charge")                       \
    MEMBER(S, double *, motor_current, 1, 1, "A", "(rows, 3)  each motor's current")                    \
    MEMBER(S, double *, wrench_cmd, 1, 1, "N, N m", "(rows, 4)  [T; tau] demanded")                    \
    MEMBER(S, double *, alloc_error, 1, 1, "N, N m", "(rows, 4)  allocated - demanded")                \
    MEMBER(S, double *, saturated, 1, 1, "", "(rows)     1 when an actuator limit was active, else 0") \
    MEMBER(S, double *, position_sp, 1, 1, "m", "(rows, 3)  the flight stack's NED position set-point") \
    MEMBER(S, double *, eta_hat, 1, 1, "-", "(rows, 3)  estimated rotor effectiveness")               \
    MEMBER(S, double *, fault_flags, 1, 1, "", "(rows)     faults declared: bits 0-2 rotors, 3-5 servos") \
    MEMBER(S, double *, lost, 1, 1, "", "(rows)     axes the allocator cannot produce (tt_alloc.h bits)") \
    MEMBER(S, double *, hover_thrust, 1, 1, "N", "(rows)     the position loop's hover-thrust estimate") \
    MEMBER(S, double *, nav_position, 1, 1, "m", "(rows, 3)  the navigation filter's NED position (the stack's nav)") \
    MEMBER(S, double *, nav_velocity, 1, 1, "m/s", "(rows, 3)  its NED velocity")                     \
    MEMBER(S, double *, nav_attitude, 1, 1, "rad", "(rows, 3)  the attitude the law read from it")   \
    MEMBER(S, double *, nav_std, 1, 1, "rad; m/s; m", "(rows, 9)  its std: attitude, velocity, position") \
    MEMBER(S, double *, nav_bias, 1, 1, "m", "(rows, 4)  its sensor biases: GNSS position N, E, D, baro") \
    MEMBER(S, double *, nav_bias_std, 1, 1, "m", "(rows, 4)  their std")                               \
    MEMBER(S, double *, nav_gnss_ratio, 1, 1, "-", "(rows)     largest test ratio of the last GNSS fusion") \
    MEMBER(S, double *, nav_innov, 1, 1, "m; m/s; m; rad", "(rows, 8)  last innovations: GNSS pos (3), vel (3), baro, mag") \
    MEMBER(S, double *, nav_ratio, 1, 1, "-", "(rows, 8)  their test ratios") \
    MEMBER(S, double *, nav_status, 1, 1, "", "(rows)     the filter's status word (tt_eskf.h bits)") \
    /* the sensing stage's record (tt_sensing_record); without one, the truth */                       \
    MEMBER(S, double *, gyro, 1, 1, "rad/s", "(rows, 3)  gyro as measured")                            \
    MEMBER(S, double *, attitude_estimate, 1, 1, "rad", "(rows, 3)  attitude the law received")
TT_STRUCT(tt_log);

/* What an actuation stage reports at a sample (logged). */
#define TT_TABLE_tt_actuation_record(PARAM, MEMBER)                                              \
    MEMBER(V, double, wrench_cmd, 4, 1, "N, N m", "[T; tau] demanded of the actuators")          \
    MEMBER(V, double, alloc_error, 4, 1, "N, N m", "the allocator's achieved - demanded wrench") \
    MEMBER(S, int, saturated, 1, 1, "", "1 when an actuator limit was active")                   \
    MEMBER(V, double, position_sp, 3, 1, "m", "the flight stack's NED position set-point (NaN: free)") \
    MEMBER(V, double, eta_hat, 3, 1, "-", "estimated rotor effectiveness (1 without a flight stack)") \
    MEMBER(S, int, fault_flags, 1, 1, "", "faults declared: bits 0-2 rotors, 3-5 servos")              \
    MEMBER(S, int, lost, 1, 1, "", "demanded axes the allocator cannot produce (tt_alloc.h bits)")      \
    MEMBER(S, double, hover_thrust, 1, 1, "N", "the position loop's hover-thrust estimate (0 without)") \
    MEMBER(V, double, nav_position, 3, 1, "m", "the navigation filter's NED position (0 without the filter, nav = 0)") \
    MEMBER(V, double, nav_velocity, 3, 1, "m/s", "its NED velocity (0 without)")          \
    MEMBER(V, double, nav_attitude, 3, 1, "rad", "the attitude the law read from it (0 without)") \
    MEMBER(V, double, nav_std, 9, 1, "rad; m/s; m", "its std: attitude (3), velocity (3), position (3); 0 without") \
    MEMBER(V, double, nav_bias, 4, 1, "m", "its sensor bias estimates: GNSS position N, E, D (3), baro (1); 0 without") \
    MEMBER(V, double, nav_bias_std, 4, 1, "m", "their std (0 without)")                  \
    MEMBER(S, double, nav_gnss_ratio, 1, 1, "-", "largest test ratio of the last GNSS fusion (0 without)") \
    MEMBER(V, double, nav_innov, 8, 1, "m; m/s; m; rad",                                              \
      "the last innovation of each scalar: GNSS position N, E, D, velocity N, E, D, baro, heading (0 without)") \
    MEMBER(V, double, nav_ratio, 8, 1, "-", "their test ratios y^2 / (gate^2 S) (0 without)")       \
    MEMBER(S, int, nav_status, 1, 1, "", "the filter's status word (tt_eskf.h bits; 0 without)")
TT_STRUCT(tt_actuation_record);

/* Between the law and the plant: from the law's output and the plant state x at time t [s] to
 * the plant input (the plant's nu values). NULL in tt_sim_run: the input is the torque u. */
typedef tt_status (*tt_actuation_step_fn)(const void *params, void *state, double t, const double *x, const tt_output *out, double *input, tt_actuation_record *rec);
/* Before the law, at time t [s]: from the plant state x and the measurement m, replace the command's
 * reference ref with the flight stack's (the position loop's attitude set-point). It may also replace
 * the law's measurement (m->Z, m->Omega: the navigation filter's attitude and rate). NULL: the command
 * is the reference and the measurement the sensing stage's. */
typedef tt_status (*tt_actuation_guide_fn)(const void *params, void *state, double t, const double *x, tt_meas *m, tt_ref *ref);
#define TT_TABLE_tt_actuation(PARAM, MEMBER)            \
    MEMBER(S, tt_actuation_step_fn, step, 1, 1, "", "") \
    MEMBER(S, tt_actuation_guide_fn, guide, 1, 1, "", "the outer loops before the law, or NULL") \
    MEMBER(S, const void *, params, 1, 1, "", "")       \
    MEMBER(S, void *, state, 1, 1, "", "")
TT_STRUCT(tt_actuation);

#define TT_TABLE_tt_sim_report(PARAM, MEMBER)                                             \
    MEMBER(S, int, status, 1, 1, "", "tt_status of the run")                              \
    MEMBER(S, long, rows, 1, 1, "", "log rows written")                                   \
    MEMBER(S, double, t_stop, 1, 1, "s", "time of the last finite plant state")           \
    MEMBER(V, double, x_stop, TT_SIM_NX_MAX, 1, "", "that state (the plant's nx values)") \
    MEMBER(S, int, nonfinite, 1, 1, "",                                                   \
      "TT_ERR_PLANT_NONFINITE: bit q set when state q became NaN/Inf in the step after t_stop; 0 otherwise")
TT_STRUCT(tt_sim_report);

/* Run the closed loop of plant from state x0 (plant->model->nx values). The controller, and the
 * sensing and actuation stages when not NULL, must be initialised; the plant's work area is
 * started here. */
tt_status tt_sim_run(const tt_sim_params *sp, const tt_sim_plant *plant, const double *x0, const tt_sensing *sens,
                     const tt_controller *c, const tt_actuation *act, const tt_log *log, tt_sim_report *rep);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_SIM_H */

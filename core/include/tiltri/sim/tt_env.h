/*
 * tt_env.h - the digital loop of tt_sim_run with the law replaced by an outside agent (a
 * reinforcement-learning policy), advanced one controller sample per step, for a batch of
 * independent worlds in one call.
 *
 * A world is a plant (tt_plant_model.h) with its loop settings, an optional actuation stage and
 * its state. Each step takes one action per world: the body torque command u [N m] (3 values;
 * on the rotor-level vehicle the actuation stage turns it into rotor speed and tilt commands as
 * it does for a law), or, with TT_ENV_INPUT, the plant input itself (the plant's nu values; the
 * vehicle's [w_cmd (3) rad/s, alpha_cmd (3) rad]). The sample then runs the very function
 * tt_sim_run runs after its law (sim.c): actuation, input hold (and computation delay), the
 * plant's discrete events, substeps RK4 steps with the non-finite check. So a world stepped with
 * the torques a law commanded in tt_sim_run follows that run's trajectory exactly.
 *
 * What runs where. tt_env_step steps the worlds one after the other, each by that function.
 * tt_env_step_lanes gives the same results bit for bit (states, observations, statuses, the
 * plants' work areas) with the plants' RK4 of many worlds side by side in the batch engines'
 * SIMD lanes (tt_batch.h, tt_batch_vehicle.h; structure of arrays, no FMA, so each operation
 * rounds as in the one-world step): the worlds of tt_attitude_model in groups of TT_BATCH_LANES,
 * those of tt_vehicle_model in groups of TT_BATCH_VEHICLE_LANES, each group the next worlds (in
 * order) of its plant that share the first's plant_dt and substeps. Per sample, per world: the
 * actuation stage, the input hold and the plant's discrete events (scalar); then per substep j,
 * per world the step's start at the world's own index i = k substeps + j (its own clock: an
 * episode reset restarts one world at k = 0 while the others go on; the faults, the time-only
 * inputs, the wind), the RK4 across the lanes, per world the step's end (a world whose RK4 stage
 * angle moved beyond the polynomial's range, 2^-7 rad, takes its step again by the one-world RK4)
 * and the loop's stops (the ground, a non-finite state, the attitude envelope); then the
 * computation delay's hold and the observation. The vehicle's RK4 mode is 3 rotors without ideal
 * actuators with a given set of world terms (drag, rotor inertia, battery) and servos; a group
 * takes its worlds' most common, and a vehicle of another (or of none) takes its RK4 by the
 * one-world code inside its group. A world of any other plant model, or with another plant_dt or
 * substeps than its group's, steps by tt_env_step's code. Worlds must not share a plant work
 * area or an actuation state (each its own, as tt_env_reset starts them): the lanes run the
 * worlds' parts in another order than world by world.
 *
 * Throughput: benchmarks/bench_gym.py times the vector environment both ways (docs/gym.md).
 *
 * Observation of a world at sample k (t_k = k substeps plant_dt), tt_env_obs_size values:
 *   [0..2]   e = Z - y_d, attitude error                          [rad]
 *   [3..5]   Omega, body rate                                     [rad/s]
 *   [6..8]   y_d, commanded attitude                              [rad]
 *   [9..11]  dy_d/dt                                              [rad/s]
 *   [12..14] d2y_d/dt2                                            [rad/s^2]
 *   [15..]   the plant's states after its attitude block, x[7..nx-1] (none on the paper's plant;
 *            the vehicle's NED position m, NED velocity m/s, rotor speeds rad/s, tilts rad)
 * The unmodelled-dynamics state zeta (x[6]) is not observed.
 *
 * No allocation, no globals: the caller owns every array.
 */
#ifndef TILTRI_TT_ENV_H
#define TILTRI_TT_ENV_H

#include "tiltri/tt_params.h"
#include "tiltri/sim/tt_sim.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_ENV_OBS_ATT 15 /* observation values before the plant's extra states */

/* What an action is. */
typedef enum {
    TT_ENV_TORQUE = 0, /* body torque command u (3)                         [N m]              */
    TT_ENV_INPUT = 1   /* the plant's input (nu), past the actuation stage  [the plant's units] */
} tt_env_action;

#define TT_TABLE_tt_env_params(PARAM, MEMBER)                                                                                                        \
    MEMBER(S, const tt_sim_params *, sim, 1, 1, "",                                                                                                  \
      "plant step, substeps, command, computation delay; n_samples: the samples of an episode (the world ends at t = n_samples substeps plant_dt)")  \
    MEMBER(S, tt_sim_plant, plant, 1, 1, "",                                                                                                         \
      "this world's model, params and work area (started by tt_env_reset)")                                                                          \
    MEMBER(S, const tt_actuation *, act, 1, 1, "",                                                                                                   \
      "TT_ENV_TORQUE: the stage from torque to plant input, with this world's own state, initialised by the caller; NULL: the torque is the input")  \
    MEMBER(S, int, action, 1, 1, "", "tt_env_action")
TT_STRUCT(tt_env_params);

#define TT_TABLE_tt_env_state(PARAM, MEMBER)                                                           \
    MEMBER(S, long, k, 1, 1, "", "samples stepped since the reset")                                    \
    MEMBER(S, int, status, 1, 1, "", "tt_status of the last step: TT_OK while the world runs")         \
    MEMBER(V, double, x, TT_SIM_NX_MAX, 1, "the plant's units",                                        \
      "plant state at sample k (the plant's nx values)")                                               \
    MEMBER(V, double, input, TT_SIM_NU_MAX, 1, "", "plant input held over the last sample")            \
    MEMBER(V, double, next, TT_SIM_NU_MAX, 1, "",                                                      \
      "plant input computed at the last sample (with a computation delay it acts over the next one)")
TT_STRUCT(tt_env_state);

/* Values of an action (3, or the plant's nu with TT_ENV_INPUT) and of an observation. */
int tt_env_action_size(const tt_env_params *p);
int tt_env_obs_size(const tt_env_params *p);

/* Start a world at plant state x0 (nx values) and write its observation at t = 0 to obs.
 * Checks what tt_sim_run checks (TT_ERR_PARAM) and NULLs (TT_ERR_NULL). */
tt_status tt_env_reset(const tt_env_params *p, tt_env_state *s, const double *x0, double *obs);

/* One controller sample of worlds 0..n_worlds-1: world w takes action + w * action_stride,
 * writes its new observation to obs + w * obs_stride and its status to status[w]: TT_OK,
 * TT_ERR_OUTPUT_NONFINITE (a non-finite action), the actuation stage's error, or
 * TT_ERR_PLANT_NONFINITE (the state kept is the last finite one); a world that had stopped or
 * had reached its end (k = n_samples) is not stepped and reports TT_ERR_PARAM until it is reset.
 * Returns TT_OK, or TT_ERR_NULL / TT_ERR_PARAM for the arguments themselves. */
tt_status tt_env_step(long n_worlds, const tt_env_params *p, tt_env_state *s, const double *action,
                      long action_stride, double *obs, long obs_stride, int *status);

/* Bytes of the work area of tt_env_step_lanes (whatever the number of worlds). */
unsigned long tt_env_work_size(void);

/* tt_env_step with the plants' RK4 across the batch engines' lanes (see the top): the same
 * arguments and results bit for bit, and work, work_size bytes (at least tt_env_work_size(); any
 * alignment), used within the call only (one work area per concurrent call). Returns TT_OK, or
 * TT_ERR_NULL / TT_ERR_PARAM for the arguments themselves (work NULL, work_size too small). */
tt_status tt_env_step_lanes(long n_worlds, const tt_env_params *p, tt_env_state *s, const double *action,
                            long action_stride, double *obs, long obs_stride, int *status, void *work,
                            unsigned long work_size);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_ENV_H */

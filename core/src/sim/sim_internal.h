/* sim_internal.h - the body of one controller sample of the digital loop, shared by tt_sim_run
 * (the law computes the torque) and tt_env_step (an agent gives it), so that both are one
 * implementation. Not part of the public API. */
#ifndef TILTRI_SIM_INTERNAL_H
#define TILTRI_SIM_INTERNAL_H

#include "tiltri/sim/tt_sim.h"

/* What sample k writes to the log: the log and what the loop knows beside the plant. */
typedef struct {
    const tt_log *log;
    const tt_ref *ref;
    const tt_sensing_record *srec;
} tt_sim_row;

/* Sample k (t = k substeps plant_dt) from the plant state x (nx values): the law's output out
 * (u finite, else TT_ERR_OUTPUT_NONFINITE) through the actuation stage act (NULL: the input is
 * u), or, when direct is not NULL, the plant input itself (nu finite values; out and act are not
 * used); the input hold (input, next: nu values each, kept between samples; with a computation
 * delay next acts over the next sample); the plant's discrete events; the log row when row is
 * not NULL; then, unless last, the plant over substeps RK4 steps to sample k + 1. On a failure
 * rep is filled (time, the last finite state, which is also left in x) and its status returned. */
tt_status tt_sim_sample(const tt_sim_params *sp, const tt_sim_plant *plant, const tt_actuation *act, long k,
                        int last, const tt_output *out, const double *direct, double *x, double *input, double *next,
                        tt_actuation_record *arec, const tt_sim_row *row, tt_sim_report *rep);

/* tt_sim_sample in its three parts, each also run alone by tt_env_step_lanes (env.c), which steps
 * the plants of many worlds across lanes between them:
 * tt_sim_sample_input: sample k up to the plant steps (the input, its hold, the plant's discrete
 * events, the row); TT_OK, or the failure's status with rep filled;
 * tt_sim_step_check: the loop's stops after plant step i of sample k, which returned ps and left
 * x (x_prev: the state before it; nx values each): the ground (TT_STOP_LANDED, TT_STOP_CRASHED),
 * a non-finite state (TT_ERR_PLANT_NONFINITE, x set back to x_prev, the last finite one), the
 * attitude envelope (TT_ERR_ENVELOPE, x set back to x_prev); TT_OK, or that status with rep filled;
 * tt_sim_sample_hold: after the substeps, with a computation delay next (nu values) into input. */
tt_status tt_sim_sample_input(const tt_sim_params *sp, const tt_sim_plant *plant, const tt_actuation *act, long k,
                              const tt_output *out, const double *direct, double *x, double *input, double *next,
                              tt_actuation_record *arec, const tt_sim_row *row, tt_sim_report *rep);
tt_status tt_sim_step_check(const tt_sim_params *sp, int nx, long k, long i, tt_status ps, double *x,
                            const double *x_prev, tt_sim_report *rep);
void tt_sim_sample_hold(const tt_sim_params *sp, int nu, double *input, const double *next);

/* The law's measurement at plant state x (nx values) into m, and the sensing record srec: the
 * sensing stage's from the plant's truth (sens not NULL), or perfect sensing (the state's attitude
 * and rate; the accelerometer 0, or the plant's specific force when guide is set: a flight stack's
 * outer loops read it). TT_OK, or the sensing stage's status. */
tt_status tt_sim_measure(const tt_sim_plant *plant, const tt_sensing *sens, int guide, const double *x, tt_meas *m,
                         tt_sensing_record *srec);

/* An actuation record with nothing to report: no wrench demanded, no allocation error, nothing
 * saturated, no position set-point, every rotor effectiveness 1, no fault, no lost axis, no
 * navigation filter (what a stage without a flight stack or a filter leaves, and the loop's record
 * before the first sample). */
void tt_actuation_record_idle(tt_actuation_record *rec);

/* The checks of the loop before a run from x0: plant model sizes and functions (an input of 3
 * torques unless with_act), plant step, substeps, n_samples, compute_delay, the plant's params,
 * the command and x0 finite. TT_OK or TT_ERR_PARAM. */
tt_status tt_sim_check(const tt_sim_params *sp, const tt_sim_plant *plant, const double *x0, int with_act);

#endif /* TILTRI_SIM_INTERNAL_H */

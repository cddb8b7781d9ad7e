/*
 * tt_batch_vehicle.h - the batch engine of the rotor-level vehicle (tt_vehicle.h): many worlds of
 * the vehicle under its flight software (tt_vehicle_fcs.h: attitude flight, or the position flight
 * stack with passive or active fault tolerance, on the true state or the navigation filter), each
 * with perfect sensing or its own sensing stage (tt_sensing.h), each under its own law (any
 * tt_controller: the core's laws, a compiled user law), advanced in lockstep, each world's indices
 * accumulated as it runs (no time series is kept).
 *
 * A world is what tt_sim_run takes for such a run: loop settings (tt_sim_params), the vehicle's
 * params (every world term: drag, rotor inertia, wind with Dryden turbulence and gusts, battery,
 * ground; rotor and servo faults), the flight control's params and its state (initialised by
 * tt_vehicle_fcs_init), the sensing stage or NULL, the law (initialised; its state is advanced by
 * the run) and the initial state x0 (TT_VEHICLE_NX values). Every value may differ from world to
 * world except plant_dt, substeps and n_samples (the time grid t_k = k S h is shared). A world
 * runs exactly the loop of tt_sim_run (sim.c) for
 *   tt_sim_run(sim, {&tt_vehicle_model, vehicle, work}, x0, sensing, law, act, log, rep)
 * with act = tt_actuation_vehicle(fcs, fcs_state), and stops as it stops: a status of the sensing
 * stage, of the outer loops or the navigation filter, of the law, a non-finite torque
 * (TT_ERR_OUTPUT_NONFINITE), a status of the thrust command or the allocator, a non-finite plant
 * state (TT_ERR_PLANT_NONFINITE, the last finite state kept), |pitch| at theta_max
 * (TT_ERR_ENVELOPE), the ground (TT_STOP_LANDED, TT_STOP_CRASHED at the contact state: a mission's
 * landing). A world that stops is masked: it no longer counts, and the worlds beside it run on
 * unchanged.
 *
 * Results equal tt_sim_run's bit for bit: status, rows, t_stop, x_stop, nonfinite, the law's, the
 * flight control's and the sensing stage's final states (tested, core/tests/test_batch_vehicle.c).
 * The flight software is called per world (scalar calls: the sensing stage, the outer loops and
 * the navigation filter, the law, the thrust command and the allocator), and so are the plant
 * step's begin and end (faults, aim, exogenous sines, wind, the end state's trig, the ground); the
 * RK4 step runs across the worlds of a chunk as structure of arrays with the very operations of the
 * one-world step (vehicle_internal.h), for the worlds with 3 rotors, no ideal actuators and the
 * chunk's most common combination of drag, rotor inertia, battery and servos (the others step
 * alone), a world whose stage angle moves beyond 2^-7 rad taking its step again by the one-world
 * code. sin, cos and acos are libm's, per world; every other operation is an IEEE operation of
 * the same operands in the same order (the engine's object is built without contraction into FMA
 * and without fast-math).
 *
 * Indices of a world over the rows k = 0 .. rows-1 it logged (tt_sim_run's log: t_k, e1_k, u_k,
 * the law's torque; the response windows read y_d, the law's reference after the outer loops),
 * exactly as tt_batch.h defines them, with the trapezoid
 * T(y) = sum_{k>=1} (t_k - t_{k-1}) (y_k + y_{k-1}) / 2:
 *   ise = T(|e1|^2), ise_axis_i = T(e1_i^2), iae = T(sum_i |e1_i|), itae = T(t sum_i |e1_i|),
 *   energy = T(|u|^2), chattering = sum_{k>=1} sum_i |u_k,i - u_k-1,i| / (t_rows-1 - t_0)
 * summed in order of k. With fewer than 2 rows every index is NaN.
 *
 * Memory: no allocation. The caller owns the worlds, the results and one work area of
 * tt_batch_vehicle_work_size() bytes, whatever the number of worlds: the engine runs
 * TT_BATCH_VEHICLE_LANES worlds side by side at a time (a chunk), chunk after chunk.
 */
#ifndef TILTRI_TT_BATCH_VEHICLE_H
#define TILTRI_TT_BATCH_VEHICLE_H

#include "tiltri/tt_params.h"
#include "tiltri/sim/tt_batch.h"
#include "tiltri/sim/tt_sim.h"
#include "tiltri/sim/tt_vehicle_fcs.h"
#include "tiltri/world/tt_vehicle.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifndef TT_BATCH_VEHICLE_LANES
#define TT_BATCH_VEHICLE_LANES 32 /* worlds side by side (a chunk) */
#endif

#define TT_TABLE_tt_batch_vehicle_world(PARAM, MEMBER)                                                          \
    MEMBER(S, const tt_sim_params *, sim, 1, 1, "",                                                             \
      "loop settings; plant_dt, substeps and n_samples equal in every world of a batch")                        \
    MEMBER(S, const tt_vehicle_params *, vehicle, 1, 1, "", "the vehicle, checked as tt_sim_run checks it")     \
    MEMBER(S, const tt_vehicle_fcs_params *, fcs, 1, 1, "", "flight control (any stack, nav)")                 \
    MEMBER(S, tt_vehicle_fcs_state *, fcs_state, 1, 1, "", "its state (one per world), initialised; advanced by the run") \
    MEMBER(S, const tt_controller *, law, 1, 1, "", "the world's law, initialised; its state (one per world) advanced") \
    MEMBER(S, const tt_sensing *, sensing, 1, 1, "", "NULL: perfect sensing; else the world's sensing stage, set up by the caller") \
    MEMBER(V, double, x0, TT_VEHICLE_NX, 1, "rad; rad/s; -; m; m/s; rad/s; rad; -", "initial state (tt_vehicle.h)") \
    MEMBER(S, long, n_windows, 1, 1, "", "response windows followed (tt_batch.h), >= 0")                          \
    MEMBER(S, const tt_batch_window *, windows, 1, 1, "", "n_windows of them")                                    \
    MEMBER(S, tt_batch_window_result *, window_results, 1, 1, "", "where their results are written")
TT_STRUCT(tt_batch_vehicle_world);

#define TT_TABLE_tt_batch_vehicle_result(PARAM, MEMBER)                                                     \
    MEMBER(S, int, status, 1, 1, "", "tt_status of the run, as tt_sim_run's; TT_ERR_PARAM: not run")        \
    MEMBER(S, long, rows, 1, 1, "", "samples logged (tt_sim_report.rows)")                                  \
    MEMBER(S, double, t_stop, 1, 1, "s", "time of the last finite plant state (tt_sim_report.t_stop)")     \
    MEMBER(V, double, x_stop, TT_VEHICLE_NX, 1, "rad; rad/s; -; m; m/s; rad/s; rad; -", "that state")      \
    MEMBER(S, int, nonfinite, 1, 1, "", "tt_sim_report.nonfinite")                                          \
    MEMBER(S, double, ise, 1, 1, "rad^2 s", "integral of |e1|^2 dt (trapezoid over the rows)")              \
    MEMBER(V, double, ise_axis, 3, 1, "rad^2 s", "integral of e1_i^2 dt per axis")                          \
    MEMBER(S, double, iae, 1, 1, "rad s", "integral of sum_i |e1_i| dt")                                    \
    MEMBER(S, double, itae, 1, 1, "rad s^2", "integral of t sum_i |e1_i| dt")                               \
    MEMBER(S, double, energy, 1, 1, "N^2 m^2 s", "integral of |u|^2 dt")                                    \
    MEMBER(S, double, chattering, 1, 1, "N m/s", "sum of |u_k,i - u_k-1,i| over rows and axes / duration")
TT_STRUCT(tt_batch_vehicle_result);

/* Bytes of the work area tt_batch_vehicle_run needs (any alignment; the same for any number of worlds). */
unsigned long tt_batch_vehicle_work_size(void);

/* Run worlds[0 .. n_worlds-1] to their ends and write results[w]. A world whose loop settings,
 * vehicle, x0 or law fail the checks of tt_sim_run is not run: status TT_ERR_PARAM, rows 0,
 * x_stop = x0. Returns TT_OK; TT_ERR_NULL for a NULL argument or world member other than sensing
 * (or a law or sensing stage without step);
 * TT_ERR_PARAM (nothing run) for n_worlds < 0, a work area under tt_batch_vehicle_work_size()
 * bytes, or worlds whose plant_dt, substeps or n_samples differ from world 0's. */
tt_status tt_batch_vehicle_run(long n_worlds, const tt_batch_vehicle_world *worlds, tt_batch_vehicle_result *results,
                               void *work, unsigned long work_size);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_BATCH_VEHICLE_H */

/*
 * tt_batch.h - the batch engine: many worlds of the paper's torque-level plant (tt_plant.h, no
 * actuation stage), each with its own sensing stage or perfect sensing, under one law, advanced in
 * lockstep, each world's indices accumulated as it runs (no time series is kept).
 *
 * A world is what tt_sim_run takes for that plant: loop settings (tt_sim_params: plant step h,
 * substeps S, n_samples N, the command, compute_delay, theta_max), plant params, the law (params
 * for SMC and RASTC, whose steps run across the worlds in vector passes; for any other law its own
 * tt_controller, stepped world by world), the sensing stage (tt_sensing, NULL: perfect) and the
 * initial state x0. Every value may differ from world to world except h, S and N (the time grid
 * t_k = k S h is shared) and, for RASTC, n_nodes and cuc (the shape of the network). A world runs
 * exactly the loop of tt_sim_run (sim.c) with the law's and the plant's own operations
 * (rastc_internal.h, smc_internal.h, plant_internal.h), and stops as tt_sim_run stops it: a
 * sensing or law status other than TT_OK, a non-finite torque (TT_ERR_OUTPUT_NONFINITE), a
 * non-finite plant state (TT_ERR_PLANT_NONFINITE, the last finite state kept) or |pitch| at
 * theta_max (TT_ERR_ENVELOPE). A world that stops is masked: it no longer counts, and the worlds
 * beside it run on unchanged. The caller sets up (and so resets) each world's tt_controller and
 * tt_sensing; the engine advances their states as tt_sim_run would.
 *
 * Results equal tt_sim_run's bit for bit: status, rows, t_stop, x_stop, nonfinite, the law's final
 * state (tested, core/tests/test_batch.c). No vector libm replaces libm: sin, cos and exp are
 * libm's, called per world; every other operation is an IEEE operation of the same operands in the
 * same order (the engine's object is built without contraction into FMA and without fast-math).
 *
 * Indices of a world over the rows k = 0 .. rows-1 it logged (tt_sim_run's log: t_k, e1_k =
 * Z - y_d, u_k after the torque limit), as tiltri.metrics.compute_metrics defines them, with the
 * trapezoid T(y) = sum_{k>=1} (t_k - t_{k-1}) (y_k + y_{k-1}) / 2:
 *   ise        = T(|e1|^2)                                   [rad^2 s]
 *   ise_axis_i = T(e1_i^2)                                   [rad^2 s]
 *   iae        = T(sum_i |e1_i|)                             [rad s]
 *   itae       = T(t sum_i |e1_i|)                           [rad s^2]
 *   energy     = T(|u|^2)                                    [N^2 m^2 s]
 *   chattering = sum_{k>=1} sum_i |u_k,i - u_k-1,i| / (t_rows-1 - t_0)   [N m / s]
 * summed in order of k (compute_metrics sums pairwise: the two agree to rounding, under 1e-14
 * relative in tests/test_batch_engine.py). With fewer than 2 rows every index is NaN. Python reports the indices of a run that
 * did not complete as NaN; here they are those of the rows it logged.
 *
 * Besides, each world follows its response windows (tt_batch_window below): the step-response and
 * recovery indices of compute_metrics, window by window, over the rows it logs.
 *
 * Memory: no allocation. The caller owns the worlds (sizeof(tt_batch_world) each, with the params,
 * states and windows they point to: about 5 KiB a world for RASTC on the paper's scenario in
 * double), the results (sizeof(tt_batch_result) each) and one work area of
 * tt_batch_work_size() bytes, whatever the number of worlds: the engine runs TT_BATCH_LANES
 * worlds side by side at a time (a chunk, its state laid out as structure of arrays in the work
 * area), chunk after chunk.
 */
#ifndef TILTRI_TT_BATCH_H
#define TILTRI_TT_BATCH_H

#include "tiltri/tt_params.h"
#include "tiltri/sim/tt_sensing.h"
#include "tiltri/sim/tt_sim.h"
#include "tiltri/world/tt_plant.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifndef TT_BATCH_LANES
#define TT_BATCH_LANES 64 /* worlds side by side (a chunk); of 8, 16, 32 and 64 the fastest (benchmarks/README.md) */
#endif

/* The law of a batch. SMC and RASTC run their steps across the lanes in vector passes; any other
 * law (the core's PID, STSMC, ASTSMC, INDI and geometric laws, a user's native law) runs as each
 * world's own tt_controller, its step called lane by lane with the same inputs tt_sim_run gives it. */
typedef enum {
    TT_BATCH_SMC = 0,       /* world.law: tt_smc_params; world.law_state: tt_smc_state             */
    TT_BATCH_RASTC = 1,     /* tt_rastc_params (cuc 1: rastc, 0: rastc without CUC), tt_rastc_state */
    TT_BATCH_CONTROLLER = 2 /* world.controller, set up (and so reset) by the caller; law unused    */
} tt_batch_law;

/* A window of the run over which the engine follows one response index (the step-response and
 * recovery indices of tiltri.metrics, docs/metrics.md), over the rows t_k it logs:
 *   TT_BATCH_STEP, the set-point change of one axis at t0 to `target`, over t0 < t_k <= t1, with
 *     y_k = y_d,k[axis] + e1_k[axis] (double), outside_k = |y_k - target| > band:
 *       peak  = max_k (y_k - target) sign                                          [rad]
 *       value = NaN if outside at the window's last row, else t of the row after the last row
 *               outside minus t0, or the first row's t minus t0 if no row is outside   [s]
 *   TT_BATCH_RECOVERY, a fault onset at t0, over t0 <= t_k < t1, with err_k = max_i |e1_k,i| 180/pi:
 *       peak  = the band: the larger of `band` and the largest err_k over t_pre <= t_k < t0  [deg]
 *       value = 0 if no row has err_k > peak, NaN if the last row has, else t of the row after
 *               the last such row minus t0                                          [s]
 * n counts the rows in the window; with n = 0, peak and value are NaN. */
typedef enum { TT_BATCH_STEP = 0, TT_BATCH_RECOVERY = 1 } tt_batch_window_kind;

#define TT_TABLE_tt_batch_window(PARAM, MEMBER)                                                              \
    MEMBER(S, int, kind, 1, 1, "", "tt_batch_window_kind")                                                  \
    MEMBER(S, int, axis, 1, 1, "", "TT_BATCH_STEP: the axis, 0..2")                                         \
    MEMBER(S, double, t0, 1, 1, "s", "the set-point change or the fault onset")                             \
    MEMBER(S, double, t1, 1, 1, "s", "the window's end (INFINITY: the run's)")                              \
    MEMBER(S, double, t_pre, 1, 1, "s", "TT_BATCH_RECOVERY: start of the pre-onset envelope")               \
    MEMBER(S, double, target, 1, 1, "rad", "TT_BATCH_STEP: the set-point after the change")                 \
    MEMBER(S, double, sign, 1, 1, "", "TT_BATCH_STEP: +1 or -1, the sign of the change")                    \
    MEMBER(S, double, band, 1, 1, "rad; deg", "TT_BATCH_STEP: settled band [rad]; TT_BATCH_RECOVERY: its floor [deg]")
TT_STRUCT(tt_batch_window);

#define TT_TABLE_tt_batch_window_result(PARAM, MEMBER)                                                      \
    MEMBER(S, long, n, 1, 1, "", "rows in the window")                                                      \
    MEMBER(S, double, peak, 1, 1, "rad; deg", "TT_BATCH_STEP: max (y - target) sign; TT_BATCH_RECOVERY: the band") \
    MEMBER(S, double, value, 1, 1, "s", "settling or recovery time; NaN: not settled at the window's end")  \
    MEMBER(S, double, t_first, 1, 1, "s", "the engine's: the window's first row")                           \
    MEMBER(S, double, t_after, 1, 1, "s", "the engine's: the row after the last one outside")               \
    MEMBER(S, int, outside, 1, 1, "", "the engine's: the last row was outside")                             \
    MEMBER(S, int, any_outside, 1, 1, "", "the engine's: some row was outside")                             \
    MEMBER(S, int, has_pre, 1, 1, "", "the engine's: TT_BATCH_RECOVERY, some row in the envelope")
TT_STRUCT(tt_batch_window_result);

#define TT_TABLE_tt_batch_world(PARAM, MEMBER)                                                                  \
    MEMBER(S, const tt_sim_params *, sim, 1, 1, "",                                                             \
      "loop settings; plant_dt, substeps and n_samples equal in every world of a batch")                        \
    MEMBER(S, const tt_plant_params *, plant, 1, 1, "", "the plant, checked as tt_sim_run checks it")           \
    MEMBER(S, const void *, law, 1, 1, "", "the batch's law params (tt_smc_params or tt_rastc_params)")         \
    MEMBER(V, double, x0, TT_PLANT_NX, 1, "rad; rad/s; -", "initial state [Z, Omega, zeta]")                     \
    MEMBER(S, void *, law_state, 1, 1, "", "NULL, or where the law's state at the end of the run is written")  \
    MEMBER(S, const tt_controller *, controller, 1, 1, "", "TT_BATCH_CONTROLLER: the world's law")            \
    MEMBER(S, const tt_sensing *, sensing, 1, 1, "", "NULL: perfect sensing; else the world's sensing stage, set up by the caller") \
    MEMBER(S, long, n_windows, 1, 1, "", "response windows followed, >= 0")                                    \
    MEMBER(S, const tt_batch_window *, windows, 1, 1, "", "n_windows of them")                                 \
    MEMBER(S, tt_batch_window_result *, window_results, 1, 1, "", "where their results are written")
TT_STRUCT(tt_batch_world);

#define TT_TABLE_tt_batch_result(PARAM, MEMBER)                                                             \
    MEMBER(S, int, status, 1, 1, "", "tt_status of the run, as tt_sim_run's; TT_ERR_PARAM: not run")        \
    MEMBER(S, long, rows, 1, 1, "", "samples logged (tt_sim_report.rows)")                                  \
    MEMBER(S, double, t_stop, 1, 1, "s", "time of the last finite plant state (tt_sim_report.t_stop)")     \
    MEMBER(V, double, x_stop, TT_PLANT_NX, 1, "rad; rad/s; -", "that state")                               \
    MEMBER(S, int, nonfinite, 1, 1, "", "tt_sim_report.nonfinite")                                          \
    MEMBER(S, double, ise, 1, 1, "rad^2 s", "integral of |e1|^2 dt (trapezoid over the rows)")              \
    MEMBER(V, double, ise_axis, 3, 1, "rad^2 s", "integral of e1_i^2 dt per axis")                          \
    MEMBER(S, double, iae, 1, 1, "rad s", "integral of sum_i |e1_i| dt")                                    \
    MEMBER(S, double, itae, 1, 1, "rad s^2", "integral of t sum_i |e1_i| dt")                               \
    MEMBER(S, double, energy, 1, 1, "N^2 m^2 s", "integral of |u|^2 dt")                                    \
    MEMBER(S, double, chattering, 1, 1, "N m/s", "sum of |u_k,i - u_k-1,i| over rows and axes / duration")
TT_STRUCT(tt_batch_result);

/* Bytes of the work area tt_batch_run needs (any alignment; the same for any number of worlds). */
unsigned long tt_batch_work_size(void);

/* Run worlds[0 .. n_worlds-1] under law (tt_batch_law) to their ends and write results[w].
 * A world whose plant, loop settings, x0 or law params fail the checks of tt_sim_run and the law's
 * _init is not run: status TT_ERR_PARAM, rows 0, x_stop = x0. Returns TT_OK; TT_ERR_NULL for a NULL
 * argument or world member; TT_ERR_PARAM (nothing run) for an unknown law, n_worlds < 0, a work
 * area under tt_batch_work_size() bytes, worlds whose plant_dt, substeps or n_samples differ from
 * world 0's, or, with RASTC, whose n_nodes or cuc do. */
tt_status tt_batch_run(int law, long n_worlds, const tt_batch_world *worlds, tt_batch_result *results, void *work,
                       unsigned long work_size);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_BATCH_H */

/*
 * tt_command.h - attitude commands: the set-points of (69), optionally joined by minimum-jerk
 * transitions, or a smooth trajectory given as a piecewise cubic.
 *
 * Set-points (n_knots = 0): value[0] holds from the start; value[n] holds for t > t_step[n-1].
 *   transition = 0: raw steps, derivatives zero (docs/model.md V: the impulse at a step is not
 *   applied). transition = T > 0: from t_step[n-1] the command moves from value[n-1] to value[n]
 *   along the quintic y = a + (b - a) (10 s^3 - 15 s^4 + 6 s^5), s = (t - t_step[n-1]) / T, with its
 *   exact first and second derivatives (zero at both ends); steps are at least T apart.
 * Trajectory (n_knots >= 2): caller-owned knots and cubic coefficients (no copy, no limit on
 *   their number). On [t_knot[i], t_knot[i+1]] with h = t - t_knot[i], axis k:
 *   y = ((c0 h + c1) h + c2) h + c3 with c_j = coef[(3 i + k) * 4 + j] (highest power first, the
 *   layout of scipy's PPoly.c transposed), y_dot and y_ddot its derivatives. Before the first
 *   knot the command holds the first knot's value, after the last the last knot's, with zero
 *   derivatives. The interval is found by bisection (O(log n_knots)), or from a cursor the
 *   caller keeps (tt_command_eval_at: O(1) a sample along a run).
 */
#ifndef TILTRI_TT_COMMAND_H
#define TILTRI_TT_COMMAND_H

#include "tiltri/tt_params.h"
#include "tiltri/tt_types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_CMD_MAX_STEPS 64

#define TT_TABLE_tt_command(PARAM, MEMBER)                                                      \
    MEMBER(S, int, n_steps, 1, 1, "", "number of steps, 0..TT_CMD_MAX_STEPS")                   \
    MEMBER(V, double, t_step, TT_CMD_MAX_STEPS, 1, "s", "step times, strictly increasing")      \
    MEMBER(A, double, value, TT_CMD_MAX_STEPS + 1, 3, "rad", "attitude after 0, 1, ... steps")  \
    MEMBER(S, double, transition, 1, 1, "s", "minimum-jerk transition time, 0: raw steps")      \
    MEMBER(S, long, n_knots, 1, 1, "", "trajectory knots; 0: the set-points above")             \
    MEMBER(S, const double *, t_knot, 1, 1, "s", "(n_knots) knot times, strictly increasing")   \
    MEMBER(S, const double *, coef, 1, 1, "rad/s^3, rad/s^2, rad/s, rad",                       \
      "(n_knots - 1, 3, 4) cubic coefficients")
TT_STRUCT(tt_command);

/* TT_OK, TT_ERR_NULL (c, or a trajectory's arrays) or TT_ERR_PARAM (a count out of range,
 * non-finite or non-increasing times, non-finite values, steps closer than the transition). */
tt_status tt_command_check(const tt_command *c);

/* Reference at time t [s] (a command that passed tt_command_check). */
void tt_command_eval(const tt_command *c, double t, tt_ref *ref);

/* The same, for times that mostly increase (a run's samples): *cursor, 0 before the first call,
 * keeps the trajectory's interval from one call to the next, so that a sample costs O(1) instead
 * of a bisection; any t is still right (a jump back or far ahead bisects). The same result as
 * tt_command_eval, bit for bit. */
void tt_command_eval_at(const tt_command *c, double t, long *cursor, tt_ref *ref);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_COMMAND_H */

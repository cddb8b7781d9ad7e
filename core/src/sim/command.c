/* command.c - attitude commands: set-points of (69), minimum-jerk transitions, piecewise cubics. */
#include <stddef.h>

#include "tiltri/sim/tt_command.h"

tt_status tt_command_check(const tt_command *c)
{
    long i;
    int k;
    if (!c) return TT_ERR_NULL;
    if (c->n_steps < 0 || c->n_steps > TT_CMD_MAX_STEPS) return TT_ERR_PARAM;
    if (!isfinite(c->transition) || c->transition < 0) return TT_ERR_PARAM;
    for (i = 0; i < c->n_steps; ++i) {
        if (!isfinite(c->t_step[i])) return TT_ERR_PARAM;
        if (i > 0 && !(c->t_step[i] >= c->t_step[i - 1] + c->transition && c->t_step[i] > c->t_step[i - 1]))
            return TT_ERR_PARAM;
    }
    for (i = 0; i <= c->n_steps; ++i)
        for (k = 0; k < 3; ++k)
            if (!isfinite(c->value[i][k])) return TT_ERR_PARAM;
    if (c->n_knots == 0) return TT_OK;
    if (c->n_knots < 2) return TT_ERR_PARAM;
    if (!c->t_knot || !c->coef) return TT_ERR_NULL;
    for (i = 0; i < c->n_knots; ++i) {
        if (!isfinite(c->t_knot[i])) return TT_ERR_PARAM;
        if (i > 0 && !(c->t_knot[i] > c->t_knot[i - 1])) return TT_ERR_PARAM;
    }
    for (i = 0; i < (c->n_knots - 1) * 12; ++i)
        if (!isfinite(c->coef[i])) return TT_ERR_PARAM;
    return TT_OK;
}

/* The cubic of interval i at offset h >= 0 from its knot, into ref. */
static void cubic(const tt_command *c, long i, double h, tt_ref *ref)
{
    int k;
    for (k = 0; k < 3; ++k) {
        const double *a = c->coef + (3 * i + k) * 4;
        ref->yd[k] = (tt_real)(((a[0] * h + a[1]) * h + a[2]) * h + a[3]);
        ref->yd_dot[k] = (tt_real)((3.0 * a[0] * h + 2.0 * a[1]) * h + a[2]);
        ref->yd_ddot[k] = (tt_real)(6.0 * a[0] * h + 2.0 * a[1]);
    }
}

/* The interval i of a trajectory with t_knot[i] <= t < t_knot[i + 1], for t_knot[0] < t < t_knot[last]:
 * the cursor's interval or one of the next two when t has moved on a little (a run's samples), else
 * by bisection. */
static long locate(const tt_command *c, double t, long *cursor)
{
    const long last = c->n_knots - 1;
    long lo = 0, hi = last, k;
    if (cursor && *cursor >= 0 && *cursor < last && c->t_knot[*cursor] <= t) {
        for (k = *cursor; k < last && k <= *cursor + 2; ++k)
            if (t < c->t_knot[k + 1]) return *cursor = k;
    }
    while (hi - lo > 1) { /* t_knot[lo] <= t < t_knot[hi] */
        const long mid = lo + (hi - lo) / 2;
        if (t >= c->t_knot[mid]) lo = mid;
        else hi = mid;
    }
    if (cursor) *cursor = lo;
    return lo;
}

static void trajectory(const tt_command *c, double t, long *cursor, tt_ref *ref)
{
    const long last = c->n_knots - 1;
    long i;
    int k;
    if (!(t > c->t_knot[0]) || t >= c->t_knot[last]) { /* held at the ends (a NaN t: the start) */
        i = t >= c->t_knot[last] ? last - 1 : 0;
        cubic(c, i, t >= c->t_knot[last] ? c->t_knot[last] - c->t_knot[i] : 0.0, ref);
        for (k = 0; k < 3; ++k) ref->yd_dot[k] = ref->yd_ddot[k] = 0;
        return;
    }
    i = locate(c, t, cursor);
    cubic(c, i, t - c->t_knot[i], ref);
}

void tt_command_eval(const tt_command *c, double t, tt_ref *ref)
{
    tt_command_eval_at(c, t, NULL, ref);
}

void tt_command_eval_at(const tt_command *c, double t, long *cursor, tt_ref *ref)
{
    int n = 0, k;
    if (c->n_knots >= 2) {
        trajectory(c, t, cursor, ref);
        return;
    }
    while (n < c->n_steps && t > c->t_step[n]) ++n; /* (69): the first value holds for t <= 10 s */
    if (n > 0 && c->transition > 0 && t < c->t_step[n - 1] + c->transition) {
        const double T = c->transition, s = (t - c->t_step[n - 1]) / T;
        const double p = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));      /* 10 s^3 - 15 s^4 + 6 s^5 */
        const double dp = s * s * (30.0 + s * (-60.0 + 30.0 * s)) / T;   /* its time derivative     */
        const double ddp = s * (60.0 + s * (-180.0 + 120.0 * s)) / (T * T);
        for (k = 0; k < 3; ++k) {
            const double a = c->value[n - 1][k], d = c->value[n][k] - a;
            ref->yd[k] = (tt_real)(a + d * p);
            ref->yd_dot[k] = (tt_real)(d * dp);
            ref->yd_ddot[k] = (tt_real)(d * ddp);
        }
        return;
    }
    for (k = 0; k < 3; ++k) {
        ref->yd[k] = (tt_real)c->value[n][k];
        ref->yd_dot[k] = 0;
        ref->yd_ddot[k] = 0;
    }
}

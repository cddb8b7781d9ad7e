/* batch_internal.h - what the batch engines (batch.c, batch_vehicle.c) share: their build's
 * macros (included first, before the inline pieces they take from the one-world code), the
 * profile's pass timer, a logged row's share of the trapezoid indices, and a world's response
 * windows (tt_batch_window, tt_batch.h), row by row, as tiltri.metrics defines them. */
#ifndef TILTRI_BATCH_INTERNAL_H
#define TILTRI_BATCH_INTERNAL_H

#define TT_BATCH_BUILD 1
#ifndef TT_BATCH_LIGHT /* the sanitizers' build defines it: no forced inlining there */
#if defined(__GNUC__)
#define TT_INLINE static inline __attribute__((always_inline))
#endif
#endif
#if defined(TT_BATCH_OMP_SIMD)
#define TT_SIMD _Pragma("omp simd")
#else
#define TT_SIMD
#endif

/* TT_BATCH_PROFILE (benchmarks/batch/ builds the engines with it): the time stamp counter's
 * ticks per pass, summed in the chunk's prof[slot] */
#ifdef TT_BATCH_PROFILE
#include <x86intrin.h>
#define PROF(c, slot, stmt)                             \
    do {                                                \
        const unsigned long long t0_ = __rdtsc();       \
        stmt;                                           \
        (c)->prof[slot] += __rdtsc() - t0_;             \
    } while (0)
#else
#define PROF(c, slot, stmt) stmt
#endif

#include <math.h>

#include "tiltri/sim/tt_batch.h"

/* Row k's share of the indices (tt_batch.h), from it (t, e1 = e, u) and row k - 1 (tp, pe, pu): the
 * trapezoid of each integrand over [tp, t], and the total variation of u, each added to its sum in
 * order of k (a row's terms are the callee's locals, so that a loop over lanes vectorises). */
typedef struct {
    double ise, ise3[3], iae, itae, en, chat;
} tt_batch_row_terms;

static inline void tt_batch_row(const double e[3], const double pe[3], const double u[3], const double pu[3],
                                double t, double tp, tt_batch_row_terms *r)
{
    const double d = t - tp;
    const double y = e[0] * e[0] + e[1] * e[1] + e[2] * e[2], yp = pe[0] * pe[0] + pe[1] * pe[1] + pe[2] * pe[2];
    const double a = fabs(e[0]) + fabs(e[1]) + fabs(e[2]), ap = fabs(pe[0]) + fabs(pe[1]) + fabs(pe[2]);
    const double us = u[0] * u[0] + u[1] * u[1] + u[2] * u[2], usp = pu[0] * pu[0] + pu[1] * pu[1] + pu[2] * pu[2];
    int i;
    r->ise = d * (y + yp) / 2.0;
    for (i = 0; i < 3; ++i) r->ise3[i] = d * (e[i] * e[i] + pe[i] * pe[i]) / 2.0;
    r->iae = d * (a + ap) / 2.0;
    r->itae = d * (t * a + tp * ap) / 2.0;
    r->en = d * (us + usp) / 2.0;
    r->chat = fabs(u[0] - pu[0]) + fabs(u[1] - pu[1]) + fabs(u[2] - pu[2]);
}

/* NaN-propagating max, as numpy's */
static inline double tt_batch_max_nan(double m, double v) { return (v > m || v != v) ? v : m; }

/* a window before its first row */
static inline void tt_batch_window_clear(tt_batch_window_result *r)
{
    r->n = 0;
    r->peak = r->value = r->t_first = r->t_after = NAN;
    r->outside = r->any_outside = r->has_pre = 0;
}

/* the row at t (the reference y_d and the law's e1 there, as logged) into window v */
static inline void tt_batch_window_row(const tt_batch_window *v, tt_batch_window_result *r, double t,
                                       const double yd[3], const double e1[3])
{
    int out;
    if (v->kind == TT_BATCH_STEP) {
        double y, pk;
        if (!(t > v->t0 && t <= v->t1)) return;
        y = yd[v->axis] + e1[v->axis];
        out = fabs(y - v->target) > v->band;
        pk = (y - v->target) * v->sign;
        if (r->n == 0) {
            r->t_first = t;
            r->peak = pk;
        } else {
            r->peak = tt_batch_max_nan(r->peak, pk);
        }
    } else {
        double err = fabs(e1[0]);
        err = tt_batch_max_nan(err, fabs(e1[1]));
        err = tt_batch_max_nan(err, fabs(e1[2]));
        err = err * (180.0 / 3.141592653589793238462643383279502884); /* numpy's rad2deg */
        if (t >= v->t_pre && t < v->t0) { /* the pre-onset envelope */
            r->peak = r->has_pre ? tt_batch_max_nan(r->peak, err) : err;
            r->has_pre = 1;
        }
        if (!(t >= v->t0 && t < v->t1)) return;
        if (r->n == 0) {
            r->t_first = t;
            r->peak = r->has_pre && r->peak > v->band ? r->peak : v->band;
        }
        out = err > r->peak;
    }
    if (!out && r->outside) r->t_after = t;
    r->any_outside |= out;
    r->outside = out;
    ++r->n;
}

/* the window's index once its world has stopped */
static inline void tt_batch_window_end(const tt_batch_window *v, tt_batch_window_result *r)
{
    if (r->n == 0) {
        r->peak = r->value = NAN;
    } else if (r->outside) {
        r->value = NAN;
    } else if (r->any_outside) {
        r->value = r->t_after - v->t0;
    } else {
        r->value = v->kind == TT_BATCH_STEP ? r->t_first - v->t0 : 0.0;
    }
}

/* TT_ERR_PARAM for a window the engines cannot follow (an unknown kind, a step's axis outside 0..2) */
static inline int tt_batch_windows_ok(long n, const tt_batch_window *v)
{
    long i;
    for (i = 0; i < n; ++i) {
        if (v[i].kind != TT_BATCH_STEP && v[i].kind != TT_BATCH_RECOVERY) return 0;
        if (v[i].kind == TT_BATCH_STEP && (v[i].axis < 0 || v[i].axis > 2)) return 0;
    }
    return 1;
}

#endif /* TILTRI_BATCH_INTERNAL_H */

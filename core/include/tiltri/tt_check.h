/*
 * tt_check.h - the two helpers every parameter check of the core uses, flight software and
 * simulated world alike: a finite test of a vector and the exit that names a rejected member.
 */
#ifndef TILTRI_TT_CHECK_H
#define TILTRI_TT_CHECK_H

#include "tiltri/tt_config.h"

#ifdef __cplusplus
extern "C" {
#endif

/* 1 when every one of n values is finite: |x| <= max is false for NaN and +-Inf
 * (IEEE 754; the core is never built with fast-math). The comparisons are
 * independent, so a long vector costs no floating-point dependency chain. */
static inline int tt_all_finite(const tt_real *x, int n)
{
    int i, ok = 1;
    for (i = 0; i < n; ++i) ok &= tt_fabs(x[i]) <= TT_REAL_MAX;
    return ok;
}

/* Set *field (when not NULL) to name and return TT_ERR_PARAM: the parameter checks' exit.
 * Defined once in flight/outer.c (out of line: a check calls it at every member). */
tt_status tt_reject(const char **field, const char *name);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_CHECK_H */

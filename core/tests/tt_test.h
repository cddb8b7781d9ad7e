/* tt_test.h - minimal assertion helpers for the core's unit tests. */
#ifndef TT_TEST_H
#define TT_TEST_H

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tiltri/tiltri.h"

static int tt_failures = 0;

#define CHECK(cond)                                                                    \
    do {                                                                               \
        if (!(cond)) {                                                                 \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);   \
            ++tt_failures;                                                             \
        }                                                                              \
    } while (0)

#define CHECK_CLOSE(a, b, tol)                                                         \
    do {                                                                               \
        const double a_ = (double)(a), b_ = (double)(b);                               \
        if (!(fabs(a_ - b_) <= (tol))) {                                               \
            fprintf(stderr, "%s:%d: |%s - %s| = |%.17g - %.17g| > %g\n", __FILE__,      \
                    __LINE__, #a, #b, a_, b_, (double)(tol));                          \
            ++tt_failures;                                                             \
        }                                                                              \
    } while (0)

#define TEST_MAIN_END()                                                                \
    do {                                                                               \
        if (tt_failures) {                                                             \
            fprintf(stderr, "%d check(s) failed\n", tt_failures);                      \
            return 1;                                                                  \
        }                                                                              \
        printf("all checks passed\n");                                                 \
        return 0;                                                                      \
    } while (0)

#include "paper_params.h"

/* A measurement: attitude (a, b, c) [rad] and body rates (p, q, r) [rad/s]. */
static inline void set_meas(tt_meas *m, double a, double b, double c, double p, double q, double r)
{
    m->Z[0] = (tt_real)a; m->Z[1] = (tt_real)b; m->Z[2] = (tt_real)c;
    m->Omega[0] = (tt_real)p; m->Omega[1] = (tt_real)q; m->Omega[2] = (tt_real)r;
}

#endif /* TT_TEST_H */

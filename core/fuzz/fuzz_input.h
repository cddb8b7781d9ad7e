/* fuzz_input.h - how the fuzz targets of core/fuzz read their input: bytes, raw IEEE-754 values
 * (NaN, Inf, subnormals and huge values all occur) and mostly plausible ones, and one sample of
 * measurement, reference and dt. */
#ifndef TILTRI_FUZZ_INPUT_H
#define TILTRI_FUZZ_INPUT_H

#include <stdint.h>
#include <string.h>

#include "tiltri/tt_types.h"

typedef struct {
    const uint8_t *p;
    size_t n;
} reader;

static uint8_t rd_u8(reader *r)
{
    uint8_t v = 0;
    if (r->n) {
        v = *r->p++;
        --r->n;
    }
    return v;
}

static tt_real rd_raw(reader *r) /* any bit pattern */
{
    tt_real v = 0;
    unsigned char buf[sizeof(tt_real)] = {0};
    size_t i;
    for (i = 0; i < sizeof buf; ++i) buf[i] = rd_u8(r);
    memcpy(&v, buf, sizeof v);
    return v;
}

static tt_real rd_scaled(reader *r, tt_real lo, tt_real hi) /* a finite value in [lo, hi] */
{
    const unsigned v = (unsigned)rd_u8(r) << 8 | rd_u8(r);
    return lo + (hi - lo) * (tt_real)v / TT_R(65535.0);
}

static tt_real rd_value(reader *r, tt_real lo, tt_real hi) /* mostly plausible, sometimes raw */
{
    return rd_u8(r) < 32 ? rd_raw(r) : rd_scaled(r, lo, hi);
}

/* One sample: attitude in [-zmax, zmax], rates, a reference and its derivatives, and a dt that is
 * mostly 1 ms and sometimes any bit pattern. */
static void rd_sample(reader *r, tt_real zmax, tt_real ymax, tt_meas *m, tt_ref *ref, tt_real *dt)
{
    int i;
    for (i = 0; i < 3; ++i) {
        m->Z[i] = rd_value(r, -zmax, zmax);
        m->Omega[i] = rd_value(r, -50, 50);
        ref->yd[i] = rd_value(r, -ymax, ymax);
        ref->yd_dot[i] = rd_value(r, -5, 5);
        ref->yd_ddot[i] = rd_value(r, -50, 50);
    }
    *dt = rd_u8(r) < 16 ? rd_raw(r) : TT_R(1e-3);
}

#endif /* TILTRI_FUZZ_INPUT_H */

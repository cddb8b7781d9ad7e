/* fuzz_geometric.c - libFuzzer target of the geometric law's step (tt_geometric.h), `make fuzz`.
 *
 * The input sets the gains, inertia and torque limit (in and out of range), then steps the law
 * on arbitrary attitudes, rates, references and sample times. It aborts when a step that
 * succeeds gives a non-finite torque or one beyond the limit, or when a failed step changes
 * the state or the torque it holds. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "tiltri/flight/tt_geometric.h"

typedef struct {
    const uint8_t *p;
    size_t n;
} reader;

static uint8_t rd_u8(reader *r)
{
    uint8_t v = 0;
    if (r->n) v = *r->p++, r->n--;
    return v;
}

static tt_real rd_raw(reader *r)
{
    tt_real v = 0;
    size_t k = r->n < sizeof v ? r->n : sizeof v;
    memcpy(&v, r->p, k);
    r->p += k, r->n -= k;
    return v;
}

static tt_real rd_value(reader *r, tt_real lo, tt_real hi)
{
    const uint8_t b = rd_u8(r);
    return b == 255 ? rd_raw(r) : lo + (hi - lo) * (tt_real)b / TT_R(254.0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    reader r = {data, size};
    tt_geometric_params p;
    tt_geometric_state s, s0;
    tt_real last[3] = {0, 0, 0};
    int k, i;

    memset(&p, 0, sizeof p);
    for (i = 0; i < 3; ++i) {
        p.outer.J[i] = rd_value(&r, TT_R(1e-4), TT_R(10.0));
        p.outer.k0[i] = p.outer.k1[i] = p.outer.k2[i] = 1;
        p.outer.u_max[i] = rd_u8(&r) < 128 ? 0 : rd_value(&r, 0, TT_R(100.0));
        p.k_R[i] = rd_value(&r, TT_R(1e-3), TT_R(1e3));
        p.k_Omega[i] = rd_value(&r, TT_R(1e-3), TT_R(1e3));
    }
    if (tt_geometric_init(&p, &s) != TT_OK) return 0;
    for (k = 0; k < 16 && r.n > 0; ++k) {
        tt_meas m;
        tt_ref ref;
        tt_output out;
        tt_real dt;
        tt_status st;
        for (i = 0; i < 3; ++i) {
            m.Z[i] = rd_value(&r, TT_R(-7.0), TT_R(7.0));
            m.Omega[i] = rd_value(&r, -50, 50);
            ref.yd[i] = rd_value(&r, -4, 4);
            ref.yd_dot[i] = rd_value(&r, -5, 5);
            ref.yd_ddot[i] = rd_value(&r, -50, 50);
        }
        dt = rd_u8(&r) < 16 ? rd_raw(&r) : TT_R(1e-3);
        s0 = s;
        st = tt_geometric_step(&p, &s, &m, &ref, dt, &out);
        if (st == TT_OK) {
            for (i = 0; i < 3; ++i) {
                if (!(tt_fabs(out.u[i]) <= TT_REAL_MAX)) abort();
                if (p.outer.u_max[i] > 0 && tt_fabs(out.u[i]) > p.outer.u_max[i]) abort();
                last[i] = out.u[i];
            }
        } else {
            if (memcmp(&s0, &s, sizeof s) != 0) abort();
            for (i = 0; i < 3; ++i)
                if (memcmp(&out.u[i], &last[i], sizeof last[i]) != 0) abort();
        }
    }
    return 0;
}

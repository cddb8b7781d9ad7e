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
#include "fuzz_input.h"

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
        rd_sample(&r, TT_R(7.0), 4, &m, &ref, &dt);  /* any attitude: the law has no singularity */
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

/*
 * fuzz_step.c - libFuzzer target for the controller step API (RASTC, RASTC without CUC,
 * SMC), built with AddressSanitizer and UndefinedBehaviorSanitizer by `make fuzz`.
 *
 * The input chooses a law, perturbs the paper's parameters (or takes them raw), then
 * drives up to 16 steps with measurements, references and dt read from the input as raw
 * IEEE-754 bits (so NaN, Inf, subnormals and huge values all occur). Checked properties:
 *   - init either rejects the parameters or accepts them;
 *   - a step that returns TT_OK gives a finite torque within the torque limit;
 *   - a step that fails leaves the state bit-identical and holds the last valid torque.
 * Any violation aborts, which libFuzzer reports as a crash with the input saved.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "tiltri/tiltri.h"
#include "paper_params.h"
#include "fuzz_input.h"

static void perturb(reader *r, tt_rastc_params *p)
{
    int i;
    for (i = 0; i < 3; ++i) {
        p->outer.J[i] = rd_value(r, TT_R(1e-4), TT_R(10.0));
        p->outer.k0[i] = rd_value(r, TT_R(1e-3), TT_R(1e3));
        p->outer.k1[i] = rd_value(r, TT_R(1e-3), TT_R(1e3));
        p->outer.k2[i] = rd_value(r, TT_R(1e-3), TT_R(1e3));
        p->outer.u_max[i] = rd_u8(r) < 128 ? 0 : rd_value(r, 0, TT_R(100.0));
    }
    p->outer.anti_windup = rd_u8(r) & 1;
    p->ups1 = rd_value(r, TT_R(1e-3), 100);
    p->ups2 = rd_value(r, TT_R(1e-3), 100);
    p->kappa = rd_value(r, TT_R(1e-3), 100);
    p->eps1 = rd_value(r, TT_R(1e-3), 10);
    p->gamma_th1 = rd_value(r, 0, 100);
    p->sigma = rd_value(r, TT_R(1e-2), 10);
    p->Gamma_Theta = rd_value(r, TT_R(1e-3), 1e3);
    p->n_nodes = (int)(rd_u8(r) % (TT_RBF_MAX_NODES + 2)); /* 0 and MAX + 1 are invalid */
    for (i = 0; i < TT_RBF_MAX_NODES; ++i) p->mu[i] = rd_value(r, -10, 10);
}

static int finite3(const tt_real u[3]) { return tt_all_finite(u, 3); }

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    reader r = {data, size};
    const int law = rd_u8(&r) % 3; /* 0 rastc, 1 rastc without CUC, 2 smc */
    tt_rastc_params rp;
    tt_rastc_state rs, rs0;
    tt_smc_params sp;
    tt_smc_state ss, ss0;
    tt_real last[3] = {0, 0, 0};
    int k, i;

    paper_rastc(&rp, 1);
    if (rd_u8(&r) & 1) perturb(&r, &rp);
    rp.cuc = law == 0;
    memset(&sp, 0, sizeof sp);
    sp.outer = rp.outer;
    sp.eta[0] = rd_value(&r, TT_R(1e-3), 100);
    sp.eta[1] = sp.eta[2] = sp.eta[0];
    if (law < 2 ? tt_rastc_init(&rp, &rs) != TT_OK : tt_smc_init(&sp, &ss) != TT_OK) return 0;

    for (k = 0; k < 16 && r.n > 0; ++k) {
        tt_meas m;
        tt_ref ref;
        tt_output out;
        tt_real dt;
        tt_status st;
        rd_sample(&r, TT_R(1.5), 1, &m, &ref, &dt);
        if (law < 2) {
            rs0 = rs;
            st = tt_rastc_step(&rp, &rs, &m, &ref, dt, &out);
            if (st != TT_OK && memcmp(&rs0, &rs, sizeof rs) != 0) abort(); /* state corrupted */
        } else {
            ss0 = ss;
            st = tt_smc_step(&sp, &ss, &m, &ref, dt, &out);
            if (st != TT_OK && memcmp(&ss0, &ss, sizeof ss) != 0) abort();
        }
        if (st == TT_OK) {
            if (!finite3(out.u)) abort(); /* a success must give a finite torque */
            for (i = 0; i < 3; ++i) {
                if (rp.outer.u_max[i] > 0 && tt_fabs(out.u[i]) > rp.outer.u_max[i]) abort();
                last[i] = out.u[i];
            }
        } else {
            for (i = 0; i < 3; ++i)
                if (memcmp(&out.u[i], &last[i], sizeof last[i]) != 0) abort(); /* hold the last torque */
        }
    }
    return 0;
}

/* smc_internal.h - the step of the SMC baseline (tt_smc.h) as an inline body with the trig of the
 * measured attitude given, shared by smc.c (one world) and the batch engine (core/src/sim/batch.c,
 * many worlds side by side), so that both run the very same operations. Not part of the public API. */
#ifndef TILTRI_SMC_INTERNAL_H
#define TILTRI_SMC_INTERNAL_H

#include "tiltri/flight/tt_smc.h"
#include "outer_internal.h"

/* tt_smc_step (p, s, m, ref, out not NULL); tr: the trig of m->Z (tt_outer_trig_of) in the batch
 * engine, unused (NULL) otherwise (TT_OUTER_EVAL) */
TT_INLINE tt_status tt_smc_step_trig(const tt_smc_params *p, tt_smc_state *s, const tt_meas *m, const tt_ref *ref,
                                     tt_real dt, const tt_outer_trig *tr, tt_output *out)
{
    tt_outer_terms o;
    tt_real e0n[3];
    tt_status st;
    int i, sat[3];

    st = TT_INPUTS_CHECK(m, ref, dt);
    if (st == TT_OK) st = TT_OUTER_EVAL(&p->outer, s->e0, m, ref, tr, &o);

    if (st == TT_OK) {
        for (i = 0; i < 3; ++i) {
            out->e1[i] = o.e1[i];
            out->e2[i] = o.e2[i];
            out->v[i] = p->eta[i] * tt_sign(o.e2[i]);
            out->u[i] = p->outer.J[i]
                        * (o.x2c_dot[i] - o.f[i] - p->outer.k2[i] * o.e2[i] - o.RinvT_e1[i] - out->v[i]);
            e0n[i] = s->e0[i] + dt * o.e1[i];
        }
        out->th1_hat = 0;
        out->th2_hat = 0;
        out->r = 0;
        out->theta_norm = 0;
        if (TT_SATURATE(&p->outer, out->u, sat) && p->outer.anti_windup)
            for (i = 0; i < 3; ++i)
                if (tt_winds_up(sat, i, -o.e1[i])) e0n[i] = s->e0[i]; /* du_i/de0_i < 0 */
        if (!tt_all_finite(out->u, 3) || !tt_all_finite(e0n, 3)) st = TT_ERR_OUTPUT_NONFINITE;
    }
    if (st != TT_OK) {
        tt_hold(s->u_last, out);
        return st;
    }
    for (i = 0; i < 3; ++i) {
        s->e0[i] = e0n[i];
        s->u_last[i] = out->u[i];
    }
    return TT_OK;
}

#endif /* TILTRI_SMC_INTERNAL_H */

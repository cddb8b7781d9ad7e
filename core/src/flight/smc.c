/* smc.c - first-order sliding-mode baseline on s = e2 (docs/model.md). */
#include "tiltri/flight/tt_smc.h"

tt_status tt_smc_check(const tt_smc_params *p, const char **field)
{
    tt_status st;
    if (!p) return TT_ERR_NULL;
    st = tt_outer_params_check(&p->outer, field);
    if (st != TT_OK) return st;
    if (!tt_positive3(p->eta)) return tt_reject(field, "eta");
    return TT_OK;
}

tt_status tt_smc_init(const tt_smc_params *p, tt_smc_state *s)
{
    tt_status st;
    if (!p || !s) return TT_ERR_NULL;
    st = tt_smc_check(p, 0);
    if (st != TT_OK) return st;
    tt_smc_reset(p, s);
    return TT_OK;
}

void tt_smc_reset(const tt_smc_params *p, tt_smc_state *s)
{
    int i;
    (void)p;
    for (i = 0; i < 3; ++i) {
        s->e0[i] = 0;
        s->u_last[i] = 0;
    }
}

tt_status tt_smc_step(const tt_smc_params *p, tt_smc_state *s, const tt_meas *m, const tt_ref *ref,
                      tt_real dt, tt_output *out)
{
    tt_outer_terms o;
    tt_real e0n[3];
    tt_status st;
    int i, sat[3];

    if (!p || !s || !m || !ref || !out) return TT_ERR_NULL;
    st = tt_inputs_check(m, ref, dt);
    if (st == TT_OK) st = tt_outer_eval(&p->outer, s->e0, m, ref, &o);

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
        if (tt_saturate(&p->outer, out->u, sat) && p->outer.anti_windup)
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

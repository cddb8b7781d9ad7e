/* smc.c - first-order sliding-mode baseline on s = e2 (docs/model.md). */
#include "tiltri/flight/tt_smc.h"
#include "smc_internal.h"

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
    if (!p || !s || !m || !ref || !out) return TT_ERR_NULL;
    return tt_smc_step_trig(p, s, m, ref, dt, 0, out); /* tt_outer_eval takes the trig */
}

/*
 * astsmc.c - adaptive-gain super-twisting (Shtessel, Taleb, Plestan, Automatica 2012) on s = e2,
 * componentwise, with the outer loop of docs/model.md (R^-T e1 cross term, D2).
 */
#include "tiltri/flight/tt_astsmc.h"

static int positive(tt_real x) { return x > 0 && tt_isfinite(x); }

tt_status tt_astsmc_check(const tt_astsmc_params *p, const char **field)
{
    tt_status st;
    if (!p) return TT_ERR_NULL;
    st = tt_outer_params_check(&p->outer, field);
    if (st != TT_OK) return st;
    if (!positive(p->omega1)) return tt_reject(field, "omega1");
    if (!positive(p->gamma1)) return tt_reject(field, "gamma1");
    if (!positive(p->mu)) return tt_reject(field, "mu");
    if (!positive(p->alpha_m)) return tt_reject(field, "alpha_m");
    if (!positive(p->eta)) return tt_reject(field, "eta");
    if (!positive(p->eps)) return tt_reject(field, "eps");
    if (!positive(p->lambda)) return tt_reject(field, "lambda");
    if (!tt_isfinite(p->alpha_0) || !(p->alpha_0 >= p->alpha_m)) return tt_reject(field, "alpha_0");
    return TT_OK;
}

tt_status tt_astsmc_init(const tt_astsmc_params *p, tt_astsmc_state *s)
{
    tt_status st;
    if (!p || !s) return TT_ERR_NULL;
    st = tt_astsmc_check(p, 0);
    if (st != TT_OK) return st;
    tt_astsmc_reset(p, s);
    return TT_OK;
}

void tt_astsmc_reset(const tt_astsmc_params *p, tt_astsmc_state *s)
{
    int i;
    for (i = 0; i < 3; ++i) {
        s->e0[i] = 0;
        s->z[i] = 0;
        s->alpha[i] = p->alpha_0;
        s->u_last[i] = 0;
    }
}

tt_real tt_astsmc_v(tt_real alpha, tt_real z, tt_real s)
{
    return alpha * tt_sqrt(tt_fabs(s)) * tt_sign(s) + z;
}

tt_real tt_astsmc_beta(const tt_astsmc_params *p, tt_real alpha)
{
    return TT_R(2.0) * p->eps * alpha + p->lambda + TT_R(4.0) * p->eps * p->eps;
}

void tt_astsmc_advance(const tt_astsmc_params *p, tt_real s, tt_real dt, int hold_z, int hold_alpha_up,
                       tt_real *alpha, tt_real *z)
{
    const tt_real a = *alpha;
    tt_real an;
    if (!hold_z) *z += dt * tt_astsmc_beta(p, a) * tt_sign(s);
    if (a > p->alpha_m) {
        an = a + dt * p->omega1 * tt_sqrt(TT_R(0.5) * p->gamma1) * tt_sign(tt_fabs(s) - p->mu);
        if (an < p->alpha_m) an = p->alpha_m; /* the step ends on the floor, never below it */
    } else {
        an = a + dt * p->eta;
    }
    if (hold_alpha_up && an > a) an = a;
    *alpha = an;
}

tt_status tt_astsmc_step(const tt_astsmc_params *p, tt_astsmc_state *s, const tt_meas *m,
                         const tt_ref *ref, tt_real dt, tt_output *out)
{
    tt_outer_terms o;
    tt_real e0n[3], zn[3], an[3], amax;
    tt_status st;
    int i, imax, sat[3] = {0, 0, 0}, limited;

    if (!p || !s || !m || !ref || !out) return TT_ERR_NULL;
    st = tt_inputs_check(m, ref, dt);
    if (st == TT_OK) st = tt_outer_eval(&p->outer, s->e0, m, ref, &o);
    if (st != TT_OK) {
        tt_hold(s->u_last, out);
        return st;
    }

    imax = 0;
    for (i = 0; i < 3; ++i) {
        out->e1[i] = o.e1[i];
        out->e2[i] = o.e2[i];
        out->v[i] = tt_astsmc_v(s->alpha[i], s->z[i], o.e2[i]);
        out->u[i] = p->outer.J[i]
                    * (o.x2c_dot[i] - o.f[i] - p->outer.k2[i] * o.e2[i] - o.RinvT_e1[i] - out->v[i]);
        if (s->alpha[i] > s->alpha[imax]) imax = i;
    }
    amax = s->alpha[imax];

    /* Torque limit; anti-windup holds what would deepen a saturated axis (signs in tt_astsmc.h). */
    limited = tt_saturate(&p->outer, out->u, sat) && p->outer.anti_windup;
    for (i = 0; i < 3; ++i) {
        const int hold_e0 = limited && tt_winds_up(sat, i, -o.e1[i]);
        const int hold_z = limited && tt_winds_up(sat, i, -tt_sign(o.e2[i]));
        const int hold_up = limited && tt_winds_up(sat, i, -tt_sign(o.e2[i]));
        e0n[i] = hold_e0 ? s->e0[i] : s->e0[i] + dt * o.e1[i];
        zn[i] = s->z[i];
        an[i] = s->alpha[i];
        tt_astsmc_advance(p, o.e2[i], dt, hold_z, hold_up, &an[i], &zn[i]);
    }

    out->th1_hat = amax;
    out->th2_hat = tt_astsmc_beta(p, amax);
    out->r = 0;
    out->theta_norm = 0;

    /* Commit only a finite new state: otherwise hold and report. */
    if (!tt_all_finite(out->u, 3) || !tt_all_finite(out->v, 3) || !tt_all_finite(e0n, 3)
        || !tt_all_finite(zn, 3) || !tt_all_finite(an, 3)) {
        tt_hold(s->u_last, out);
        return TT_ERR_OUTPUT_NONFINITE;
    }
    for (i = 0; i < 3; ++i) {
        s->e0[i] = e0n[i];
        s->z[i] = zn[i];
        s->alpha[i] = an[i];
        s->u_last[i] = out->u[i];
    }
    return TT_OK;
}

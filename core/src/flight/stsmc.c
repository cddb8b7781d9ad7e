/* stsmc.c - fixed-gain super-twisting SMC on s = e2, componentwise (tt_stsmc.h). */
#include "tiltri/flight/tt_stsmc.h"

tt_status tt_stsmc_check(const tt_stsmc_params *p, const char **field)
{
    tt_status st;
    if (!p) return TT_ERR_NULL;
    st = tt_outer_params_check(&p->outer, field);
    if (st != TT_OK) return st;
    if (!tt_positive3(p->k1)) return tt_reject(field, "k1");
    if (!tt_positive3(p->k2)) return tt_reject(field, "k2");
    return TT_OK;
}

tt_status tt_stsmc_init(const tt_stsmc_params *p, tt_stsmc_state *s)
{
    tt_status st;
    if (!p || !s) return TT_ERR_NULL;
    st = tt_stsmc_check(p, 0);
    if (st != TT_OK) return st;
    tt_stsmc_reset(p, s);
    return TT_OK;
}

void tt_stsmc_reset(const tt_stsmc_params *p, tt_stsmc_state *s)
{
    int i;
    (void)p;
    for (i = 0; i < 3; ++i) {
        s->e0[i] = 0;
        s->z[i] = 0;
        s->u_last[i] = 0;
    }
}

void tt_stsmc_twist(tt_real k1, tt_real k2, tt_real s, tt_real z, tt_real dt, tt_real *v, tt_real *z_next)
{
    const tt_real sg = tt_sign(s);
    *v = k1 * tt_sqrt(tt_fabs(s)) * sg + z;
    *z_next = z + dt * k2 * sg;
}

int tt_stsmc_levant_ok(tt_real k1, tt_real k2, tt_real L)
{
    if (!tt_isfinite(k1) || !tt_isfinite(k2) || !tt_isfinite(L) || !(L >= 0) || !(k1 > 0)) return 0;
    if (!(k2 > L)) return 0;
    return k1 * k1 * (k2 - L) >= TT_R(4.0) * L * (k2 + L);
}

tt_status tt_stsmc_step(const tt_stsmc_params *p, tt_stsmc_state *s, const tt_meas *m,
                        const tt_ref *ref, tt_real dt, tt_output *out)
{
    tt_outer_terms o;
    tt_real e0n[3], zn[3];
    tt_status st;
    int i, sat[3];

    if (!p || !s || !m || !ref || !out) return TT_ERR_NULL;
    st = tt_inputs_check(m, ref, dt);
    if (st == TT_OK) st = tt_outer_eval(&p->outer, s->e0, m, ref, &o);

    if (st == TT_OK) {
        for (i = 0; i < 3; ++i) {
            out->e1[i] = o.e1[i];
            out->e2[i] = o.e2[i];
            tt_stsmc_twist(p->k1[i], p->k2[i], o.e2[i], s->z[i], dt, &out->v[i], &zn[i]);
            out->u[i] = p->outer.J[i]
                        * (o.x2c_dot[i] - o.f[i] - p->outer.k2[i] * o.e2[i] - o.RinvT_e1[i] - out->v[i]);
            e0n[i] = s->e0[i] + dt * o.e1[i];
        }
        out->th1_hat = 0;
        out->th2_hat = 0;
        out->r = 0;
        out->theta_norm = 0;
        if (tt_saturate(&p->outer, out->u, sat) && p->outer.anti_windup)
            for (i = 0; i < 3; ++i) {
                if (tt_winds_up(sat, i, -o.e1[i])) e0n[i] = s->e0[i];          /* du_i/de0_i < 0 */
                if (tt_winds_up(sat, i, -(zn[i] - s->z[i]))) zn[i] = s->z[i]; /* du_i/dz_i = -J_i */
            }
        if (!tt_all_finite(out->u, 3) || !tt_all_finite(e0n, 3) || !tt_all_finite(zn, 3))
            st = TT_ERR_OUTPUT_NONFINITE;
    }
    if (st != TT_OK) {
        tt_hold(s->u_last, out);
        return st;
    }
    for (i = 0; i < 3; ++i) {
        s->e0[i] = e0n[i];
        s->z[i] = zn[i];
        s->u_last[i] = out->u[i];
    }
    return TT_OK;
}

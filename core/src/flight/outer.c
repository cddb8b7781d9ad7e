/*
 * outer.c - attitude loop of Chao et al. (2024), eqs (11)-(14), shared by
 * RASTC, RASTC without CUC and the SMC baseline.
 */
#include "tiltri/flight/tt_outer.h"

/* One row per tt_status, indexed by its code: the enum's name and what it means. */
static const struct {
    const char *name;
    const char *text;
} status_table[TT_STATUS_COUNT] = {
    {"TT_OK", "ok"},
    {"TT_ERR_NULL", "null pointer"},
    {"TT_ERR_PARAM", "invalid parameter"},
    {"TT_ERR_DT", "invalid time step"},
    {"TT_ERR_INPUT_NONFINITE", "non-finite measurement or reference"},
    {"TT_ERR_SINGULAR", "attitude at gimbal lock"},
    {"TT_ERR_OUTPUT_NONFINITE", "non-finite control output"},
    {"TT_ERR_PLANT_NONFINITE", "non-finite plant state"},
    {"TT_ERR_CALLBACK", "external controller failed"},
    {"TT_ERR_ENVELOPE", "attitude left its envelope"},
    {"TT_STOP_LANDED", "landed"},
    {"TT_STOP_CRASHED", "crashed into the ground"},
};

const char *tt_status_str(int status)
{
    return status >= 0 && status < TT_STATUS_COUNT ? status_table[status].text : "unknown status";
}

const char *tt_status_name(int status)
{
    return status >= 0 && status < TT_STATUS_COUNT ? status_table[status].name : 0;
}

int tt_positive3(const tt_real v[3])
{
    return tt_all_finite(v, 3) && v[0] > 0 && v[1] > 0 && v[2] > 0;
}

tt_status tt_reject(const char **field, const char *name)
{
    if (field) *field = name;
    return TT_ERR_PARAM;
}

tt_status tt_outer_params_check(const tt_outer_params *p, const char **field)
{
    if (!p) return TT_ERR_NULL;
    if (!tt_positive3(p->J)) return tt_reject(field, "outer.J");
    if (!tt_positive3(p->k0)) return tt_reject(field, "outer.k0");
    if (!tt_positive3(p->k1)) return tt_reject(field, "outer.k1");
    if (!tt_positive3(p->k2)) return tt_reject(field, "outer.k2");
    if (!tt_all_finite(p->u_max, 3) || p->u_max[0] < 0 || p->u_max[1] < 0 || p->u_max[2] < 0)
        return tt_reject(field, "outer.u_max");
    if (p->anti_windup != 0 && p->anti_windup != 1) return tt_reject(field, "outer.anti_windup");
    return TT_OK;
}

tt_status tt_inputs_check(const tt_meas *m, const tt_ref *ref, tt_real dt)
{
    if (!(dt > 0) || !tt_isfinite(dt)) return TT_ERR_DT;
    if (!tt_all_finite(m->Z, 3) || !tt_all_finite(m->Omega, 3) || !tt_all_finite(ref->yd, 3)
        || !tt_all_finite(ref->yd_dot, 3) || !tt_all_finite(ref->yd_ddot, 3))
        return TT_ERR_INPUT_NONFINITE;
    return TT_OK;
}

int tt_saturate(const tt_outer_params *p, tt_real u[3], int sat[3])
{
    int i, any = 0;
    for (i = 0; i < 3; ++i) {
        const tt_real m = p->u_max[i];
        sat[i] = 0;
        if (m > 0 && u[i] > m) {
            u[i] = m;
            sat[i] = 1;
        } else if (m > 0 && u[i] < -m) {
            u[i] = -m;
            sat[i] = -1;
        }
        any |= sat[i] != 0;
    }
    return any;
}

tt_status tt_outer_eval(const tt_outer_params *p, const tt_real e0[3], const tt_meas *m,
                        const tt_ref *ref, tt_outer_terms *o)
{
    const tt_real *Z = m->Z, *W = m->Omega;
    const tt_real sphi = tt_sin(Z[0]), cphi = tt_cos(Z[0]);
    const tt_real sth = tt_sin(Z[1]), cth = tt_cos(Z[1]);
    tt_real tth, secth, Zdot[3], w[3], wdot[3], x2c[3], JW[3];
    int i;

    if (tt_fabs(cth) < TT_GIMBAL_COS_MIN) return TT_ERR_SINGULAR;
    secth = TT_R(1.0) / cth;
    tth = sth * secth;

    /* (5): Z_dot = R^-1 Omega, closed form of the inverse of (2) */
    Zdot[0] = W[0] + sphi * tth * W[1] + cphi * tth * W[2];
    Zdot[1] = cphi * W[1] - sphi * W[2];
    Zdot[2] = (sphi * W[1] + cphi * W[2]) * secth;

    for (i = 0; i < 3; ++i) {
        o->e1[i] = Z[i] - ref->yd[i];                                   /* (11) */
        w[i] = -p->k0[i] * e0[i] - p->k1[i] * o->e1[i] + ref->yd_dot[i]; /* (13) bracket */
        /* d/dt of the bracket: e0_dot = e1, e1_dot = Z_dot - yd_dot (12) */
        wdot[i] = -p->k0[i] * o->e1[i] - p->k1[i] * (Zdot[i] - ref->yd_dot[i]) + ref->yd_ddot[i];
    }

    /* (13): x2c = R(Z) w with R of (2) */
    x2c[0] = w[0] - sth * w[2];
    x2c[1] = cphi * w[1] + cth * sphi * w[2];
    x2c[2] = -sphi * w[1] + cth * cphi * w[2];

    /* x2c_dot = R_dot w + R w_dot, R_dot = dR/dphi phi_dot + dR/dtheta theta_dot
     * (docs/model.md V: exact chain rule, no numerical differentiation) */
    {
        const tt_real pd = Zdot[0], td = Zdot[1];
        o->x2c_dot[0] = -cth * td * w[2] + (wdot[0] - sth * wdot[2]);
        o->x2c_dot[1] = -sphi * pd * w[1] + (cth * cphi * pd - sth * sphi * td) * w[2]
                        + (cphi * wdot[1] + cth * sphi * wdot[2]);
        o->x2c_dot[2] = -cphi * pd * w[1] + (-cth * sphi * pd - sth * cphi * td) * w[2]
                        + (-sphi * wdot[1] + cth * cphi * wdot[2]);
    }

    for (i = 0; i < 3; ++i) {
        o->e2[i] = W[i] - x2c[i];
        JW[i] = p->J[i] * W[i];
        o->g[i] = TT_R(1.0) / p->J[i]; /* (4): g = J^-1 */
    }

    /* (4): f = -J^-1 (Omega x J Omega) */
    o->f[0] = -(W[1] * JW[2] - W[2] * JW[1]) * o->g[0];
    o->f[1] = -(W[2] * JW[0] - W[0] * JW[2]) * o->g[1];
    o->f[2] = -(W[0] * JW[1] - W[1] * JW[0]) * o->g[2];

    /* docs/model.md D2: the cross term of (37) is cancelled by R^-T e1 = (R^-1)^T e1 */
    o->RinvT_e1[0] = o->e1[0];
    o->RinvT_e1[1] = sphi * tth * o->e1[0] + cphi * o->e1[1] + sphi * secth * o->e1[2];
    o->RinvT_e1[2] = cphi * tth * o->e1[0] - sphi * o->e1[1] + cphi * secth * o->e1[2];
    return TT_OK;
}

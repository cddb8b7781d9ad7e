/* geometric.c - geometric attitude tracking on SO(3), Lee, Leok, McClamroch 2010 (tt_geometric.h). */
#include "tiltri/flight/tt_geometric.h"

tt_status tt_geometric_check(const tt_geometric_params *p, const char **field)
{
    tt_status st;
    if (!p) return TT_ERR_NULL;
    st = tt_outer_params_check(&p->outer, field);
    if (st != TT_OK) return st;
    if (!tt_positive3(p->k_R)) return tt_reject(field, "k_R");
    if (!tt_positive3(p->k_Omega)) return tt_reject(field, "k_Omega");
    return TT_OK;
}

tt_status tt_geometric_init(const tt_geometric_params *p, tt_geometric_state *s)
{
    tt_status st;
    if (!p || !s) return TT_ERR_NULL;
    st = tt_geometric_check(p, 0);
    if (st != TT_OK) return st;
    tt_geometric_reset(p, s);
    return TT_OK;
}

void tt_geometric_reset(const tt_geometric_params *p, tt_geometric_state *s)
{
    (void)p;
    s->u_last[0] = s->u_last[1] = s->u_last[2] = 0;
}

void tt_geometric_rotation(const tt_real Z[3], tt_real R[3][3])
{
    const tt_real sp = tt_sin(Z[0]), cp = tt_cos(Z[0]), st = tt_sin(Z[1]), ct = tt_cos(Z[1]);
    const tt_real ss = tt_sin(Z[2]), cs = tt_cos(Z[2]);
    R[0][0] = ct * cs;
    R[0][1] = sp * st * cs - cp * ss;
    R[0][2] = cp * st * cs + sp * ss;
    R[1][0] = ct * ss;
    R[1][1] = sp * st * ss + cp * cs;
    R[1][2] = cp * st * ss - sp * cs;
    R[2][0] = -st;
    R[2][1] = sp * ct;
    R[2][2] = cp * ct;
}

/* Omega_d = W(y_d) y_d' and Omega_d' = W y_d'' + W' y_d', W of (2) (Euler rates to body rates) */
static void desired_rates(const tt_ref *ref, tt_real Wd[3], tt_real Wd_dot[3])
{
    const tt_real sp = tt_sin(ref->yd[0]), cp = tt_cos(ref->yd[0]), st = tt_sin(ref->yd[1]), ct = tt_cos(ref->yd[1]);
    const tt_real *z1 = ref->yd_dot, *z2 = ref->yd_ddot;
    const tt_real pd = z1[0], td = z1[1];
    Wd[0] = z1[0] - st * z1[2];
    Wd[1] = cp * z1[1] + ct * sp * z1[2];
    Wd[2] = -sp * z1[1] + ct * cp * z1[2];
    Wd_dot[0] = z2[0] - st * z2[2] - ct * td * z1[2];
    Wd_dot[1] = cp * z2[1] + ct * sp * z2[2] - sp * pd * z1[1] + (-st * td * sp + ct * cp * pd) * z1[2];
    Wd_dot[2] = -sp * z2[1] + ct * cp * z2[2] - cp * pd * z1[1] + (-st * td * cp - ct * sp * pd) * z1[2];
}

static void cross(const tt_real a[3], const tt_real b[3], tt_real c[3])
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

tt_status tt_geometric_step(const tt_geometric_params *p, tt_geometric_state *s, const tt_meas *m,
                            const tt_ref *ref, tt_real dt, tt_output *out)
{
    tt_real R[3][3], Rd[3][3], E[3][3], Od[3], Od_dot[3], q[3], q_dot[3], JOm[3], gyro[3], OmQ[3];
    tt_status st;
    int i, j, k, sat[3];

    if (!p || !s || !m || !ref || !out) return TT_ERR_NULL;
    st = tt_inputs_check(m, ref, dt);
    if (st != TT_OK) {
        tt_hold(s->u_last, out);
        return st;
    }
    tt_geometric_rotation(m->Z, R);
    tt_geometric_rotation(ref->yd, Rd);
    for (i = 0; i < 3; ++i) /* E = Rd^T R */
        for (j = 0; j < 3; ++j) E[i][j] = Rd[0][i] * R[0][j] + Rd[1][i] * R[1][j] + Rd[2][i] * R[2][j];
    desired_rates(ref, Od, Od_dot);
    for (i = 0; i < 3; ++i) { /* q = R^T Rd Omega_d = E^T Omega_d, likewise Omega_d' */
        q[i] = q_dot[i] = 0;
        for (k = 0; k < 3; ++k) {
            q[i] += E[k][i] * Od[k];
            q_dot[i] += E[k][i] * Od_dot[k];
        }
    }
    out->v[0] = TT_R(0.5) * (E[2][1] - E[1][2]); /* (10): e_R = 1/2 vee(E - E^T) */
    out->v[1] = TT_R(0.5) * (E[0][2] - E[2][0]);
    out->v[2] = TT_R(0.5) * (E[1][0] - E[0][1]);
    for (i = 0; i < 3; ++i) {
        out->e1[i] = m->Z[i] - ref->yd[i];
        out->e2[i] = m->Omega[i] - q[i]; /* (11) */
        JOm[i] = p->outer.J[i] * m->Omega[i];
    }
    cross(m->Omega, JOm, gyro);
    cross(m->Omega, q, OmQ);
    for (i = 0; i < 3; ++i) /* (16) */
        out->u[i] = -p->k_R[i] * out->v[i] - p->k_Omega[i] * out->e2[i] + gyro[i]
                    - p->outer.J[i] * (OmQ[i] - q_dot[i]);
    out->th1_hat = 0;
    out->th2_hat = 0;
    out->r = 0;
    out->theta_norm = 0;
    tt_saturate(&p->outer, out->u, sat);
    if (!tt_all_finite(out->u, 3)) {
        tt_hold(s->u_last, out);
        return TT_ERR_OUTPUT_NONFINITE;
    }
    for (i = 0; i < 3; ++i) s->u_last[i] = out->u[i];
    return TT_OK;
}

/* rastc_internal.h - the RASTC step (tt_rastc.h) as inline pieces, shared by rastc.c (one world)
 * and the batch engine (core/src/sim/batch.c, many worlds side by side), so that both run the very
 * same operations. Not part of the public API.
 *
 * A step is tt_rastc_front (errors, outer loop, super-twisting terms and, with CUC, the network's
 * input), the activations (tt_rbf_phi: tt_rbf_moments, then per node tt_rbf_arg and tt_rbf_act, the
 * step's exp calls) and tt_rastc_back (network output and update, controller states, torque limit
 * and anti-windup, commit). The batch engine runs the exp calls between the two in a scalar pass. */
#ifndef TILTRI_RASTC_INTERNAL_H
#define TILTRI_RASTC_INTERNAL_H

#include "tiltri/flight/tt_rastc.h"
#include "outer_internal.h"

#ifndef TT_NODE_UNROLL
#define TT_NODE_UNROLL
#endif

#ifdef TT_BATCH_BUILD
#define TT_ST_CHI(u1, u2, e2, c1, c2) tt_st_chi_inline(u1, u2, e2, c1, c2)
#else
#define TT_ST_CHI(u1, u2, e2, c1, c2) tt_st_chi(u1, u2, e2, c1, c2)
#endif

/* What tt_rastc_front leaves for the rest of the step. */
typedef struct {
    tt_real e1[3], e2[3];     /* the outer loop's errors                  [rad], [rad/s] */
    tt_real ge2[3];           /* g e2 = J^-1 e2                                          */
    tt_real chi1[3], chi2[3]; /* (25)                                                    */
    tt_real th2;              /* th2_hat, algebraic in th1_hat                           */
    tt_real zn[TT_RBF_INPUTS]; /* with CUC: the network's input Z_N                    */
} tt_rastc_mid;

/* the mean of the 7 network inputs and the sum of their squared deviations (tt_rbf_phi) */
TT_INLINE void tt_rbf_moments(const tt_real zn[TT_RBF_INPUTS], tt_real *mean, tt_real *var)
{
    tt_real m = 0, v = 0;
    int i;
    for (i = 0; i < TT_RBF_INPUTS; ++i) m += zn[i];
    m /= (tt_real)TT_RBF_INPUTS;
    for (i = 0; i < TT_RBF_INPUTS; ++i) v += (zn[i] - m) * (zn[i] - m);
    *mean = m;
    *var = v;
}

/* the exponent of node j's activation (23) from the moments (docs/model.md D3) */
TT_INLINE tt_real tt_rbf_arg(const tt_rastc_params *p, int j, tt_real mean, tt_real var)
{
    const tt_real inv_s2 = TT_R(1.0) / (p->sigma * p->sigma);
    const tt_real dm = mean - p->mu[j];
    return -(var + (tt_real)TT_RBF_INPUTS * dm * dm) * inv_s2;
}

/* (23); an activation with exponent at or below TT_PHI_LOG_MIN is 0: no subnormal arithmetic downstream */
TT_INLINE tt_real tt_rbf_act(tt_real arg) { return arg > TT_PHI_LOG_MIN ? tt_exp(arg) : 0; }

/* tt_st_chi */
TT_INLINE void tt_st_chi_inline(tt_real ups1, tt_real ups2, const tt_real e2[3], tt_real chi1[3], tt_real chi2[3])
{
    tt_real a = tt_fabs(e2[0]), unit[3], half[3]; /* e2/|e2| and e2/|e2|^(1/2) */
    int i;
    if (tt_fabs(e2[1]) > a) a = tt_fabs(e2[1]);
    if (tt_fabs(e2[2]) > a) a = tt_fabs(e2[2]);
    if (a > TT_CHI_DIRECT_MIN && a < TT_CHI_DIRECT_MAX) {
        /* |e2|^2 neither underflows nor overflows: the short dependency chain */
        const tt_real q = TT_R(1.0) / tt_sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
        const tt_real h = tt_sqrt(q);
        for (i = 0; i < 3; ++i) {
            unit[i] = e2[i] * q;
            half[i] = e2[i] * h;
        }
    } else if (a > 0) {
        /* tiny or huge e2: scale by its largest component a, so that |e2| = a |s| with
         * |s| in [1, sqrt 3] is formed without squaring a number outside tt_real's range */
        tt_real sc[3], ns, h;
        for (i = 0; i < 3; ++i) sc[i] = e2[i] / a;
        ns = tt_sqrt(sc[0] * sc[0] + sc[1] * sc[1] + sc[2] * sc[2]);
        h = tt_sqrt(a / ns);
        for (i = 0; i < 3; ++i) {
            unit[i] = sc[i] / ns;
            half[i] = sc[i] * h;
        }
    } else {
        for (i = 0; i < 3; ++i) unit[i] = half[i] = 0; /* docs/model.md D5: both terms are 0 at e2 = 0 */
    }
    for (i = 0; i < 3; ++i) {
        chi1[i] = ups1 * half[i] + ups2 * e2[i];                                                       /* (25) */
        chi2[i] = TT_R(0.5) * ups1 * ups1 * unit[i] + TT_R(1.5) * ups1 * ups2 * half[i] + ups2 * ups2 * e2[i]; /* (25) */
    }
}

/* The first part of a step (p, s, m, ref, out not NULL), tr the trig of m->Z: the checks and the
 * outer loop (on a failure their status, nothing else done), then out's e1, e2, v and the torque
 * before the network's terms, and *q. */
TT_INLINE tt_status tt_rastc_front(const tt_rastc_params *p, const tt_rastc_state *s, const tt_meas *m,
                                   const tt_ref *ref, tt_real dt, const tt_outer_trig *tr, tt_output *out,
                                   tt_rastc_mid *q)
{
    tt_outer_terms o;
    tt_status st;
    int i;

    st = TT_INPUTS_CHECK(m, ref, dt);
    if (st == TT_OK) st = TT_OUTER_EVAL(&p->outer, s->e0, m, ref, tr, &o);
    if (st != TT_OK) return st;

    TT_ST_CHI(p->ups1, p->ups2, o.e2, q->chi1, q->chi2);
    /* docs/model.md D1: th2_hat follows th1_hat algebraically (Shtessel, Taleb, Plestan 2012) */
    q->th2 = p->kappa + TT_R(4.0) * p->eps1 * p->eps1 + TT_R(2.0) * p->eps1 * s->th1_hat;

    for (i = 0; i < 3; ++i) {
        const tt_real *J = p->outer.J;
        q->e1[i] = out->e1[i] = o.e1[i];
        q->e2[i] = out->e2[i] = o.e2[i];
        out->v[i] = s->th1_hat * q->chi1[i] + s->zint[i]; /* (24) v */
        q->ge2[i] = o.g[i] * o.e2[i];                     /* g e2 = J^-1 e2 */
        /* (24): u = g^-1 [-v - k2 e2 - R^-T e1 - f + x2c_dot] ... (docs/model.md D2) */
        out->u[i] = J[i] * (-out->v[i] - p->outer.k2[i] * o.e2[i] - o.RinvT_e1[i] - o.f[i] + o.x2c_dot[i]);
    }
    if (p->cuc) {
        for (i = 0; i < 3; ++i) {
            q->zn[i] = m->Z[i] + m->Omega[i]; /* Z_N = [Z + Omega; e2; r], (69) and docs/model.md D3 */
            q->zn[3 + i] = o.e2[i];
        }
        q->zn[6] = s->r;
    }
    return TT_OK;
}

/* The rest of a step after tt_rastc_front returned TT_OK, phi the activations (with CUC): the
 * network's terms of u and its update (27), the controller states by one Euler step, the torque
 * limit and anti-windup, the telemetry, and the commit of a finite new state (otherwise the last
 * torque held and TT_ERR_OUTPUT_NONFINITE). */
TT_INLINE tt_status tt_rastc_back(const tt_rastc_params *p, tt_rastc_state *s, const tt_meas *m, tt_real dt,
                                  const tt_rastc_mid *q, const tt_real phi[TT_RBF_MAX_NODES], tt_output *out)
{
    tt_real th1n, rn, c1, chi12, rho, Thn[TT_RBF_MAX_NODES][3], e0n[3], zintn[3];
    tt_real n2[3] = {0, 0, 0}, nan_probe[3] = {0, 0, 0};
    int sat[3];
    int i, j;

    if (p->cuc) {
        /* (27) by Euler: Theta + dt Gamma (Phi (g e2)^T - lambda Theta) = keep Theta + dt Gamma Phi (g e2)^T */
        const tt_real gain = dt * p->Gamma_Theta, keep = TT_R(1.0) - gain * p->lambda_Theta;
        tt_real tphi[3] = {0, 0, 0};
        /* one pass over the weights: Theta_hat^T Phi of (24), their norm, their update, and a
         * finite check of the update (x * 0 is 0 for finite x, NaN otherwise) */
        TT_NODE_UNROLL
        for (j = 0; j < p->n_nodes; ++j) {
            const tt_real gphi = gain * phi[j];
            for (i = 0; i < 3; ++i) {
                const tt_real w = s->Theta_hat[j][i], wn = keep * w + gphi * q->ge2[i];
                tphi[i] += w * phi[j];
                n2[i] += w * w;
                nan_probe[i] += wn * 0;
                Thn[j][i] = tt_fabs(wn) < TT_WEIGHT_FLUSH ? 0 : wn; /* flush a weight decayed by the leakage */
            }
        }
        for (i = 0; i < 3; ++i) out->u[i] -= tphi[i] + TT_R(0.25) * q->ge2[i]; /* (24): - Theta_hat^T Phi - (1/4) g e2 */
    } else {
        TT_NODE_UNROLL
        for (j = 0; j < p->n_nodes; ++j)
            for (i = 0; i < 3; ++i) n2[i] += s->Theta_hat[j][i] * s->Theta_hat[j][i];
    }

    /* Controller states: one explicit Euler step, derivatives at the current sample. */
    c1 = TT_R(1.0) / (TT_R(1.0) + TT_R(4.0) * p->eps1 * p->eps1);
    chi12 = q->chi1[0] * q->chi2[0] + q->chi1[1] * q->chi2[1] + q->chi1[2] * q->chi2[2];
    rho = 0; /* (16): rho(x) = x^T x, x = [Z; Omega] */
    for (i = 0; i < 3; ++i) rho += m->Z[i] * m->Z[i] + m->Omega[i] * m->Omega[i];
    for (i = 0; i < 3; ++i) {
        e0n[i] = s->e0[i] + dt * q->e1[i];          /* e0_dot = e1 */
        zintn[i] = s->zint[i] + dt * q->th2 * q->chi2[i]; /* (24): integral of th2_hat chi2 */
    }
    th1n = s->th1_hat + dt * (TT_R(2.0) * p->kappa * c1 * chi12 - p->gamma_th1 * c1 * s->th1_hat); /* (26) */
    rn = s->r + dt * (-p->gamma0 * s->r + rho); /* (16) */

    /* Torque limit, and anti-windup: hold each state whose update would push a saturated
     * axis further (docs/model.md). Signs of the effect on u_i: e0_i enters through x2c with
     * du_i/de0_i < 0, zint_i and th1_hat through -J v, Theta_hat[:, i] through -Theta^T Phi. */
    if (TT_SATURATE(&p->outer, out->u, sat) && p->outer.anti_windup) {
        int hold_th1 = 0;
        TT_NODE_UNROLL
        for (i = 0; i < 3; ++i) {
            if (tt_winds_up(sat, i, -q->e1[i])) e0n[i] = s->e0[i];
            if (tt_winds_up(sat, i, -q->chi2[i])) zintn[i] = s->zint[i];
            if (tt_winds_up(sat, i, -q->chi1[i])) hold_th1 = 1;
            if (p->cuc) {
                tt_real dtphi = 0; /* change of (Theta_hat^T Phi)_i */
                TT_NODE_UNROLL
                for (j = 0; j < p->n_nodes; ++j) dtphi += (Thn[j][i] - s->Theta_hat[j][i]) * phi[j];
                if (tt_winds_up(sat, i, -dtphi)) {
                    TT_NODE_UNROLL
                    for (j = 0; j < p->n_nodes; ++j) Thn[j][i] = s->Theta_hat[j][i];
                }
            }
        }
        if (hold_th1 && th1n > s->th1_hat) th1n = s->th1_hat;
    }

    out->th1_hat = s->th1_hat;
    out->th2_hat = q->th2;
    out->r = s->r;
    out->theta_norm = tt_sqrt(n2[0] + n2[1] + n2[2]);

    /* Commit only a finite new state (PX4 practice): otherwise hold and report. */
    if (!tt_all_finite(out->u, 3) || !tt_all_finite(e0n, 3) || !tt_all_finite(zintn, 3)
        || !tt_isfinite(th1n) || !tt_isfinite(rn) || nan_probe[0] + nan_probe[1] + nan_probe[2] != 0) {
        tt_hold(s->u_last, out);
        return TT_ERR_OUTPUT_NONFINITE;
    }
    for (i = 0; i < 3; ++i) {
        s->e0[i] = e0n[i];
        s->zint[i] = zintn[i];
        s->u_last[i] = out->u[i];
    }
    s->th1_hat = th1n;
    s->r = rn;
    if (p->cuc) {
        TT_NODE_UNROLL
        for (j = 0; j < p->n_nodes; ++j)
            for (i = 0; i < 3; ++i) s->Theta_hat[j][i] = Thn[j][i];
    }
    return TT_OK;
}

#endif /* TILTRI_RASTC_INTERNAL_H */

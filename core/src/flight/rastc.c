/*
 * rastc.c - RASTC law (24)-(27) and its "without CUC" variant.
 * Reference: L. Chao, Y. Bai, Z. Wang, Y. Yin, "Neural network-based robust
 * adaptive super-twisting sliding mode fault-tolerant control for a class of
 * tilt tri-rotor UAVs with unmodeled dynamics", Aeronaut. J. (2024).
 * Departures from the printed equations are listed in docs/model.md.
 */
#include "tiltri/flight/tt_rastc.h"

tt_status tt_rastc_check(const tt_rastc_params *p, const char **field)
{
    int j, c;
    tt_status st;
    if (!p) return TT_ERR_NULL;
    st = tt_outer_params_check(&p->outer, field);
    if (st != TT_OK) return st;
    if (!(p->ups1 > 0) || !tt_isfinite(p->ups1)) return tt_reject(field, "ups1");
    if (!(p->ups2 > 0) || !tt_isfinite(p->ups2)) return tt_reject(field, "ups2");
    if (!(p->kappa > 0) || !tt_isfinite(p->kappa)) return tt_reject(field, "kappa");
    if (!(p->eps1 > 0) || !tt_isfinite(p->eps1)) return tt_reject(field, "eps1");
    if (!(p->gamma_th1 >= 0) || !tt_isfinite(p->gamma_th1)) return tt_reject(field, "gamma_th1");
    if (!(p->th1_0 >= 0) || !tt_isfinite(p->th1_0)) return tt_reject(field, "th1_0");
    if (p->n_nodes < 1 || p->n_nodes > TT_RBF_MAX_NODES) return tt_reject(field, "n_nodes");
    if (!tt_all_finite(p->mu, p->n_nodes)) return tt_reject(field, "mu");
    if (!(p->sigma > 0) || !tt_isfinite(p->sigma)) return tt_reject(field, "sigma");
    if (!(p->Gamma_Theta > 0) || !tt_isfinite(p->Gamma_Theta)) return tt_reject(field, "Gamma_Theta");
    if (!(p->lambda_Theta >= 0) || !tt_isfinite(p->lambda_Theta)) return tt_reject(field, "lambda_Theta");
    for (j = 0; j < p->n_nodes; ++j)
        for (c = 0; c < 3; ++c)
            if (!tt_isfinite(p->Theta0[j][c])) return tt_reject(field, "Theta0");
    if (!(p->gamma0 > 0) || !tt_isfinite(p->gamma0)) return tt_reject(field, "gamma0");
    if (!(p->r0 >= 0) || !tt_isfinite(p->r0)) return tt_reject(field, "r0");
    if (p->cuc != 0 && p->cuc != 1) return tt_reject(field, "cuc");
    return TT_OK;
}

tt_status tt_rastc_init(const tt_rastc_params *p, tt_rastc_state *s)
{
    tt_status st;
    if (!p || !s) return TT_ERR_NULL;
    st = tt_rastc_check(p, 0);
    if (st != TT_OK) return st;
    tt_rastc_reset(p, s);
    return TT_OK;
}

void tt_rastc_reset(const tt_rastc_params *p, tt_rastc_state *s)
{
    int i, j;
    for (i = 0; i < 3; ++i) {
        s->e0[i] = 0;
        s->zint[i] = 0;
        s->u_last[i] = 0;
    }
    s->th1_hat = p->th1_0;
    s->r = p->r0;
    for (j = 0; j < TT_RBF_MAX_NODES; ++j)
        for (i = 0; i < 3; ++i)
            s->Theta_hat[j][i] = j < p->n_nodes ? p->Theta0[j][i] : 0;
}

void tt_rbf_phi(const tt_rastc_params *p, const tt_real zn[TT_RBF_INPUTS], tt_real phi[TT_RBF_MAX_NODES])
{
    /* docs/model.md D3: node j has the scalar centre mu_j on all 7 inputs, so
     * |Z_N - mu_j 1|^2 = sum_i (zn_i - m)^2 + 7 (m - mu_j)^2 with m the mean of Z_N:
     * an exact identity of two non-negative terms (no cancellation), O(7 + n). */
    const tt_real inv_s2 = TT_R(1.0) / (p->sigma * p->sigma);
    tt_real m = 0, var = 0;
    int i, j;
    for (i = 0; i < TT_RBF_INPUTS; ++i) m += zn[i];
    m /= (tt_real)TT_RBF_INPUTS;
    for (i = 0; i < TT_RBF_INPUTS; ++i) var += (zn[i] - m) * (zn[i] - m);
    for (j = 0; j < p->n_nodes; ++j) {
        const tt_real dm = m - p->mu[j];
        const tt_real arg = -(var + (tt_real)TT_RBF_INPUTS * dm * dm) * inv_s2;
        /* (23); an activation with exponent at or below TT_PHI_LOG_MIN is 0: no subnormal arithmetic downstream */
        phi[j] = arg > TT_PHI_LOG_MIN ? tt_exp(arg) : 0;
    }
}

void tt_st_chi(tt_real ups1, tt_real ups2, const tt_real e2[3], tt_real chi1[3], tt_real chi2[3])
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

tt_status tt_rastc_step(const tt_rastc_params *p, tt_rastc_state *s, const tt_meas *m,
                        const tt_ref *ref, tt_real dt, tt_output *out)
{
    tt_outer_terms o;
    tt_real chi1[3], chi2[3], phi[TT_RBF_MAX_NODES], ge2[3], th2, c1, chi12, rho;
    tt_real e0n[3], zintn[3], th1n, rn, Thn[TT_RBF_MAX_NODES][3], n2[3] = {0, 0, 0}, nan_probe[3] = {0, 0, 0};
    int sat[3];
    tt_status st;
    int i, j;

    if (!p || !s || !m || !ref || !out) return TT_ERR_NULL;
    st = tt_inputs_check(m, ref, dt);
    if (st == TT_OK) st = tt_outer_eval(&p->outer, s->e0, m, ref, &o);
    if (st != TT_OK) {
        tt_hold(s->u_last, out);
        return st;
    }

    tt_st_chi(p->ups1, p->ups2, o.e2, chi1, chi2);
    /* docs/model.md D1: th2_hat follows th1_hat algebraically (Shtessel, Taleb, Plestan 2012) */
    th2 = p->kappa + TT_R(4.0) * p->eps1 * p->eps1 + TT_R(2.0) * p->eps1 * s->th1_hat;

    for (i = 0; i < 3; ++i) {
        const tt_real *J = p->outer.J;
        out->e1[i] = o.e1[i];
        out->e2[i] = o.e2[i];
        out->v[i] = s->th1_hat * chi1[i] + s->zint[i]; /* (24) v */
        ge2[i] = o.g[i] * o.e2[i];                     /* g e2 = J^-1 e2 */
        /* (24): u = g^-1 [-v - k2 e2 - R^-T e1 - f + x2c_dot] ... (docs/model.md D2) */
        out->u[i] = J[i] * (-out->v[i] - p->outer.k2[i] * o.e2[i] - o.RinvT_e1[i] - o.f[i] + o.x2c_dot[i]);
    }

    if (p->cuc) {
        /* (27) by Euler: Theta + dt Gamma (Phi (g e2)^T - lambda Theta) = keep Theta + dt Gamma Phi (g e2)^T */
        const tt_real gain = dt * p->Gamma_Theta, keep = TT_R(1.0) - gain * p->lambda_Theta;
        tt_real zn[TT_RBF_INPUTS], tphi[3] = {0, 0, 0};
        for (i = 0; i < 3; ++i) {
            zn[i] = m->Z[i] + m->Omega[i]; /* Z_N = [Z + Omega; e2; r], (69) and docs/model.md D3 */
            zn[3 + i] = o.e2[i];
        }
        zn[6] = s->r;
        tt_rbf_phi(p, zn, phi);
        /* one pass over the weights: Theta_hat^T Phi of (24), their norm, their update, and a
         * finite check of the update (x * 0 is 0 for finite x, NaN otherwise) */
        for (j = 0; j < p->n_nodes; ++j) {
            const tt_real gphi = gain * phi[j];
            for (i = 0; i < 3; ++i) {
                const tt_real w = s->Theta_hat[j][i], wn = keep * w + gphi * ge2[i];
                tphi[i] += w * phi[j];
                n2[i] += w * w;
                nan_probe[i] += wn * 0;
                Thn[j][i] = tt_fabs(wn) < TT_WEIGHT_FLUSH ? 0 : wn; /* flush a weight decayed by the leakage */
            }
        }
        for (i = 0; i < 3; ++i) out->u[i] -= tphi[i] + TT_R(0.25) * ge2[i]; /* (24): - Theta_hat^T Phi - (1/4) g e2 */
    } else {
        for (j = 0; j < p->n_nodes; ++j)
            for (i = 0; i < 3; ++i) n2[i] += s->Theta_hat[j][i] * s->Theta_hat[j][i];
    }

    /* Controller states: one explicit Euler step, derivatives at the current sample. */
    c1 = TT_R(1.0) / (TT_R(1.0) + TT_R(4.0) * p->eps1 * p->eps1);
    chi12 = chi1[0] * chi2[0] + chi1[1] * chi2[1] + chi1[2] * chi2[2];
    rho = 0; /* (16): rho(x) = x^T x, x = [Z; Omega] */
    for (i = 0; i < 3; ++i) rho += m->Z[i] * m->Z[i] + m->Omega[i] * m->Omega[i];
    for (i = 0; i < 3; ++i) {
        e0n[i] = s->e0[i] + dt * o.e1[i];       /* e0_dot = e1 */
        zintn[i] = s->zint[i] + dt * th2 * chi2[i]; /* (24): integral of th2_hat chi2 */
    }
    th1n = s->th1_hat + dt * (TT_R(2.0) * p->kappa * c1 * chi12 - p->gamma_th1 * c1 * s->th1_hat); /* (26) */
    rn = s->r + dt * (-p->gamma0 * s->r + rho); /* (16) */

    /* Torque limit, and anti-windup: hold each state whose update would push a saturated
     * axis further (docs/model.md). Signs of the effect on u_i: e0_i enters through x2c with
     * du_i/de0_i < 0, zint_i and th1_hat through -J v, Theta_hat[:, i] through -Theta^T Phi. */
    if (tt_saturate(&p->outer, out->u, sat) && p->outer.anti_windup) {
        int hold_th1 = 0;
        for (i = 0; i < 3; ++i) {
            if (tt_winds_up(sat, i, -o.e1[i])) e0n[i] = s->e0[i];
            if (tt_winds_up(sat, i, -chi2[i])) zintn[i] = s->zint[i];
            if (tt_winds_up(sat, i, -chi1[i])) hold_th1 = 1;
            if (p->cuc) {
                tt_real dtphi = 0; /* change of (Theta_hat^T Phi)_i */
                for (j = 0; j < p->n_nodes; ++j) dtphi += (Thn[j][i] - s->Theta_hat[j][i]) * phi[j];
                if (tt_winds_up(sat, i, -dtphi))
                    for (j = 0; j < p->n_nodes; ++j) Thn[j][i] = s->Theta_hat[j][i];
            }
        }
        if (hold_th1 && th1n > s->th1_hat) th1n = s->th1_hat;
    }

    out->th1_hat = s->th1_hat;
    out->th2_hat = th2;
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
    if (p->cuc)
        for (j = 0; j < p->n_nodes; ++j)
            for (i = 0; i < 3; ++i) s->Theta_hat[j][i] = Thn[j][i];
    return TT_OK;
}

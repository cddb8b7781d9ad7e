/*
 * rastc.c - RASTC law (24)-(27) and its "without CUC" variant.
 * Reference: L. Chao, Y. Bai, Z. Wang, Y. Yin, "Neural network-based robust
 * adaptive super-twisting sliding mode fault-tolerant control for a class of
 * tilt tri-rotor UAVs with unmodeled dynamics", Aeronaut. J. (2024).
 * Departures from the printed equations are listed in docs/model.md.
 */
#include "tiltri/flight/tt_rastc.h"
#include "rastc_internal.h"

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
    tt_real m, var;
    int j;
    tt_rbf_moments(zn, &m, &var);
    for (j = 0; j < p->n_nodes; ++j) phi[j] = tt_rbf_act(tt_rbf_arg(p, j, m, var));
}

void tt_st_chi(tt_real ups1, tt_real ups2, const tt_real e2[3], tt_real chi1[3], tt_real chi2[3])
{
    tt_st_chi_inline(ups1, ups2, e2, chi1, chi2);
}

tt_status tt_rastc_step(const tt_rastc_params *p, tt_rastc_state *s, const tt_meas *m,
                        const tt_ref *ref, tt_real dt, tt_output *out)
{
    tt_rastc_mid q;
    tt_real phi[TT_RBF_MAX_NODES];
    tt_status st;

    if (!p || !s || !m || !ref || !out) return TT_ERR_NULL;
    st = tt_rastc_front(p, s, m, ref, dt, 0, out, &q); /* tt_outer_eval takes the trig */
    if (st != TT_OK) {
        tt_hold(s->u_last, out);
        return st;
    }
    if (p->cuc) tt_rbf_phi(p, q.zn, phi);
    return tt_rastc_back(p, s, m, dt, &q, phi, out);
}

/* plant.c - attitude dynamics with actuator faults, disturbance and coupled
 * unmodeled dynamics, eqs (1)-(5), (66)-(68); classic RK4. */
#include "tiltri/tt_plant.h"

static int finite_n(const double *x, int n)
{
    int i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}

tt_status tt_plant_params_check(const tt_plant_params *p)
{
    const double *arrays[7];
    int i, a;
    if (!p) return TT_ERR_NULL;
    arrays[0] = p->J; arrays[1] = p->K_u; arrays[2] = p->tau_f; arrays[3] = p->dist_amp;
    arrays[4] = p->dist_freq; arrays[5] = p->dist_phase; arrays[6] = p->dist_offset;
    for (a = 0; a < 7; ++a)
        if (!finite_n(arrays[a], 3)) return TT_ERR_PARAM;
    if (!isfinite(p->lambda_coef + p->lambda_freq + p->lambda_zeta + p->zeta_decay + p->zeta_gain
                  + p->zeta_forcing_amp + p->zeta_forcing_freq))
        return TT_ERR_PARAM;
    for (i = 0; i < 3; ++i) {
        if (!(p->J[i] > 0)) return TT_ERR_PARAM;
        if (!(p->K_u[i] > 0) || !(p->K_u[i] <= 1)) return TT_ERR_PARAM;
    }
    if (!(p->zeta_decay > 0)) return TT_ERR_PARAM;
    return TT_OK;
}

void tt_plant_exogenous(const tt_plant_params *p, double t, tt_plant_exo *e)
{
    /* Five sinusoids; equal arguments (common in practice: (67) and (68) share
     * frequencies) are evaluated once, which changes no result. */
    double arg[5], val[5];
    int i, j;
    for (i = 0; i < 3; ++i) arg[i] = p->dist_freq[i] * t + p->dist_phase[i];
    arg[3] = p->lambda_freq * t;
    arg[4] = p->zeta_forcing_freq * t;
    for (i = 0; i < 5; ++i) {
        for (j = 0; j < i && arg[j] != arg[i]; ++j) {}
        val[i] = j < i ? val[j] : sin(arg[i]);
    }
    for (i = 0; i < 3; ++i) e->d_tau[i] = p->dist_offset[i] + p->dist_amp[i] * val[i]; /* (68) */
    e->sin_lambda = val[3];                                                            /* (67) */
    e->zeta_forcing = p->zeta_forcing_amp * val[4];                                    /* NOTES 4 */
}

void tt_plant_deriv(const tt_plant_params *p, const tt_plant_exo *e, const double x[TT_PLANT_NX],
                    const double u[3], double dx[TT_PLANT_NX])
{
    const double *Z = x, *W = x + 3, zeta = x[6];
    const double sphi = sin(Z[0]), cphi = cos(Z[0]), sth = sin(Z[1]), cth = cos(Z[1]);
    const double secth = 1.0 / cth, tth = sth * secth;
    double JW[3], cross[3], rho = 0;
    int i;

    /* (1)-(2): Z_dot = R^-1 Omega */
    dx[0] = W[0] + sphi * tth * W[1] + cphi * tth * W[2];
    dx[1] = cphi * W[1] - sphi * W[2];
    dx[2] = (sphi * W[1] + cphi * W[2]) * secth;

    for (i = 0; i < 3; ++i) JW[i] = p->J[i] * W[i];
    cross[0] = W[1] * JW[2] - W[2] * JW[1];
    cross[1] = W[2] * JW[0] - W[0] * JW[2];
    cross[2] = W[0] * JW[1] - W[1] * JW[0];

    for (i = 0; i < 3; ++i) {
        const double tau = p->K_u[i] * u[i] + p->tau_f[i];                                  /* (3) */
        const double lam = -p->lambda_coef * Z[i] * e->sin_lambda + p->lambda_zeta * zeta * (Z[i] + W[i]); /* (67) */
        dx[3 + i] = (tau + lam - e->d_tau[i] - cross[i]) / p->J[i];                          /* (3) */
        rho += Z[i] * Z[i] + W[i] * W[i];
    }
    dx[6] = -p->zeta_decay * zeta + p->zeta_gain * rho + e->zeta_forcing; /* NOTES 4 */
}

tt_status tt_plant_rk4_step(const tt_plant_params *p, double t, double h, const double u[3],
                            const tt_plant_exo *e0, tt_plant_exo *e1, double x[TT_PLANT_NX])
{
    double k1[TT_PLANT_NX], k2[TT_PLANT_NX], k3[TT_PLANT_NX], k4[TT_PLANT_NX], xs[TT_PLANT_NX];
    tt_plant_exo em;
    int i;

    tt_plant_deriv(p, e0, x, u, k1);
    tt_plant_exogenous(p, t + 0.5 * h, &em);
    for (i = 0; i < TT_PLANT_NX; ++i) xs[i] = x[i] + 0.5 * h * k1[i];
    tt_plant_deriv(p, &em, xs, u, k2);
    for (i = 0; i < TT_PLANT_NX; ++i) xs[i] = x[i] + 0.5 * h * k2[i];
    tt_plant_deriv(p, &em, xs, u, k3);
    tt_plant_exogenous(p, t + h, e1);
    for (i = 0; i < TT_PLANT_NX; ++i) xs[i] = x[i] + h * k3[i];
    tt_plant_deriv(p, e1, xs, u, k4);
    for (i = 0; i < TT_PLANT_NX; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return finite_n(x, TT_PLANT_NX) ? TT_OK : TT_ERR_PLANT_NONFINITE;
}

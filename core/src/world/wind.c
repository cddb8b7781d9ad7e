/* wind.c - the mean wind, Dryden turbulence and 1-cosine gusts at the vehicle (tt_wind.h). */
#include "tiltri/world/tt_wind.h"

#include "tiltri/tt_check.h"
#include "tiltri/world/tt_rng.h"

#define FT 0.3048 /* [m] */
#define PI 3.14159265358979323846

tt_status tt_wind_check(const tt_wind_params *p, const char **field)
{
    int j, q;
    if (!p) return TT_ERR_NULL;
    for (q = 0; q < 3; ++q)
        if (!isfinite(p->mean[q])) return tt_reject(field, "mean");
    if (!(p->w20 >= 0) || !isfinite(p->w20)) return tt_reject(field, "w20");
    if (!(p->altitude >= 10.0 * FT && p->altitude <= 1000.0 * FT)) return tt_reject(field, "altitude");
    if (!(p->speed > 0) || !isfinite(p->speed)) return tt_reject(field, "speed");
    if (p->n_gusts < 0 || p->n_gusts > TT_WIND_MAX_GUSTS) return tt_reject(field, "n_gusts");
    for (j = 0; j < p->n_gusts; ++j) {
        if (!(p->gust_start[j] >= 0) || !isfinite(p->gust_start[j])) return tt_reject(field, "gust_start");
        if (!(p->gust_duration[j] > 0) || !isfinite(p->gust_duration[j])) return tt_reject(field, "gust_duration");
        for (q = 0; q < 3; ++q)
            if (!isfinite(p->gust_peak[j][q])) return tt_reject(field, "gust_peak");
    }
    return TT_OK;
}

void tt_wind_dryden(const tt_wind_params *p, double L[3], double sigma[3])
{
    const double h = p->altitude / FT, d = 0.177 + 0.000823 * h; /* [ft] */
    const double Lu = h / pow(d, 1.2) * FT, sw = 0.1 * p->w20;
    L[0] = L[1] = Lu;
    L[2] = h * FT;
    sigma[2] = sw;
    sigma[0] = sigma[1] = sw / pow(d, 0.4);
}

/* int_0^h s^n e^{-b s} ds for n = 0, 1, 2: the series h^{n+1} sum_m (-x)^m / (m! (m + n + 1)),
 * x = b h, below x = 1, the closed forms above */
static void moments(double b, double h, double I[3])
{
    const double x = b * h;
    if (x < 1.0) {
        double term = 1.0; /* (-x)^m / m! */
        int m, n;
        for (n = 0; n < 3; ++n) I[n] = 0.0;
        for (m = 0; m < 30; ++m) {
            for (n = 0; n < 3; ++n) I[n] += term / (double)(m + n + 1);
            term *= -x / (double)(m + 1);
        }
        I[0] *= h;
        I[1] *= h * h;
        I[2] *= h * h * h;
    } else {
        const double e = exp(-x);
        I[0] = -expm1(-x) / b;
        I[1] = (1.0 - e * (1.0 + x)) / (b * b);
        I[2] = (2.0 - e * (x * x + 2.0 * x + 2.0)) / (b * b * b);
    }
}

static double normal(const tt_wind_state *s, int stream, uint64_t k)
{
    return tt_rng_normal_at(s->key[stream], tt_rng_counter(k));
}

void tt_wind_reset(const tt_wind_params *p, double h, tt_wind_state *s)
{
    double L[3], sg[3];
    int c, q;
    if (!p || !s) return;
    s->k = 0;
    s->h = h;
    s->turbulent = p->w20 > 0;
    s->u = 0.0;
    for (c = 0; c < 2; ++c) s->x[c][0] = s->x[c][1] = 0.0;
    { /* u along the mean wind's horizontal direction, v to its right, w down */
        const double n = hypot(p->mean[0], p->mean[1]);
        const double cu = n > 0 ? p->mean[0] / n : 1.0, su = n > 0 ? p->mean[1] / n : 0.0;
        const double d[3][3] = {{cu, su, 0.0}, {-su, cu, 0.0}, {0.0, 0.0, 1.0}};
        for (c = 0; c < 3; ++c)
            for (q = 0; q < 3; ++q) s->dir[c][q] = d[c][q];
    }
    for (c = 0; c < 5; ++c) s->key[c] = tt_rng_key(p->seed, (uint64_t)c);
    if (!s->turbulent) return;
    tt_wind_dryden(p, L, sg);
    for (c = 0; c < 3; ++c) s->sigma[c] = sg[c];
    { /* u: first order, exact AR(1) */
        const double tau = L[0] / p->speed;
        s->phi_u = exp(-h / tau);
        s->q_u = sg[0] * sqrt(-expm1(-2.0 * h / tau));
        s->u = sg[0] * normal(s, 0, 0);
    }
    for (c = 0; c < 2; ++c) { /* v (c = 0) and w (c = 1): second order */
        const double tau = L[1 + c] / p->speed, a = 1.0 / tau;
        const double P11 = 1.0 / (4.0 * a * a * a), P12 = 1.0 / (4.0 * a * a), P22 = 1.0 / (2.0 * a);
        double c1 = (1.0 - sqrt(3.0)) / (tau * tau), c2 = sqrt(3.0) / tau, var, k, I[3], l11, l21, l22;
        var = c1 * c1 * P11 + 2.0 * c1 * c2 * P12 + c2 * c2 * P22;
        k = sg[1 + c] / sqrt(var);
        s->c[c][0] = c1 * k;
        s->c[c][1] = c2 * k;
        s->phi[c][0] = exp(-a * h);
        s->phi[c][1] = h * exp(-a * h);
        moments(2.0 * a, h, I); /* Q_h = [I2 I1; I1 I0] */
        s->chol[c][0] = sqrt(I[2]);
        s->chol[c][1] = I[1] / s->chol[c][0];
        s->chol[c][2] = sqrt(I[0] - s->chol[c][1] * s->chol[c][1]);
        /* the stationary state, chol(P) of counter 0 */
        l11 = sqrt(P11);
        l21 = P12 / l11;
        l22 = sqrt(P22 - l21 * l21);
        {
            const double n1 = normal(s, 1 + 2 * c, 0), n2 = normal(s, 2 + 2 * c, 0);
            s->x[c][0] = l11 * n1;
            s->x[c][1] = l21 * n1 + l22 * n2;
        }
    }
}

void tt_wind_now(const tt_wind_params *p, const tt_wind_state *s, double w[3])
{
    const double t = (double)s->k * s->h;
    int j, q;
    for (q = 0; q < 3; ++q) w[q] = p->mean[q];
    if (s->turbulent) {
        const double tv[3] = {s->u, s->c[0][0] * s->x[0][0] + s->c[0][1] * s->x[0][1],
                              s->c[1][0] * s->x[1][0] + s->c[1][1] * s->x[1][1]};
        int c;
        for (c = 0; c < 3; ++c)
            for (q = 0; q < 3; ++q) w[q] += s->dir[c][q] * tv[c];
    }
    for (j = 0; j < p->n_gusts; ++j) {
        const double r = (t - p->gust_start[j]) / p->gust_duration[j];
        if (r >= 0.0 && r <= 1.0) {
            const double g = 0.5 * (1.0 - cos(2.0 * PI * r));
            for (q = 0; q < 3; ++q) w[q] += g * p->gust_peak[j][q];
        }
    }
}

void tt_wind_advance(const tt_wind_params *p, tt_wind_state *s)
{
    int c;
    (void)p;
    ++s->k;
    if (!s->turbulent) return;
    s->u = s->phi_u * s->u + s->q_u * normal(s, 0, s->k);
    for (c = 0; c < 2; ++c) {
        const double n1 = normal(s, 1 + 2 * c, s->k), n2 = normal(s, 2 + 2 * c, s->k);
        const double x1 = s->phi[c][0] * s->x[c][0] + s->phi[c][1] * s->x[c][1];
        const double x2 = s->phi[c][0] * s->x[c][1];
        s->x[c][0] = x1 + s->chol[c][0] * n1;
        s->x[c][1] = x2 + s->chol[c][1] * n1 + s->chol[c][2] * n2;
    }
}

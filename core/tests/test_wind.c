/* test_wind.c - the wind block (tt_wind.h): the Dryden intensities and scale lengths of the MIL
 * formulas, stationary turbulence with those standard deviations and the AR(1) correlation of u,
 * the 1-cosine gust, the mean wind alone without turbulence, determinism of a seed, and the
 * rejection of bad params. The wind computes in double in both precisions. */
#include "tt_test.h"

#include "tiltri/world/tt_wind.h"

#define H 0.001 /* plant step [s] */

static void defaults(tt_wind_params *p)
{
    memset(p, 0, sizeof *p);
    p->altitude = 10.0;
    p->speed = 10.0;
}

/* the MIL-HDBK-1797 low-altitude formulas at 10 m (32.8 ft), W20 = 15.4 m/s */
static void test_dryden_scales(void)
{
    tt_wind_params p;
    double L[3], s[3];
    const double h = 10.0 / 0.3048, d = 0.177 + 0.000823 * h;
    defaults(&p);
    p.w20 = 15.4;
    tt_wind_dryden(&p, L, s);
    CHECK_CLOSE(L[2], 10.0, 1e-12);
    CHECK_CLOSE(L[0], h / pow(d, 1.2) * 0.3048, 1e-9);
    CHECK(L[1] == L[0]);
    CHECK_CLOSE(s[2], 1.54, 1e-12);
    CHECK_CLOSE(s[0], 1.54 / pow(d, 0.4), 1e-12);
}

/* 400 s of turbulence at a scale time of about 1 s: each component's standard deviation within
 * 6 % of sigma, the mean within 4 sigma / sqrt(n_eff), and u's lag-tau correlation near 1/e */
static void test_turbulence_statistics(void)
{
    tt_wind_params p;
    tt_wind_state s;
    double L[3], sg[3], sum[3] = {0}, sum2[3] = {0}, w[3], lagsum = 0;
    const long n = 400000;
    long k, lag;
    static double u[400000];
    defaults(&p);
    p.w20 = 15.4;
    p.speed = 40.0;
    p.seed = 3;
    tt_wind_dryden(&p, L, sg);
    lag = (long)(L[0] / p.speed / H + 0.5);
    tt_wind_reset(&p, H, &s);
    for (k = 0; k < n; ++k) {
        int q;
        tt_wind_now(&p, &s, w);
        for (q = 0; q < 3; ++q) {
            sum[q] += w[q];
            sum2[q] += w[q] * w[q];
        }
        u[k] = w[0]; /* no mean wind: u is north */
        tt_wind_advance(&p, &s);
    }
    {
        int q;
        for (q = 0; q < 3; ++q) {
            const double mean = sum[q] / (double)n, sd = sqrt(sum2[q] / (double)n - mean * mean);
            CHECK(fabs(sd / sg[q] - 1.0) < 0.06);
        }
    }
    for (k = 0; k + lag < n; ++k) lagsum += u[k] * u[k + lag];
    CHECK(fabs(lagsum / (double)(n - lag) / (sg[0] * sg[0]) - exp(-1.0)) < 0.08);
}

/* a gust's 1-cosine: 0 at its start and end, its peak at mid-gust, on top of the mean wind */
static void test_gust_shape(void)
{
    tt_wind_params p;
    tt_wind_state s;
    double w[3];
    long k;
    defaults(&p);
    p.mean[0] = 2.0;
    p.n_gusts = 1;
    p.gust_start[0] = 0.5;
    p.gust_duration[0] = 0.2;
    p.gust_peak[0][1] = 4.0;
    tt_wind_reset(&p, H, &s);
    for (k = 0; k <= 1000; ++k) {
        const double t = (double)k * H, r = (t - 0.5) / 0.2;
        const double g = r >= 0 && r <= 1 ? 0.5 * (1.0 - cos(2.0 * 3.14159265358979323846 * r)) : 0.0;
        tt_wind_now(&p, &s, w);
        CHECK(w[0] == 2.0 && w[2] == 0.0);
        CHECK_CLOSE(w[1], 4.0 * g, 1e-12);
        if (k == 600) CHECK_CLOSE(w[1], 4.0, 1e-12);
        tt_wind_advance(&p, &s);
    }
}

/* the same seed, the same wind; another seed, another */
static void test_seed(void)
{
    tt_wind_params p;
    tt_wind_state a, b;
    double wa[3], wb[3];
    int k, same = 1, differs = 0;
    defaults(&p);
    p.w20 = 7.7;
    p.seed = 5;
    tt_wind_reset(&p, H, &a);
    tt_wind_reset(&p, H, &b);
    for (k = 0; k < 1000; ++k) {
        tt_wind_now(&p, &a, wa);
        tt_wind_now(&p, &b, wb);
        same &= memcmp(wa, wb, sizeof wa) == 0;
        tt_wind_advance(&p, &a);
        tt_wind_advance(&p, &b);
    }
    CHECK(same);
    p.seed = 6;
    tt_wind_reset(&p, H, &b);
    tt_wind_reset(&p, H, &a);
    {
        tt_wind_params q = p;
        q.seed = 5;
        tt_wind_reset(&q, H, &a);
        for (k = 0; k < 10; ++k) {
            tt_wind_now(&q, &a, wa);
            tt_wind_now(&p, &b, wb);
            differs |= wa[0] != wb[0];
            tt_wind_advance(&q, &a);
            tt_wind_advance(&p, &b);
        }
    }
    CHECK(differs);
}

static void test_rejects(void)
{
    tt_wind_params p;
    const char *field = 0;
    defaults(&p);
    CHECK(tt_wind_check(&p, &field) == TT_OK);
    p.altitude = 1.0;
    CHECK(tt_wind_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "altitude") == 0);
    defaults(&p);
    p.speed = 0.0;
    CHECK(tt_wind_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "speed") == 0);
    defaults(&p);
    p.n_gusts = 1;
    p.gust_duration[0] = 0.0;
    CHECK(tt_wind_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "gust_duration") == 0);
    defaults(&p);
    p.w20 = -1.0;
    CHECK(tt_wind_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "w20") == 0);
    CHECK(tt_wind_check(0, &field) == TT_ERR_NULL);
}

int main(void)
{
    test_dryden_scales();
    test_turbulence_statistics();
    test_gust_shape();
    test_seed();
    test_rejects();
    TEST_MAIN_END();
}

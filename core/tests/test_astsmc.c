/* test_astsmc.c - properties of the adaptive-gain super-twisting law. Runs in both precisions. */
#include "tt_test.h"
#include "tiltri/flight/tt_astsmc.h"

#ifdef TT_SINGLE_PRECISION
#define RTOL 1e-5
#else
#define RTOL 1e-13
#endif

static void astsmc_params(tt_astsmc_params *p)
{
    memset(p, 0, sizeof *p);
    paper_outer(&p->outer);
    p->alpha_0 = TT_R(0.5);
    p->omega1 = 20;
    p->gamma1 = 2; /* omega1 sqrt(gamma1/2) = 20 */
    p->mu = TT_R(0.01);
    p->alpha_m = TT_R(0.05);
    p->eta = 1;
    p->eps = TT_R(0.5);
    p->lambda = TT_R(0.5);
}

/* s_dot = -v + d(t), |d_dot| <= 1.5 unknown to the law: the gain rises until |s| <= mu, then falls;
 * afterwards s stays in a band around mu. The plant is integrated at dt/10 with v held. */
static void test_scalar_adaptation(void)
{
    tt_astsmc_params p;
    const double dt = 1e-3, T = 20.0;
    double s = 1.0, t = 0.0, t_reach = -1, alpha_reach = 0, alpha_peak = 0, s_late = 0;
    double alpha_after = 1e30, alpha_min_late = 1e30, alpha_max_late = 0;
    tt_real alpha, z = 0;
    long k, n = (long)(T / dt + 0.5);
    int j, monotone = 1, below_floor = 0;
    astsmc_params(&p);
    alpha = p.alpha_0;
    for (k = 0; k < n; ++k) {
        const double a_prev = (double)alpha;
        const tt_real v = tt_astsmc_v(alpha, z, (tt_real)s);
        tt_astsmc_advance(&p, (tt_real)s, (tt_real)dt, 0, 0, &alpha, &z);
        if ((double)alpha < (double)p.alpha_m) below_floor = 1;
        if (t_reach < 0 && (double)alpha < a_prev) monotone = 0;
        if ((double)alpha > alpha_peak) alpha_peak = (double)alpha;
        for (j = 0; j < 10; ++j) {
            const double tj = t + j * dt / 10;
            s += dt / 10 * (-(double)v + 0.5 * sin(2 * tj) + 0.3 * cos(3 * tj) + 0.2);
        }
        t += dt;
        if (t_reach < 0 && fabs(s) <= (double)p.mu) {
            t_reach = t;
            alpha_reach = (double)alpha;
        }
        if (t_reach > 0 && t < t_reach + 0.5 && (double)alpha < alpha_after) alpha_after = (double)alpha;
        if (t > 10) {
            if (fabs(s) > s_late) s_late = fabs(s);
            if ((double)alpha < alpha_min_late) alpha_min_late = (double)alpha;
            if ((double)alpha > alpha_max_late) alpha_max_late = (double)alpha;
        }
    }
    printf("scalar: |s| <= mu first at t = %.3f s, alpha %.3f -> %.3f there (peak %.3f); "
           "min alpha in the next 0.5 s %.3f; t in [10, 20] s: max|s| = %.4f (mu = %.3f), alpha in [%.3f, %.3f]\n",
           t_reach, (double)p.alpha_0, alpha_reach, alpha_peak, alpha_after, s_late, (double)p.mu,
           alpha_min_late, alpha_max_late);
    CHECK(t_reach > 0);
    CHECK(monotone);                            /* only rises before the band is reached */
    CHECK(alpha_reach > 2 * (double)p.alpha_0); /* it had to rise */
    CHECK(alpha_after < alpha_reach - 0.1);     /* and falls inside the band */
    CHECK(s_late <= 3 * (double)p.mu);          /* band around mu afterwards */
    CHECK(!below_floor);
}

/* beta = 2 eps alpha + lambda + 4 eps^2 to rounding, and z advances by dt beta(alpha_i) sign(e2_i). */
static void test_beta_relation(void)
{
    tt_astsmc_params p;
    tt_astsmc_state s, prev;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int k, i;
    double worst = 0;
    astsmc_params(&p);
    CHECK(tt_astsmc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    for (k = 0; k < 2000; ++k) {
        const double t = 1e-3 * k;
        set_meas(&m, 0.1 * sin(t), 0.05 * cos(2 * t), 0.02, 0.3 * sin(5 * t), -0.2, 0.1 * cos(t));
        prev = s;
        CHECK(tt_astsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        {
            const double b = 2 * (double)p.eps * (double)out.th1_hat + (double)p.lambda
                             + 4 * (double)p.eps * (double)p.eps;
            CHECK_CLOSE(out.th2_hat, b, RTOL * 10 * b);
            if (fabs((double)out.th2_hat - b) / b > worst) worst = fabs((double)out.th2_hat - b) / b;
        }
        CHECK(out.th1_hat >= prev.alpha[0] && out.th1_hat >= prev.alpha[1] && out.th1_hat >= prev.alpha[2]);
        for (i = 0; i < 3; ++i) {
            const double sg = out.e2[i] > 0 ? 1 : (out.e2[i] < 0 ? -1 : 0);
            const double b = 2 * (double)p.eps * (double)prev.alpha[i] + (double)p.lambda
                             + 4 * (double)p.eps * (double)p.eps;
            CHECK_CLOSE(s.z[i] - prev.z[i], 1e-3 * b * sg, RTOL * 100 * (1 + fabs((double)prev.z[i])));
            CHECK(s.alpha[i] >= p.alpha_m);
            CHECK_CLOSE(out.v[i], (double)prev.alpha[i] * sqrt(fabs((double)out.e2[i])) * sg + (double)prev.z[i],
                        RTOL * 10 * (1 + fabs((double)out.v[i])));
        }
    }
    printf("beta relation: worst relative error %.3g over 2000 steps\n", worst);
}

static void test_zero_error(void)
{
    tt_astsmc_params p;
    tt_astsmc_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int i;
    astsmc_params(&p);
    CHECK(tt_astsmc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    ref.yd[0] = TT_R(0.05); ref.yd[2] = TT_R(-0.03);
    set_meas(&m, 0.05, 0, -0.03, 0, 0, 0);
    CHECK(tt_astsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    for (i = 0; i < 3; ++i) {
        CHECK(out.e2[i] == 0 && out.v[i] == 0 && out.u[i] == 0);
        CHECK(s.z[i] == 0); /* sign(0) = 0: z does not move */
    }
    CHECK(tt_astsmc_v(TT_R(3.0), 0, 0) == 0);
}

static void test_checks_and_reset(void)
{
    tt_astsmc_params p;
    tt_astsmc_state s, fresh;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    const char *field = 0;
    int k;
    astsmc_params(&p);
    CHECK(tt_astsmc_check(&p, &field) == TT_OK && field == 0);
    p.mu = 0;
    CHECK(tt_astsmc_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "mu") == 0);
    astsmc_params(&p);
    p.omega1 = (tt_real)NAN;
    CHECK(tt_astsmc_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "omega1") == 0);
    astsmc_params(&p);
    p.alpha_0 = TT_R(0.01); /* below alpha_m */
    CHECK(tt_astsmc_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "alpha_0") == 0);
    CHECK(tt_astsmc_init(&p, &s) == TT_ERR_PARAM);
    astsmc_params(&p);
    p.outer.k2[1] = -1;
    CHECK(tt_astsmc_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "outer.k2") == 0);
    astsmc_params(&p);
    p.lambda = (tt_real)INFINITY;
    CHECK(tt_astsmc_check(&p, 0) == TT_ERR_PARAM);

    astsmc_params(&p);
    memset(&s, 0x5a, sizeof s);
    memset(&fresh, 0xa5, sizeof fresh);
    CHECK(tt_astsmc_init(&p, &fresh) == TT_OK && tt_astsmc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    ref.yd[0] = TT_R(0.05);
    for (k = 0; k < 200; ++k) {
        set_meas(&m, 0.01 * sin(0.01 * k), -0.02, 0.01, 0.3, -0.1 * cos(0.02 * k), 0.05);
        CHECK(tt_astsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    }
    CHECK(memcmp(&s, &fresh, sizeof s) != 0);
    tt_astsmc_reset(&p, &s);
    CHECK(memcmp(&s, &fresh, sizeof s) == 0);
}

static void test_hardening(void)
{
    tt_astsmc_params p;
    tt_astsmc_state s, before;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    tt_real last[3];
    int i;
    astsmc_params(&p);
    CHECK(tt_astsmc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    set_meas(&m, 0.02, -0.01, 0.03, 0.1, 0.2, -0.1);
    CHECK(tt_astsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    for (i = 0; i < 3; ++i) last[i] = out.u[i];
    before = s;
    m.Omega[1] = (tt_real)NAN;
    CHECK(tt_astsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_INPUT_NONFINITE);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
    m.Omega[1] = TT_R(0.2);
    ref.yd_ddot[2] = (tt_real)INFINITY;
    CHECK(tt_astsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_INPUT_NONFINITE);
    ref.yd_ddot[2] = 0;
    CHECK(tt_astsmc_step(&p, &s, &m, &ref, 0, &out) == TT_ERR_DT);
    CHECK(tt_astsmc_step(&p, &s, &m, &ref, TT_R(-1e-3), &out) == TT_ERR_DT);
    CHECK(tt_astsmc_step(&p, &s, &m, &ref, (tt_real)NAN, &out) == TT_ERR_DT);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
#ifdef TT_SINGLE_PRECISION
    m.Omega[0] = (tt_real)1e30; m.Omega[2] = (tt_real)-1e30;
#else
    m.Omega[0] = 1e200; m.Omega[2] = -1e200;
#endif
    CHECK(tt_astsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_OUTPUT_NONFINITE);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
    m.Omega[0] = TT_R(0.1); m.Omega[2] = TT_R(-0.1);
    m.Z[1] = (tt_real)(3.14159265358979323846 / 2);
    CHECK(tt_astsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_SINGULAR);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    CHECK(tt_astsmc_step(0, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_NULL);
}

/* Under a 0.05 N m limit: |u| <= u_max; with anti-windup e0, z and a rise of alpha never deepen a
 * saturated axis; without it they do. Returns the number of deepening moves. */
static int windup_moves(int anti_windup)
{
    tt_astsmc_params p;
    tt_astsmc_state s, prev;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int k, i, deeper = 0, saturated = 0;
    astsmc_params(&p);
    p.outer.u_max[0] = p.outer.u_max[1] = p.outer.u_max[2] = TT_R(0.05);
    p.outer.anti_windup = anti_windup;
    CHECK(tt_astsmc_init(&p, &s) == TT_OK);
    for (k = 0; k < 3000; ++k) {
        const double t = 1e-3 * k;
        set_meas(&m, -0.03 + 0.01 * sin(t), 0.03 * cos(3 * t), 0.02 * sin(2 * t), 0.2 * sin(7 * t), -0.1 * cos(t), 0.05);
        memset(&ref, 0, sizeof ref);
        ref.yd[0] = TT_R(0.05); ref.yd[2] = TT_R(-0.03);
        prev = s;
        CHECK(tt_astsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        for (i = 0; i < 3; ++i) {
            const int sat = out.u[i] >= p.outer.u_max[i] ? 1 : (out.u[i] <= -p.outer.u_max[i] ? -1 : 0);
            const double sg = out.e2[i] > 0 ? 1 : (out.e2[i] < 0 ? -1 : 0);
            CHECK(tt_fabs(out.u[i]) <= p.outer.u_max[i]);
            if (!sat) continue;
            ++saturated;
            if (sat * -(s.e0[i] - prev.e0[i]) > 0) ++deeper;
            if (sat * -(s.z[i] - prev.z[i]) > 0) ++deeper;
            if (s.alpha[i] > prev.alpha[i] && sat * -sg > 0) ++deeper;
        }
    }
    CHECK(saturated > 1000);
    return deeper;
}

static void test_anti_windup(void)
{
    const int with = windup_moves(1), without = windup_moves(0);
    printf("anti-windup: %d deepening moves with it, %d without\n", with, without);
    CHECK(with == 0);
    CHECK(without > 100);
}

int main(void)
{
    test_scalar_adaptation();
    test_beta_relation();
    test_zero_error();
    test_checks_and_reset();
    test_hardening();
    test_anti_windup();
    TEST_MAIN_END();
}

/* test_stsmc.c - properties of the fixed-gain super-twisting law (tt_stsmc.h). Runs in both
 * precisions. */
#include "tt_test.h"
#include "tiltri/flight/tt_stsmc.h"

static void st_params(tt_stsmc_params *p)
{
    int i;
    memset(p, 0, sizeof *p);
    paper_outer(&p->outer);
    for (i = 0; i < 3; ++i) {
        p->k1[i] = 4;
        p->k2[i] = 2;
    }
}

/* The scalar loop s' = -v + d(t) with the law's v = k1 |s|^(1/2) sign(s) + z, z' = k2 sign(s)
 * (Levant's integral state is -z here), d = 0.5 + L sin(t), |d'| <= L, integrated by the
 * law's explicit Euler at step dt from s(0) = 1, z(0) = 0. Returns the first time |s| enters
 * band and stays there until T (or -1), and the largest |s| over the last half of [0, T]. */
static double st_run(double k1, double k2, double L, double dt, double T, double band, double *s_late)
{
    double s = 1, t_in = -1;
    tt_real z = 0;
    long n, N = (long)(T / dt + 0.5);
    *s_late = 0;
    for (n = 0; n < N; ++n) {
        const double t = n * dt;
        tt_real v, zn;
        tt_stsmc_twist((tt_real)k1, (tt_real)k2, (tt_real)s, z, (tt_real)dt, &v, &zn);
        z = zn;
        /* d integrated exactly over the step: int 0.5 + L sin = 0.5 dt + L (cos t - cos(t + dt)) */
        s += -dt * (double)v + 0.5 * dt + L * (cos(t) - cos(t + dt));
        if (fabs(s) > band) t_in = -1;
        else if (t_in < 0) t_in = t + dt;
        if (n >= N / 2 && fabs(s) > *s_late) *s_late = fabs(s);
    }
    return t_in;
}

static void test_scalar_convergence(void)
{
    const double L = 1, k1 = 4, k2 = 2, T = 20;
    /* documented band: 10 k2 dt^2 (second-order sliding accuracy, O(dt^2)) */
    const double dts[2] = {1e-3, 5e-4};
    double late[2], t_in[2];
    int i;
    CHECK(tt_stsmc_levant_ok((tt_real)k1, (tt_real)k2, (tt_real)L));
    for (i = 0; i < 2; ++i) {
        const double band = 10 * k2 * dts[i] * dts[i];
        t_in[i] = st_run(k1, k2, L, dts[i], T, band, &late[i]);
        printf("stsmc scalar (k1 %g, k2 %g, L %g) dt %g: |s| <= %.3g (10 k2 dt^2) from t = %.3f s on, "
               "max |s| over [T/2, T] = %.3e = %.2f k2 dt^2\n",
               k1, k2, L, dts[i], band, t_in[i], late[i], late[i] / (k2 * dts[i] * dts[i]));
        CHECK(t_in[i] > 0 && t_in[i] < 5); /* finite time, and it stays */
    }
    /* O(dt^2): halving dt shrinks the late |s| about four times */
    CHECK(late[0] / late[1] > 2.5 && late[0] / late[1] < 6);
    printf("stsmc accuracy ratio dt 1e-3 / 5e-4: %.2f (4 for O(dt^2))\n", late[0] / late[1]);
}

/* Gains far outside the condition (k2 = 0.1 L < L): z cannot follow d, |s| leaves the band. */
static void test_scalar_violation(void)
{
    const double L = 1, dt = 1e-3, band = 10 * 2 * dt * dt;
    double late, t_in;
    CHECK(!tt_stsmc_levant_ok(TT_R(0.1), TT_R(0.1), TT_R(1.0)));
    t_in = st_run(0.1, 0.1, L, dt, 20, band, &late);
    printf("stsmc scalar violating (k1 0.1, k2 0.1, L 1): max |s| over [T/2, T] = %.3e (band %.3g), stays in: %s\n",
           late, band, t_in > 0 ? "yes" : "no");
    CHECK(t_in < 0 && late > 100 * band);
    /* the condition itself */
    CHECK(tt_stsmc_levant_ok(TT_R(4.0), TT_R(2.0), TT_R(1.0)));              /* 16 >= 12 */
    CHECK(!tt_stsmc_levant_ok(TT_R(3.0), TT_R(2.0), TT_R(1.0)));             /* 9 < 12 */
    CHECK(!tt_stsmc_levant_ok(TT_R(1.5), TT_R(1.1), TT_R(1.0)));             /* the practical choice */
    CHECK(!tt_stsmc_levant_ok(TT_R(100.0), TT_R(1.0), TT_R(1.0)));           /* k2 = L */
}

static void test_sign_zero(void)
{
    tt_real v, zn;
    tt_stsmc_twist(4, 2, 0, 0, TT_R(1e-3), &v, &zn);
    CHECK(v == 0 && zn == 0); /* sign(0) = 0 */
    tt_stsmc_twist(4, 2, TT_R(0.25), TT_R(0.5), TT_R(1e-3), &v, &zn);
    CHECK_CLOSE(v, 4 * 0.5 + 0.5, 1e-6);
    CHECK_CLOSE(zn, 0.5 + 2e-3, 1e-6);
    tt_stsmc_twist(4, 2, TT_R(-0.25), 0, TT_R(1e-3), &v, &zn);
    CHECK_CLOSE(v, -2, 1e-6);
    CHECK_CLOSE(zn, -2e-3, 1e-9);
}

/* e1 = 0, e0 = 0, Omega = 0, y_d constant: x2c = 0, e2 = 0, z = 0, so v = 0 and u = 0. */
static void test_zero_error(void)
{
    tt_stsmc_params p;
    tt_stsmc_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int i, k;
    st_params(&p);
    CHECK(tt_stsmc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    memset(&m, 0, sizeof m);
    ref.yd[0] = m.Z[0] = TT_R(0.05);
    ref.yd[2] = m.Z[2] = TT_R(-0.03);
    for (k = 0; k < 5; ++k) {
        CHECK(tt_stsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        for (i = 0; i < 3; ++i) CHECK(out.e2[i] == 0 && out.v[i] == 0 && out.u[i] == 0 && s.z[i] == 0);
    }
}

/* The full law on the roll axis of J p' = u + J d (d = 0.5 + sin t, |d'| <= 1 rad/s^3):
 * e2 reaches a small band and stays; the integral z converges to d. */
static void test_closed_loop_roll(void)
{
    tt_stsmc_params p;
    tt_stsmc_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    const double dt = 1e-3, J = 0.1;
    double th = 0.05, om = 0, late = 0, zerr = 0;
    long n;
    st_params(&p);
    CHECK(tt_stsmc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    memset(&m, 0, sizeof m);
    for (n = 0; n < 20000; ++n) {
        const double t = n * dt, d = 0.5 + sin(t);
        double a;
        m.Z[0] = (tt_real)th;
        m.Omega[0] = (tt_real)om;
        CHECK(tt_stsmc_step(&p, &s, &m, &ref, (tt_real)dt, &out) == TT_OK);
        if (n >= 10000) {
            if (fabs((double)out.e2[0]) > late) late = fabs((double)out.e2[0]);
            if (fabs((double)s.z[0] - d) > zerr) zerr = fabs((double)s.z[0] - d);
        }
        a = (double)out.u[0] / J + d;
        th += om * dt + 0.5 * a * dt * dt;
        om += a * dt;
    }
    printf("stsmc roll loop: max |e2| over [10, 20] s = %.3e rad/s, max |z - d| = %.3e rad/s^2, |e1| = %.3e rad\n",
           late, zerr, fabs(th));
    CHECK(late < 1e-4);
    CHECK(zerr < 0.05);
    CHECK(fabs(th) < 1e-4);
}

static int windup_moves(int anti_windup)
{
    tt_stsmc_params p;
    tt_stsmc_state s, prev;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int i, k, deeper = 0, saturated = 0;
    st_params(&p);
    p.outer.u_max[0] = p.outer.u_max[1] = p.outer.u_max[2] = TT_R(0.05);
    p.outer.anti_windup = anti_windup;
    CHECK(tt_stsmc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    ref.yd[0] = TT_R(0.05);
    ref.yd[2] = TT_R(-0.03);
    for (k = 0; k < 3000; ++k) {
        const double t = 1e-3 * k;
        m.Z[0] = (tt_real)(-0.03 + 0.01 * sin(t)); m.Z[1] = (tt_real)(0.03 * cos(3 * t));
        m.Z[2] = (tt_real)(0.02 * sin(2 * t));
        m.Omega[0] = (tt_real)(0.2 * sin(7 * t)); m.Omega[1] = (tt_real)(-0.1 * cos(t)); m.Omega[2] = TT_R(0.05);
        prev = s;
        CHECK(tt_stsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        for (i = 0; i < 3; ++i) {
            const int sat = out.u[i] >= p.outer.u_max[i] ? 1 : (out.u[i] <= -p.outer.u_max[i] ? -1 : 0);
            CHECK(tt_fabs(out.u[i]) <= p.outer.u_max[i]);
            if (!sat) continue;
            ++saturated;
            if (sat * -(s.z[i] - prev.z[i]) > 0) ++deeper;   /* du_i/dz_i = -J_i */
            if (sat * -(s.e0[i] - prev.e0[i]) > 0) ++deeper; /* du_i/de0_i < 0 */
        }
    }
    CHECK(saturated > 1000);
    return deeper;
}

static void test_anti_windup(void)
{
    const int with = windup_moves(1), without = windup_moves(0);
    printf("stsmc anti-windup: z/e0 steps deeper into saturation: %d with, %d without\n", with, without);
    CHECK(with == 0);
    CHECK(without > 100);
}

static void test_hardening(void)
{
    tt_stsmc_params p;
    tt_stsmc_state s, before;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    tt_real last[3];
    int i;
    st_params(&p);
    CHECK(tt_stsmc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    memset(&m, 0, sizeof m);
    m.Z[0] = TT_R(0.02); m.Z[1] = TT_R(-0.01); m.Z[2] = TT_R(0.03);
    m.Omega[0] = TT_R(0.1); m.Omega[1] = TT_R(0.2); m.Omega[2] = TT_R(-0.1);
    CHECK(tt_stsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    CHECK(tt_stsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    for (i = 0; i < 3; ++i) last[i] = out.u[i];
    before = s;
    m.Omega[1] = (tt_real)NAN;
    CHECK(tt_stsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_INPUT_NONFINITE);
    m.Omega[1] = TT_R(0.2);
    ref.yd_ddot[0] = (tt_real)-INFINITY;
    CHECK(tt_stsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_INPUT_NONFINITE);
    ref.yd_ddot[0] = 0;
    CHECK(tt_stsmc_step(&p, &s, &m, &ref, 0, &out) == TT_ERR_DT);
    CHECK(tt_stsmc_step(&p, &s, &m, &ref, TT_R(-1e-3), &out) == TT_ERR_DT);
    CHECK(tt_stsmc_step(&p, &s, &m, &ref, (tt_real)NAN, &out) == TT_ERR_DT);
#ifdef TT_SINGLE_PRECISION
    m.Omega[0] = (tt_real)1e30;
    m.Omega[2] = (tt_real)-1e30;
#else
    m.Omega[0] = 1e200;
    m.Omega[2] = -1e200;
#endif
    CHECK(tt_stsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_OUTPUT_NONFINITE);
    m.Omega[0] = TT_R(0.1);
    m.Omega[2] = TT_R(-0.1);
    m.Z[1] = (tt_real)(3.14159265358979323846 / 2);
    CHECK(tt_stsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_SINGULAR);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
    CHECK(tt_stsmc_step(0, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_NULL);
}

static void test_reset_and_checks(void)
{
    tt_stsmc_params p;
    tt_stsmc_state s, fresh;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    const char *field = 0;
    int k;
    st_params(&p);
    memset(&s, 0x5a, sizeof s);
    memset(&fresh, 0xa5, sizeof fresh);
    CHECK(tt_stsmc_init(&p, &fresh) == TT_OK && tt_stsmc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    ref.yd[0] = TT_R(0.05);
    for (k = 0; k < 200; ++k) {
        m.Z[0] = (tt_real)(0.01 * sin(0.01 * k)); m.Z[1] = TT_R(-0.02); m.Z[2] = TT_R(0.01);
        m.Omega[0] = TT_R(0.3); m.Omega[1] = (tt_real)(-0.1 * cos(0.02 * k)); m.Omega[2] = TT_R(0.05);
        CHECK(tt_stsmc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    }
    CHECK(memcmp(&s, &fresh, sizeof s) != 0);
    tt_stsmc_reset(&p, &s);
    CHECK(memcmp(&s, &fresh, sizeof s) == 0);

    CHECK(tt_stsmc_check(&p, &field) == TT_OK && field == 0);
    p.k1[1] = 0;
    CHECK(tt_stsmc_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "k1") == 0);
    st_params(&p);
    p.k2[2] = (tt_real)NAN;
    CHECK(tt_stsmc_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "k2") == 0);
    CHECK(tt_stsmc_init(&p, &s) == TT_ERR_PARAM);
    st_params(&p);
    p.outer.k2[0] = -1;
    CHECK(tt_stsmc_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "outer.k2") == 0);
    CHECK(tt_stsmc_check(&p, 0) == TT_ERR_PARAM);
    CHECK(tt_stsmc_check(0, &field) == TT_ERR_NULL);
}

int main(void)
{
    test_scalar_convergence();
    test_scalar_violation();
    test_sign_zero();
    test_zero_error();
    test_closed_loop_roll();
    test_anti_windup();
    test_hardening();
    test_reset_and_checks();
    TEST_MAIN_END();
}

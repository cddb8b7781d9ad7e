/* test_indi.c - properties of the INDI law. Runs in both precisions. */
#include "tt_test.h"
#include "tiltri/flight/tt_indi.h"

#ifdef TT_SINGLE_PRECISION
#define RTOL 1e-5
#define ATOL 1e-4 /* rad/s^2: float rounding of Omega (~1e-8 rad/s) divided by dt = 1e-3 s */
#else
#define RTOL 1e-13
#define ATOL 1e-11
#endif

static void indi_params(tt_indi_params *p, double cutoff_hz)
{
    memset(p, 0, sizeof *p);
    paper_outer(&p->outer);
    p->cutoff_hz = (tt_real)cutoff_hz;
}

/* Closed loop on J Omega_dot = u + d with a constant d unknown to the law (no gyroscopic term),
 * Z_dot = Omega (small angles, Euler), Omega exact under the zero-order hold of u.
 * Returns the worst |achieved angular acceleration - nu| over samples k >= k_from;
 * *v_err: worst |v - d/J| there; *uj_max: worst |u/J| over the run. At k = 100 the reference
 * acceleration steps by 2 rad/s^2 on every axis. */
static double closed_loop(double cutoff_hz, const double d[3], long n, long k_from, double *v_err,
                          double *uj_max)
{
    tt_indi_params p;
    tt_indi_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    tt_outer_terms o;
    double Z[3] = {0.02, -0.01, 0.03}, W[3] = {0.1, -0.05, 0.02}, worst = 0;
    const double dt = 1e-3;
    long k;
    int i;
    indi_params(&p, cutoff_hz);
    CHECK(tt_indi_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    *v_err = 0;
    *uj_max = 0;
    for (k = 0; k < n; ++k) {
        double Wn[3];
        for (i = 0; i < 3; ++i) {
            m.Z[i] = (tt_real)Z[i];
            m.Omega[i] = (tt_real)W[i];
            ref.yd_ddot[i] = k >= 100 ? TT_R(2.0) : TT_R(0.0);
            ref.yd[i] = (tt_real)(0.05 * sin(1e-3 * (double)k));
        }
        CHECK(tt_outer_eval(&p.outer, s.e0, &m, &ref, &o) == TT_OK);
        CHECK(tt_indi_step(&p, &s, &m, &ref, (tt_real)dt, &out) == TT_OK);
        for (i = 0; i < 3; ++i) {
            const double J = (double)p.outer.J[i];
            const double nu = (double)o.x2c_dot[i] - (double)p.outer.k2[i] * (double)o.e2[i] - (double)o.RinvT_e1[i];
            Wn[i] = W[i] + dt * ((double)out.u[i] + d[i]) / J;
            if (k >= k_from) {
                const double acc = (Wn[i] - W[i]) / dt;
                if (fabs(acc - nu) > worst) worst = fabs(acc - nu);
                if (fabs((double)out.v[i] - d[i] / J) > *v_err) *v_err = fabs((double)out.v[i] - d[i] / J);
            }
            if (fabs((double)out.u[i]) / J > *uj_max) *uj_max = fabs((double)out.u[i]) / J;
        }
        for (i = 0; i < 3; ++i) {
            Z[i] += dt * W[i];
            W[i] = Wn[i];
        }
    }
    return worst;
}

/* Pass-through (cutoff 0, and cutoff at Nyquist): from the second sample on the achieved
 * acceleration is nu to rounding, the unknown constant disturbance cancelled. */
static void test_exact_inversion(void)
{
    const double d[3] = {0.3, -0.5, 0.2};
    double v_err, w, worst;
    worst = closed_loop(0.0, d, 3000, 1, &v_err, &w);
    printf("pass-through (cutoff 0): max |Omega_dot - nu| = %.3g rad/s^2 from sample 1, max |v - d/J| = %.3g\n",
           worst, v_err);
    CHECK(worst <= ATOL);
    CHECK(v_err <= ATOL);
    worst = closed_loop(500.0, d, 3000, 1, &v_err, &w); /* 500 Hz = 1/(2 dt) */
    printf("pass-through (cutoff at Nyquist): max |Omega_dot - nu| = %.3g rad/s^2\n", worst);
    CHECK(worst <= ATOL);
    /* sample 0 has no previous rate: the disturbance acts there uncancelled */
    worst = closed_loop(0.0, d, 3, 0, &v_err, &w);
    CHECK(worst > 1.0);
}

/* Filter on (30 Hz at 1 kHz): the same in steady state. */
static void test_filtered_steady_state(void)
{
    const double d[3] = {0.3, -0.5, 0.2};
    double v_err, w, early, late;
    early = closed_loop(30.0, d, 3000, 1, &v_err, &w);
    late = closed_loop(30.0, d, 3000, 1000, &v_err, &w);
    printf("30 Hz filter: max |Omega_dot - nu| = %.3g rad/s^2 over the run, %.3g after 1 s; max |v - d/J| after 1 s = %.3g\n",
           early, late, v_err);
    CHECK(early > 1.0);  /* the filter lag shows in the transient */
    CHECK(late <= 10 * ATOL);
    CHECK(v_err <= 10 * ATOL);
}

/* Synchronisation: with d = 0 the reference-acceleration step at k = 100 steps the torque; the rate
 * and torque filters carry the same lag, so v = Omega_dot_f - J^-1 u_f (the increment error) stays
 * 0 to rounding through and after the transient while the torque itself jumps. */
static void test_synchronised(void)
{
    const double d[3] = {0, 0, 0};
    double v_err, uj_max;
    (void)closed_loop(30.0, d, 1500, 0, &v_err, &uj_max);
    printf("synchronisation (30 Hz, torque step): max |v| = %.3g rad/s^2 against max |u/J| = %.3g rad/s^2\n",
           v_err, uj_max);
    CHECK(uj_max > 1.0);
    CHECK(v_err <= ATOL);
}

/* Torque limit: |u| <= u_max, the applied (saturated) torque is the one fed back, e0 held. */
static void test_saturation(void)
{
    tt_indi_params p;
    tt_indi_state s, prev;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int k, i, saturated = 0, deeper = 0;
    indi_params(&p, 30.0);
    p.outer.u_max[0] = p.outer.u_max[1] = p.outer.u_max[2] = TT_R(0.05);
    p.outer.anti_windup = 1;
    CHECK(tt_indi_init(&p, &s) == TT_OK);
    for (k = 0; k < 3000; ++k) {
        const double t = 1e-3 * k;
        m.Z[0] = (tt_real)(-0.03 + 0.01 * sin(t)); m.Z[1] = (tt_real)(0.03 * cos(3 * t)); m.Z[2] = (tt_real)(0.02 * sin(2 * t));
        m.Omega[0] = (tt_real)(0.2 * sin(7 * t)); m.Omega[1] = (tt_real)(-0.1 * cos(t)); m.Omega[2] = TT_R(0.05);
        memset(&ref, 0, sizeof ref);
        ref.yd[0] = TT_R(0.05); ref.yd[2] = TT_R(-0.03);
        prev = s;
        CHECK(tt_indi_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        for (i = 0; i < 3; ++i) {
            const int sat = out.u[i] >= p.outer.u_max[i] ? 1 : (out.u[i] <= -p.outer.u_max[i] ? -1 : 0);
            CHECK(tt_fabs(out.u[i]) <= p.outer.u_max[i]);
            CHECK(s.u_last[i] == out.u[i]);
            if (!sat) continue;
            ++saturated;
            if (sat * -(s.e0[i] - prev.e0[i]) > 0) ++deeper;
        }
    }
    printf("saturation: %d saturated axis-samples, %d deepening e0 moves\n", saturated, deeper);
    CHECK(saturated > 1000);
    CHECK(deeper == 0);
}

static void test_checks_and_reset(void)
{
    tt_indi_params p;
    tt_indi_state s, fresh;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    const char *field = 0;
    int k;
    indi_params(&p, 30.0);
    CHECK(tt_indi_check(&p, &field) == TT_OK && field == 0);
    p.cutoff_hz = -1;
    CHECK(tt_indi_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "cutoff_hz") == 0);
    p.cutoff_hz = (tt_real)NAN;
    CHECK(tt_indi_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "cutoff_hz") == 0);
    CHECK(tt_indi_init(&p, &s) == TT_ERR_PARAM);
    indi_params(&p, 30.0);
    p.outer.J[0] = 0;
    CHECK(tt_indi_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "outer.J") == 0);
    CHECK(tt_indi_check(&p, 0) == TT_ERR_PARAM);

    indi_params(&p, 30.0);
    memset(&s, 0x5a, sizeof s);
    memset(&fresh, 0xa5, sizeof fresh);
    CHECK(tt_indi_init(&p, &fresh) == TT_OK && tt_indi_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    ref.yd[0] = TT_R(0.05);
    for (k = 0; k < 200; ++k) {
        m.Z[0] = (tt_real)(0.01 * sin(0.01 * k)); m.Z[1] = TT_R(-0.02); m.Z[2] = TT_R(0.01);
        m.Omega[0] = TT_R(0.3); m.Omega[1] = (tt_real)(-0.1 * cos(0.02 * k)); m.Omega[2] = TT_R(0.05);
        CHECK(tt_indi_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    }
    CHECK(memcmp(&s, &fresh, sizeof s) != 0);
    tt_indi_reset(&p, &s);
    CHECK(memcmp(&s, &fresh, sizeof s) == 0);
}

static void test_hardening(void)
{
    tt_indi_params p;
    tt_indi_state s, before;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    tt_real last[3];
    int i;
    indi_params(&p, 30.0);
    CHECK(tt_indi_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    m.Z[0] = TT_R(0.02); m.Z[1] = TT_R(-0.01); m.Z[2] = TT_R(0.03);
    m.Omega[0] = TT_R(0.1); m.Omega[1] = TT_R(0.2); m.Omega[2] = TT_R(-0.1);
    CHECK(tt_indi_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    m.Omega[0] = TT_R(0.12);
    CHECK(tt_indi_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    for (i = 0; i < 3; ++i) last[i] = out.u[i];
    before = s;
    m.Omega[1] = (tt_real)NAN;
    CHECK(tt_indi_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_INPUT_NONFINITE);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
    m.Omega[1] = TT_R(0.2);
    ref.yd[1] = (tt_real)-INFINITY;
    CHECK(tt_indi_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_INPUT_NONFINITE);
    ref.yd[1] = 0;
    CHECK(tt_indi_step(&p, &s, &m, &ref, 0, &out) == TT_ERR_DT);
    CHECK(tt_indi_step(&p, &s, &m, &ref, TT_R(-1e-3), &out) == TT_ERR_DT);
    CHECK(tt_indi_step(&p, &s, &m, &ref, (tt_real)NAN, &out) == TT_ERR_DT);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
#ifdef TT_SINGLE_PRECISION
    m.Omega[0] = (tt_real)3e38; m.Omega[2] = (tt_real)-3e38;
#else
    m.Omega[0] = 1.7e308; m.Omega[2] = -1.7e308;
#endif
    CHECK(tt_indi_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_OUTPUT_NONFINITE);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
    m.Omega[0] = TT_R(0.1); m.Omega[2] = TT_R(-0.1);
    m.Z[1] = (tt_real)(3.14159265358979323846 / 2);
    CHECK(tt_indi_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_SINGULAR);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    CHECK(tt_indi_step(&p, 0, &m, &ref, TT_R(1e-3), &out) == TT_ERR_NULL);
}

int main(void)
{
    test_exact_inversion();
    test_filtered_steady_state();
    test_synchronised();
    test_saturation();
    test_checks_and_reset();
    test_hardening();
    TEST_MAIN_END();
}

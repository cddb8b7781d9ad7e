/* test_pid.c - properties of the PX4-style attitude P / rate PID cascade (tt_pid.h). Runs in
 * both precisions. */
#include <complex.h>

#include "tt_test.h"
#include "tiltri/flight/tt_pid.h"

#ifdef TT_SINGLE_PRECISION
#define POLE_RTOL 2e-2 /* identified discrete poles vs continuous, relative (float law noise) */
#else
#define POLE_RTOL 1e-2
#endif

static void pid_params(tt_pid_params *p)
{
    int i;
    memset(p, 0, sizeof *p);
    paper_outer(&p->outer);
    p->yaw_weight = 1;
    for (i = 0; i < 3; ++i) {
        p->att_p[i] = 5;
        p->rate_p[i] = 20;
        p->rate_i[i] = 40;
        p->rate_d[i] = TT_R(0.05);
        p->int_max[i] = 1000;
    }
}

/* Roots of the monic polynomial z^n + c[0] z^(n-1) + ... + c[n-1] (Durand-Kerner). */
static void poly_roots(int n, const double complex *c, double complex *r)
{
    int it, k, j;
    for (k = 0; k < n; ++k) r[k] = cpow(0.4 + 0.9 * (double complex)I, k);
    for (it = 0; it < 2000; ++it) {
        for (k = 0; k < n; ++k) {
            double complex num = 1, den = 1;
            for (j = 0; j < n; ++j) num = num * r[k] + c[j];
            for (j = 0; j < n; ++j)
                if (j != k) den *= r[k] - r[j];
            r[k] -= num / den;
        }
    }
}

/* Gaussian elimination with partial pivoting, n <= 4, complex. */
static void solve_c(int n, double complex a[4][4], double complex *b)
{
    int i, j, k;
    for (k = 0; k < n; ++k) {
        int piv = k;
        for (i = k + 1; i < n; ++i)
            if (cabs(a[i][k]) > cabs(a[piv][k])) piv = i;
        for (j = 0; j < n; ++j) {
            double complex t = a[k][j];
            a[k][j] = a[piv][j];
            a[piv][j] = t;
        }
        {
            double complex t = b[k];
            b[k] = b[piv];
            b[piv] = t;
        }
        for (i = k + 1; i < n; ++i) {
            const double complex f = a[i][k] / a[k][k];
            for (j = k; j < n; ++j) a[i][j] -= f * a[k][j];
            b[i] -= f * b[k];
        }
    }
    for (i = n - 1; i >= 0; --i) {
        for (j = i + 1; j < n; ++j) b[i] -= a[i][j] * b[j];
        b[i] /= a[i][i];
    }
}

#define NMAX 20001

/* Roll-axis step of A [rad] through the C law on J theta_ddot = u (exact zero-order-hold
 * integration), roll only: R(Z) maps the roll Euler rate to p exactly and q = r = 0, so the
 * loop is exactly linear. Fills x[n] = theta(n dt) - A, returns the sample count. */
static int simulate_roll_step(const tt_pid_params *p, double dt, double A, double T, double *x)
{
    tt_pid_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    double th = 0, om = 0;
    int n, N = (int)(T / dt + 0.5);
    CHECK(tt_pid_init(p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    memset(&m, 0, sizeof m);
    ref.yd[0] = (tt_real)A;
    for (n = 0; n < N; ++n) {
        double a;
        x[n] = th - A;
        m.Z[0] = (tt_real)th;
        m.Omega[0] = (tt_real)om;
        CHECK(tt_pid_step(p, &s, &m, &ref, (tt_real)dt, &out) == TT_OK);
        a = (double)out.u[0] / (double)p->outer.J[0];
        th += om * dt + 0.5 * a * dt * dt;
        om += a * dt;
    }
    return N;
}

/* The continuous closed loop (1 + Kd) s^3 + Kp s^2 + (Kp Ka + Ki) s + Ki Ka and its step
 * response, against the sampled C law: the discrete poles identified from the simulated
 * response (least-squares AR(4) fit) map back through log(z)/dt onto the continuous poles,
 * and the response converges to the analytic one at first order in dt. */
static void test_linear_poles(void)
{
    tt_pid_params p;
    static double x[NMAX];
    const double A = 0.1;
    double Ka, Kp, Ki, Kd, err[2] = {0, 0};
    double complex c[3], pc[3], coef[3];
    int k, j, n, N, pass;
    pid_params(&p);
    Ka = (double)p.att_p[0]; Kp = (double)p.rate_p[0]; Ki = (double)p.rate_i[0]; Kd = (double)p.rate_d[0];
    c[0] = Kp / (1 + Kd);
    c[1] = (Kp * Ka + Ki) / (1 + Kd);
    c[2] = Ki * Ka / (1 + Kd);
    poly_roots(3, c, pc);
    /* analytic response x(t) = sum coef_k exp(p_k t): x(0) = -A, x'(0) = 0,
     * x''(0) = Kp Ka A / (1 + Kd) (the rate PID's first torque, D of a resting vehicle = 0) */
    {
        double complex V[4][4];
        for (j = 0; j < 3; ++j)
            for (k = 0; k < 3; ++k) V[j][k] = cpow(pc[k], j);
        coef[0] = -A;
        coef[1] = 0;
        coef[2] = Kp * Ka * A / (1 + Kd);
        solve_c(3, V, coef);
    }
    for (pass = 0; pass < 2; ++pass) {
        const double dt = pass ? 5e-4 : 1e-3;
        N = simulate_roll_step(&p, dt, A, 3.0, x);
        for (n = 0; n < N; ++n) {
            double complex xa = 0;
            for (k = 0; k < 3; ++k) xa += coef[k] * cexp(pc[k] * (n * dt));
            if (fabs(x[n] - creal(xa)) > err[pass]) err[pass] = fabs(x[n] - creal(xa));
        }
        if (pass == 0) {
            /* AR(3) on the response decimated by D = 25 samples from n0 = 50: the fast pole of the
             * backward-difference D term (near z = -K_d) has died out there, and the three slow
             * poles sit at z = exp(p D dt), well inside the unit circle, so the least-squares fit
             * is well conditioned. s = log(z)/(D dt) are the identified poles. */
            const int D = 25, n0 = 50, n_fit = 60;
            double complex M[4][4], b[4], cz[3], rz[3];
            int used[3] = {0, 0, 0};
            for (j = 0; j < 3; ++j) {
                b[j] = 0;
                for (k = 0; k < 3; ++k) M[j][k] = 0;
            }
            for (n = 3; n < n_fit; ++n)
                for (j = 0; j < 3; ++j) {
                    for (k = 0; k < 3; ++k) M[j][k] += x[n0 + D * (n - 1 - j)] * x[n0 + D * (n - 1 - k)];
                    b[j] += x[n0 + D * (n - 1 - j)] * x[n0 + D * n];
                }
            solve_c(3, M, b);
            for (j = 0; j < 3; ++j) cz[j] = -b[j];
            poly_roots(3, cz, rz);
            for (k = 0; k < 3; ++k) {
                int best = -1;
                double bd = 1e300;
                for (j = 0; j < 3; ++j) {
                    const double d = cabs(clog(rz[j]) / (D * dt) - pc[k]);
                    if (!used[j] && d < bd) { bd = d; best = j; }
                }
                used[best] = 1;
                printf("pid pole: continuous %9.4f %+9.4fi  identified %9.4f %+9.4fi  |diff|/|p| = %.2e\n",
                       creal(pc[k]), cimag(pc[k]), creal(clog(rz[best]) / (D * dt)),
                       cimag(clog(rz[best]) / (D * dt)), bd / cabs(pc[k]));
                CHECK(bd <= POLE_RTOL * cabs(pc[k]));
                CHECK(creal(pc[k]) < 0);
            }
        }
    }
    printf("pid step response vs analytic: max |err| = %.3e rad (dt 1e-3), %.3e rad (dt 5e-4), ratio %.2f\n",
           err[0], err[1], err[0] / err[1]);
    CHECK(err[0] < 0.01 * A); /* 1 % of A at dt = 1 ms */
    CHECK(err[0] / err[1] > 1.7 && err[0] / err[1] < 2.3); /* first order in dt */
}

static void test_zero_error_zero_torque(void)
{
    tt_pid_params p;
    tt_pid_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int i, k;
    pid_params(&p);
    p.d_cutoff_hz = 30;
    for (i = 0; i < 3; ++i) p.rate_ff[i] = TT_R(0.1);
    CHECK(tt_pid_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    memset(&m, 0, sizeof m);
    ref.yd[0] = m.Z[0] = TT_R(0.05);
    ref.yd[1] = m.Z[1] = TT_R(-0.02);
    ref.yd[2] = m.Z[2] = TT_R(0.3);
    for (k = 0; k < 10; ++k) {
        CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        for (i = 0; i < 3; ++i) CHECK(out.u[i] == 0 && out.v[i] == 0 && out.e1[i] == 0 && out.e2[i] == 0);
    }
}

/* Constant rate error: the integrator climbs to int_max and stays there. */
static void test_integrator_limit(void)
{
    tt_pid_params p;
    tt_pid_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int i, k;
    pid_params(&p);
    for (i = 0; i < 3; ++i) p.int_max[i] = TT_R(0.5);
    CHECK(tt_pid_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    memset(&m, 0, sizeof m);
    m.Omega[0] = TT_R(0.2);
    m.Omega[1] = TT_R(-0.3);
    for (k = 0; k < 2000; ++k) {
        CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        for (i = 0; i < 3; ++i) CHECK(tt_fabs(s.integ[i]) <= p.int_max[i]);
    }
    CHECK(s.integ[0] == -p.int_max[0] && s.integ[1] == p.int_max[1] && s.integ[2] == 0);
    printf("pid integrator limit: integ = (%g, %g, %g) with int_max 0.5\n", (double)s.integ[0],
           (double)s.integ[1], (double)s.integ[2]);
}

/* A saturated axis: with anti-windup the integrator never moves deeper; without, it does. */
static int windup_moves(int anti_windup)
{
    tt_pid_params p;
    tt_pid_state s, prev;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int i, k, deeper = 0, saturated = 0;
    pid_params(&p);
    p.outer.u_max[0] = p.outer.u_max[1] = p.outer.u_max[2] = TT_R(0.05);
    p.outer.anti_windup = anti_windup;
    CHECK(tt_pid_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    for (k = 0; k < 2000; ++k) {
        const double t = 1e-3 * k;
        m.Z[0] = (tt_real)(-0.1 + 0.01 * sin(t)); m.Z[1] = (tt_real)(0.08 * cos(3 * t)); m.Z[2] = TT_R(0.05);
        m.Omega[0] = (tt_real)(0.2 * sin(7 * t)); m.Omega[1] = TT_R(-0.1); m.Omega[2] = TT_R(0.05);
        prev = s;
        CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        for (i = 0; i < 3; ++i) {
            const int sat = out.u[i] >= p.outer.u_max[i] ? 1 : (out.u[i] <= -p.outer.u_max[i] ? -1 : 0);
            CHECK(tt_fabs(out.u[i]) <= p.outer.u_max[i]);
            if (!sat) continue;
            ++saturated;
            if (sat * (s.integ[i] - prev.integ[i]) > 0) ++deeper; /* du_i/dI_i = J_i > 0 */
        }
    }
    CHECK(saturated > 1000);
    return deeper;
}

static void test_anti_windup(void)
{
    const int with = windup_moves(1), without = windup_moves(0);
    printf("pid anti-windup: integrator steps deeper into saturation: %d with, %d without\n", with, without);
    CHECK(with == 0);
    CHECK(without > 100);
}

/* Rate limit and yaw weight shape the rate setpoint; R(Z) couples yaw into p, q at a tilt. */
static void test_setpoint(void)
{
    tt_pid_params p;
    tt_pid_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    pid_params(&p);
    p.yaw_weight = TT_R(0.25);
    p.rate_max[0] = TT_R(0.3);
    CHECK(tt_pid_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    memset(&m, 0, sizeof m);
    m.Z[0] = TT_R(0.2);  /* roll error 0.2: 5 * 0.2 = 1 rad/s, clipped to 0.3 */
    m.Z[2] = TT_R(-0.4); /* yaw error -0.4: 0.25 * 5 * 0.4 = 0.5 rad/s Euler rate */
    CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    CHECK_CLOSE(out.e2[0], 0.3, 1e-6);                          /* e2 = Omega - w_sp = -w_sp */
    CHECK_CLOSE(out.e2[1], -sin(0.2) * 0.5, 1e-6);                /* -(cth sphi zsp2), cth = 1 */
    CHECK_CLOSE(out.e2[2], -cos(0.2) * 0.5, 1e-6);
}

/* D filter: on a rate ramp Omega = a t the filtered derivative settles to a, so v has -K_d a. */
static void test_d_filter(void)
{
    tt_pid_params p;
    tt_pid_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out, out_nf;
    tt_pid_state s_nf;
    tt_pid_params q;
    const double acc = 2.0, dt = 1e-3;
    double max_raw = 0, max_f = 0;
    int k;
    pid_params(&p);
    p.rate_p[0] = p.rate_i[0] = 0;
    p.att_p[0] = 0;
    p.rate_d[0] = 1;
    p.d_cutoff_hz = 20;
    q = p;
    q.d_cutoff_hz = 0;
    CHECK(tt_pid_init(&p, &s) == TT_OK && tt_pid_init(&q, &s_nf) == TT_OK);
    memset(&ref, 0, sizeof ref);
    memset(&m, 0, sizeof m);
    for (k = 0; k < 500; ++k) {
        m.Omega[0] = (tt_real)(acc * k * dt);
        CHECK(tt_pid_step(&p, &s, &m, &ref, (tt_real)dt, &out) == TT_OK);
    }
    CHECK_CLOSE(out.v[0], -acc, 1e-3 * acc);
    /* a 400 Hz rate oscillation (f_s = 1 kHz): the 20 Hz filter cuts its D term */
    CHECK(tt_pid_init(&p, &s) == TT_OK);
    for (k = 0; k < 500; ++k) {
        m.Omega[0] = (tt_real)(0.01 * sin(2 * 3.14159265358979323846 * 400 * k * dt));
        CHECK(tt_pid_step(&p, &s, &m, &ref, (tt_real)dt, &out) == TT_OK);
        CHECK(tt_pid_step(&q, &s_nf, &m, &ref, (tt_real)dt, &out_nf) == TT_OK);
        if (k > 250) {
            if (fabs((double)out.v[0]) > max_f) max_f = fabs((double)out.v[0]);
            if (fabs((double)out_nf.v[0]) > max_raw) max_raw = fabs((double)out_nf.v[0]);
        }
    }
    printf("pid D filter 20 Hz at 400 Hz: |D| %.4g filtered vs %.4g raw (ratio %.2e)\n", max_f, max_raw,
           max_f / max_raw);
    CHECK(max_f < 0.01 * max_raw);
}

static void test_hardening(void)
{
    tt_pid_params p;
    tt_pid_state s, before;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    tt_real last[3];
    int i;
    pid_params(&p);
    p.d_cutoff_hz = 50;
    CHECK(tt_pid_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    memset(&m, 0, sizeof m);
    m.Z[0] = TT_R(0.02); m.Z[1] = TT_R(-0.01); m.Omega[1] = TT_R(0.2);
    CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    m.Omega[1] = TT_R(0.25);
    CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    for (i = 0; i < 3; ++i) last[i] = out.u[i];
    CHECK(last[0] != 0 && last[1] != 0);
    before = s;
    m.Omega[1] = (tt_real)NAN;
    CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_INPUT_NONFINITE);
    m.Omega[1] = TT_R(0.2);
    ref.yd_dot[2] = (tt_real)INFINITY;
    CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_INPUT_NONFINITE);
    ref.yd_dot[2] = 0;
    CHECK(tt_pid_step(&p, &s, &m, &ref, 0, &out) == TT_ERR_DT);
    CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(-1e-3), &out) == TT_ERR_DT);
    CHECK(tt_pid_step(&p, &s, &m, &ref, (tt_real)NAN, &out) == TT_ERR_DT);
    CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(0.01), &out) == TT_ERR_PARAM); /* 50 Hz = Nyquist */
#ifdef TT_SINGLE_PRECISION
    m.Omega[0] = (tt_real)3e38; /* finite, but K_p e_w overflows */
#else
    m.Omega[0] = 1.7e308;
#endif
    CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_OUTPUT_NONFINITE);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
    CHECK(tt_pid_step(0, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_NULL);
    CHECK(tt_pid_step(&p, 0, &m, &ref, TT_R(1e-3), &out) == TT_ERR_NULL);
}

static void test_reset(void)
{
    tt_pid_params p;
    tt_pid_state s, fresh;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int k;
    pid_params(&p);
    p.d_cutoff_hz = 40;
    memset(&s, 0x5a, sizeof s);
    memset(&fresh, 0xa5, sizeof fresh);
    CHECK(tt_pid_init(&p, &fresh) == TT_OK && tt_pid_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    ref.yd[0] = TT_R(0.05);
    for (k = 0; k < 200; ++k) {
        m.Z[0] = (tt_real)(0.01 * sin(0.01 * k)); m.Z[1] = TT_R(-0.02); m.Z[2] = TT_R(0.01);
        m.Omega[0] = TT_R(0.3); m.Omega[1] = (tt_real)(-0.1 * cos(0.02 * k)); m.Omega[2] = TT_R(0.05);
        CHECK(tt_pid_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    }
    CHECK(memcmp(&s, &fresh, sizeof s) != 0);
    tt_pid_reset(&p, &s);
    CHECK(memcmp(&s, &fresh, sizeof s) == 0);
}

static void test_check_names(void)
{
    tt_pid_params p;
    tt_pid_state s;
    const char *field = 0;
    pid_params(&p);
    CHECK(tt_pid_check(&p, &field) == TT_OK && field == 0);
    p.outer.k1[0] = 0; /* not read by this law */
    CHECK(tt_pid_check(&p, &field) == TT_OK);
    p.outer.J[2] = 0;
    CHECK(tt_pid_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "outer.J") == 0);
    pid_params(&p);
    p.yaw_weight = TT_R(1.5);
    CHECK(tt_pid_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "yaw_weight") == 0);
    pid_params(&p);
    p.rate_d[1] = -1;
    CHECK(tt_pid_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "rate_d") == 0);
    pid_params(&p);
    p.int_max[0] = (tt_real)NAN;
    CHECK(tt_pid_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "int_max") == 0);
    pid_params(&p);
    p.d_cutoff_hz = (tt_real)INFINITY;
    CHECK(tt_pid_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "d_cutoff_hz") == 0);
    CHECK(tt_pid_init(&p, &s) == TT_ERR_PARAM);
    pid_params(&p);
    p.outer.anti_windup = 2;
    CHECK(tt_pid_check(&p, 0) == TT_ERR_PARAM);
    CHECK(tt_pid_check(0, &field) == TT_ERR_NULL);
}

int main(void)
{
    test_linear_poles();
    test_zero_error_zero_torque();
    test_integrator_limit();
    test_anti_windup();
    test_setpoint();
    test_d_filter();
    test_hardening();
    test_reset();
    test_check_names();
    TEST_MAIN_END();
}

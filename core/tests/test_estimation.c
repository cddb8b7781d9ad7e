/* test_estimation.c - the gyro low-pass filter (tt_lpf.h) and the attitude estimator
 * (tt_mahony.h) against closed-form references computed here in double. Runs in both precisions:
 * the float build is held to the looser tolerances below, each derived where it is defined. */
#include <stdlib.h>

#include "tiltri/flight/tt_lpf.h"
#include "tiltri/flight/tt_mahony.h"
#include "tt_test.h"

#define PI 3.14159265358979323846
#define GRAV 9.80665

#ifdef TT_SINGLE_PRECISION
/* Float keeps 24 bits (6e-8); the filter's feedback (1 + a1 + a2 = 0.03 at f_c/f_s = 0.05)
 * and the 2000-sample DFT raise that to a few 1e-6. */
#define LPF_MAG_TOL 2e-5     /* |H| measured by a sine, absolute          */
#define LPF_PHASE_TOL 2e-5   /* arg H, rad                                */
#define LPF_DC_TOL 2e-5      /* DC gain and the first sample after reset, relative */
/* Estimator in float against the same equations in double (test_float_vs_double): the float
 * quaternion takes ~1e-7 rad of rounding a step, a random walk that the corrections pull back.
 * The weakest-held direction is the heading: k_P w_heading cos(theta) with the heading in 1 sample
 * of 4, 0.3 1/s level and 0.05 1/s at the run's 81 deg of pitch, so up to 20 s = 5000 steps of
 * walk: sqrt(5000) 1e-7 = 7e-6 rad (measured 6e-6). b_hat integrates k_I times that difference
 * (measured 2e-6 rad/s). Bounds: 3e-5 rad on the attitude, 1e-5 rad/s on rate and bias; the
 * Euler angles within 2 EST_ANG_TOL / cos(theta) (their sensitivity to a small rotation). */
#define EST_ANG_TOL 3e-5     /* rad   */
#define EST_RATE_TOL 1e-5    /* rad/s */
#define EST_TRACK_TOL 5e-5   /* rad, rotating-vehicle tracking error bound */
#else
#define LPF_MAG_TOL 1e-11
#define LPF_PHASE_TOL 1e-11
#define LPF_DC_TOL 1e-12
#define EST_ANG_TOL 1e-12
#define EST_RATE_TOL 1e-13
/* Rotating vehicle, exact sensors: the only error source is the Euler step's rotation angle,
 * 2 atan(|w| dt/2) in place of |w| dt, short by (|w| dt)^3/12 = 1e-8 rad a step at 1 rad/s and
 * dt = 5 ms, a drift of 2e-6 rad/s that k_P = 1 holds at ~2e-6 rad; 1e-5 leaves margin. */
#define EST_TRACK_TOL 1e-5
#endif

/* ---------------------------------------------------------------- double quaternion helpers */

static void qmul(const double a[4], const double b[4], double c[4])
{
    double t[4];
    t[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    t[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    t[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    t[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    memcpy(c, t, sizeof t);
}

/* exp of the rotation vector v [rad]: the rotation by |v| about v/|v| */
static void qexp(const double v[3], double q[4])
{
    const double a = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double k = a > 0 ? sin(a / 2) / a : 0.5;
    q[0] = cos(a / 2);
    q[1] = k * v[0];
    q[2] = k * v[1];
    q[3] = k * v[2];
}

static void q_from_euler(const double Z[3], double q[4])
{
    const double ex[3] = {Z[0], 0, 0}, ey[3] = {0, Z[1], 0}, ez[3] = {0, 0, Z[2]};
    double qx[4], qy[4], qz[4], t[4];
    qexp(ex, qx);
    qexp(ey, qy);
    qexp(ez, qz);
    qmul(qz, qy, t);
    qmul(t, qx, q); /* R = Rz Ry Rx */
}

/* R(q)^T v: a NED vector in body */
static void rot_t(const double q[4], const double v[3], double b[3])
{
    const double qc[4] = {q[0], -q[1], -q[2], -q[3]}, vq[4] = {0, v[0], v[1], v[2]};
    double t[4], r[4];
    qmul(qc, vq, t);
    qmul(t, q, r);
    b[0] = r[1];
    b[1] = r[2];
    b[2] = r[3];
}

/* R(q) v: a body vector in NED */
static void rot(const double q[4], const double v[3], double n[3])
{
    const double qc[4] = {q[0], -q[1], -q[2], -q[3]};
    rot_t(qc, v, n);
}

/* ZYX Euler angles from the rotation matrix's columns, independently of the library's formula */
static void euler_of(const double q[4], double Z[3])
{
    const double ex[3] = {1, 0, 0}, ey[3] = {0, 1, 0}, ez[3] = {0, 0, 1};
    double c1[3], c2[3], c3[3];
    rot(q, ex, c1); /* first column: r11 r21 r31 */
    rot(q, ey, c2);
    rot(q, ez, c3);
    Z[0] = atan2(c2[2], c3[2]);
    Z[1] = -asin(c1[2] > 1 ? 1 : (c1[2] < -1 ? -1 : c1[2]));
    Z[2] = atan2(c1[1], c1[0]);
}

/* angle [rad] of the rotation between q and the tt_real quaternion e */
static double q_err(const double q[4], const tt_real e[4])
{
    const double ec[4] = {(double)e[0], -(double)e[1], -(double)e[2], -(double)e[3]};
    double d[4];
    qmul(ec, q, d);
    return 2 * atan2(sqrt(d[1] * d[1] + d[2] * d[2] + d[3] * d[3]), fabs(d[0]));
}

static double wrap(double a)
{
    while (a > PI) a -= 2 * PI;
    while (a < -PI) a += 2 * PI;
    return a;
}

/* The truth of a vehicle at rate w (body, constant over the sample) and its exact sensors:
 * q advanced by the exact rotation of the sample, accel = R^T (0, 0, -g), heading = psi. */
typedef struct {
    double q[4];
} truth;

static void truth_step(truth *t, const double w[3], double dt)
{
    const double v[3] = {w[0] * dt, w[1] * dt, w[2] * dt};
    double e[4], n;
    int i;
    qexp(v, e);
    qmul(t->q, e, t->q);
    n = sqrt(t->q[0] * t->q[0] + t->q[1] * t->q[1] + t->q[2] * t->q[2] + t->q[3] * t->q[3]);
    for (i = 0; i < 4; ++i) t->q[i] /= n;
}

static void sensors(const truth *t, const double w[3], const double bias[3], double accel_scale,
                    tt_real gyro[3], tt_real accel[3], tt_real *psi)
{
    const double f[3] = {0, 0, -GRAV * accel_scale};
    double a[3], Z[3];
    int i;
    rot_t(t->q, f, a);
    euler_of(t->q, Z);
    for (i = 0; i < 3; ++i) {
        gyro[i] = (tt_real)(w[i] + bias[i]);
        accel[i] = (tt_real)a[i];
    }
    *psi = (tt_real)Z[2];
}

/* ---------------------------------------------------------------------------- low-pass filter */

static void lpf_set(tt_lpf_params *p, double fc, double fs)
{
    p->cutoff_hz = (tt_real)fc;
    p->sample_hz = (tt_real)fs;
}

static void test_lpf_check(void)
{
    tt_lpf_params p;
    const char *f = 0;
    lpf_set(&p, 50, 1000);
    CHECK(tt_lpf_check(&p, &f) == TT_OK);
    CHECK(tt_lpf_check(0, &f) == TT_ERR_NULL);
    p.sample_hz = 0;
    f = 0;
    CHECK(tt_lpf_check(&p, &f) == TT_ERR_PARAM && f && strcmp(f, "sample_hz") == 0);
    p.sample_hz = (tt_real)NAN;
    CHECK(tt_lpf_check(&p, &f) == TT_ERR_PARAM && strcmp(f, "sample_hz") == 0);
    p.sample_hz = (tt_real)INFINITY;
    CHECK(tt_lpf_check(&p, &f) == TT_ERR_PARAM && strcmp(f, "sample_hz") == 0);
    lpf_set(&p, 500, 1000); /* at Nyquist */
    f = 0;
    CHECK(tt_lpf_check(&p, &f) == TT_ERR_PARAM && f && strcmp(f, "cutoff_hz") == 0);
    lpf_set(&p, 800, 1000);
    CHECK(tt_lpf_check(&p, &f) == TT_ERR_PARAM && strcmp(f, "cutoff_hz") == 0);
    lpf_set(&p, 50, 1000);
    p.cutoff_hz = (tt_real)NAN;
    CHECK(tt_lpf_check(&p, &f) == TT_ERR_PARAM && strcmp(f, "cutoff_hz") == 0);
    lpf_set(&p, 0, 1000);
    CHECK(tt_lpf_check(&p, 0) == TT_OK);
    lpf_set(&p, -3, 1000);
    CHECK(tt_lpf_check(&p, 0) == TT_OK);
    lpf_set(&p, 499.9, 1000);
    CHECK(tt_lpf_check(&p, 0) == TT_OK);
    {
        tt_lpf_state s;
        lpf_set(&p, 600, 1000);
        CHECK(tt_lpf_init(&p, &s, 0) == TT_ERR_PARAM);
        CHECK(tt_lpf_init(0, &s, 0) == TT_ERR_NULL);
    }
}

/* The analytic response of the prewarped bilinear Butterworth filter (tt_lpf.h). */
static void lpf_analytic(double f, double fc, double fs, double *mag, double *phase)
{
    const double r = tan(PI * f / fs) / tan(PI * fc / fs);
    *mag = 1 / sqrt(1 + r * r * r * r);
    *phase = -atan2(sqrt(2.0) * r, 1 - r * r);
}

/* Drive sin (axis 0), cos (axis 1) and 3 sin (axis 2) at f through the filter, let 2000 samples
 * of transient die out (pole radius sqrt(a2) <= 0.8 here: 0.8^2000 = 0), and read amplitude and
 * phase from a DFT over the next M samples, an integer number of periods (no leakage). */
static void lpf_measure(double f, double fc, double fs, double *mag, double *phase)
{
    enum { SETTLE = 2000, M = 2000 };
    tt_lpf_params p;
    tt_lpf_state s;
    double I[3] = {0, 0, 0}, Q[3] = {0, 0, 0};
    int n, i;
    lpf_set(&p, fc, fs);
    CHECK(tt_lpf_init(&p, &s, 0) == TT_OK);
    for (n = 0; n < SETTLE + M; ++n) {
        const double ph = 2 * PI * f * n / fs;
        tt_real in[3], out[3];
        in[0] = (tt_real)sin(ph);
        in[1] = (tt_real)cos(ph);
        in[2] = (tt_real)(3 * sin(ph));
        CHECK(tt_lpf_step(&p, &s, in, out) == TT_OK);
        if (n >= SETTLE) {
            /* y = A sin(ph + arg): sum y sin = A cos(arg) M/2, sum y cos = A sin(arg) M/2 */
            I[0] += (double)out[0] * sin(ph);
            Q[0] += (double)out[0] * cos(ph);
            I[1] += (double)out[1] * cos(ph);   /* cos(ph + arg) = cos cos - sin sin */
            Q[1] -= (double)out[1] * sin(ph);
            I[2] += (double)out[2] * sin(ph) / 3;
            Q[2] += (double)out[2] * cos(ph) / 3;
        }
    }
    for (i = 0; i < 3; ++i) {
        mag[i] = 2 * sqrt(I[i] * I[i] + Q[i] * Q[i]) / M;
        phase[i] = atan2(Q[i], I[i]);
    }
}

static void test_lpf_frequency_response(void)
{
    /* two designs, each at 0.1 f_c, f_c and 3 f_c; every f makes an integer number of periods
     * in 2000 samples at 1 kHz */
    const double fcs[2] = {50, 100}, mult[3] = {0.1, 1, 3};
    double worst_mag = 0, worst_ph = 0;
    int d, k, i;
    for (d = 0; d < 2; ++d)
        for (k = 0; k < 3; ++k) {
            const double fc = fcs[d], f = mult[k] * fc, fs = 1000;
            double mag[3], phase[3], am, ap;
            lpf_measure(f, fc, fs, mag, phase);
            lpf_analytic(f, fc, fs, &am, &ap);
            if (k == 1) {
                CHECK_CLOSE(am, 1 / sqrt(2.0), 1e-15); /* prewarping: -3 dB exactly at f_c */
                CHECK_CLOSE(ap, -PI / 2, 1e-15);
            }
            for (i = 0; i < 3; ++i) {
                CHECK_CLOSE(mag[i], am, LPF_MAG_TOL);
                CHECK_CLOSE(phase[i], ap, LPF_PHASE_TOL);
                if (fabs(mag[i] - am) > worst_mag) worst_mag = fabs(mag[i] - am);
                if (fabs(phase[i] - ap) > worst_ph) worst_ph = fabs(phase[i] - ap);
            }
        }
    printf("lpf: |H| and arg H by sine vs analytic, f = 0.1, 1, 3 f_c: worst %.2g (gain), %.2g rad\n",
           worst_mag, worst_ph);
}

/* Constant input: the output settles to it (DC gain 1); after reset to x0 a constant x0 comes
 * out from the first sample on (no start transient). */
static void test_lpf_dc(void)
{
    const double ratios[4] = {0.1, 0.05, 0.01, 0.002};
    int r, n, i;
    for (r = 0; r < 4; ++r) {
        tt_lpf_params p;
        tt_lpf_state s;
        const tt_real x0[3] = {TT_R(1.7), TT_R(-250.0), TT_R(0.003)};
        tt_real out[3];
        double worst = 0, first = 0;
        lpf_set(&p, ratios[r] * 1000, 1000);
        CHECK(tt_lpf_init(&p, &s, 0) == TT_OK);
        for (n = 0; n < 20000; ++n) CHECK(tt_lpf_step(&p, &s, x0, out) == TT_OK);
        for (i = 0; i < 3; ++i) {
            const double e = fabs((double)out[i] / (double)x0[i] - 1);
            if (e > worst) worst = e;
        }
        CHECK(tt_lpf_reset(&p, &s, x0) == TT_OK);
        for (n = 0; n < 50; ++n) {
            CHECK(tt_lpf_step(&p, &s, x0, out) == TT_OK);
            for (i = 0; i < 3; ++i) {
                const double e = fabs((double)out[i] / (double)x0[i] - 1);
                if (e > first) first = e;
            }
        }
        printf("lpf: f_c/f_s = %g: DC gain error %.2g, after reset to x0 %.2g\n", ratios[r], worst, first);
        /* tt_lpf.h: within 1e-4 of 1 down to f_c/f_s = 0.01, 2e-3 at 0.002 (float) */
        CHECK(worst <= (ratios[r] >= 0.05 ? LPF_DC_TOL : ratios[r] >= 0.01 ? 1e-4 : 2e-3));
        CHECK(first <= (ratios[r] >= 0.05 ? LPF_DC_TOL : ratios[r] >= 0.01 ? 1e-4 : 2e-3));
    }
    { /* reset(NULL) is zero, and the held output is the reset value */
        tt_lpf_params p;
        tt_lpf_state s;
        tt_real out[3];
        const tt_real bad[3] = {0, (tt_real)NAN, 0};
        lpf_set(&p, 50, 1000);
        CHECK(tt_lpf_init(&p, &s, 0) == TT_OK);
        for (i = 0; i < 3; ++i) CHECK(s.w1[i] == 0 && s.w2[i] == 0 && s.y[i] == 0);
        CHECK(tt_lpf_step(&p, &s, bad, out) == TT_ERR_INPUT_NONFINITE);
        for (i = 0; i < 3; ++i) CHECK(out[i] == 0);
        CHECK(tt_lpf_reset(&p, &s, bad) == TT_ERR_INPUT_NONFINITE);
    }
}

static void test_lpf_pass_through(void)
{
    const double cut[2] = {0, -10};
    int c, n, i;
    for (c = 0; c < 2; ++c) {
        tt_lpf_params p;
        tt_lpf_state s;
        tt_real in[3], out[3];
        lpf_set(&p, cut[c], 1000);
        CHECK(tt_lpf_init(&p, &s, 0) == TT_OK);
        srand(7);
        for (n = 0; n < 1000; ++n) {
            for (i = 0; i < 3; ++i)
                in[i] = (tt_real)(((double)rand() / RAND_MAX - 0.5) * pow(10.0, n % 13 - 6));
            if (n == 3) in[1] = (tt_real)-0.0;
            if (n == 4) in[2] = TT_REAL_MAX;
            if (n == 5) in[0] = (tt_real)(FLT_MIN / 4); /* subnormal in float */
            CHECK(tt_lpf_step(&p, &s, in, out) == TT_OK);
            CHECK(memcmp(in, out, sizeof in) == 0);
        }
        /* in place */
        in[0] = TT_R(0.1);
        in[1] = TT_R(-0.2);
        in[2] = TT_R(0.3);
        memcpy(out, in, sizeof in);
        CHECK(tt_lpf_step(&p, &s, out, out) == TT_OK);
        CHECK(memcmp(in, out, sizeof in) == 0);
    }
}

/* The state keeps the coefficients with the params they came from: a step with another cutoff
 * (no reset between) filters with that cutoff's coefficients at once. */
static void test_lpf_params_change(void)
{
    tt_lpf_params p, q;
    tt_lpf_state s;
    tt_real in[3] = {TT_R(0.1), TT_R(-0.2), TT_R(0.3)}, out[3], b0, a1, a2;
    int n, i;
    lpf_set(&p, 80, 1000);
    lpf_set(&q, 20, 1000);
    tt_lpf_coefficients(TT_R(3.14159265358979323846) * q.cutoff_hz / q.sample_hz, &b0, &a1, &a2);
    CHECK(tt_lpf_init(&p, &s, in) == TT_OK);
    for (n = 0; n < 40; ++n) {
        const tt_lpf_state before = s;
        in[n % 3] = (tt_real)(0.01 * n);
        CHECK(tt_lpf_step(n < 20 ? &p : &q, &s, in, out) == TT_OK);
        for (i = 0; n >= 20 && i < 3; ++i) {
            const tt_real w0 = in[i] - a1 * before.w1[i] - a2 * before.w2[i];
            CHECK(out[i] == b0 * (w0 + TT_R(2.0) * before.w1[i] + before.w2[i]));
        }
    }
    q.cutoff_hz = 0; /* to pass-through at once */
    CHECK(tt_lpf_step(&q, &s, in, out) == TT_OK && memcmp(out, in, sizeof in) == 0);
}

static void test_lpf_errors(void)
{
    tt_lpf_params p;
    tt_lpf_state s, s0;
    tt_real in[3] = {TT_R(1.0), TT_R(2.0), TT_R(3.0)}, out[3], last[3];
    int k, i;
    lpf_set(&p, 50, 1000);
    CHECK(tt_lpf_init(&p, &s, 0) == TT_OK);
    for (k = 0; k < 10; ++k) CHECK(tt_lpf_step(&p, &s, in, out) == TT_OK);
    memcpy(last, out, sizeof out);
    for (k = 0; k < 4; ++k) {
        tt_real bad[3];
        memcpy(bad, in, sizeof in);
        bad[k % 3] = k == 3 ? (tt_real)-INFINITY : (tt_real)NAN;
        s0 = s;
        out[0] = out[1] = out[2] = 99;
        CHECK(tt_lpf_step(&p, &s, bad, out) == TT_ERR_INPUT_NONFINITE);
        CHECK(memcmp(&s, &s0, sizeof s) == 0);
        CHECK(memcmp(out, last, sizeof out) == 0);
    }
    /* params made invalid after init */
    s0 = s;
    p.sample_hz = 0;
    CHECK(tt_lpf_step(&p, &s, in, out) == TT_ERR_PARAM);
    CHECK(memcmp(&s, &s0, sizeof s) == 0);
    CHECK(memcmp(out, last, sizeof out) == 0);
    p.sample_hz = 1000;
    /* overflow: finite input, non-finite filter state */
    for (i = 0; i < 3; ++i) in[i] = TT_REAL_MAX;
    CHECK(tt_lpf_reset(&p, &s, 0) == TT_OK);
    CHECK(tt_lpf_step(&p, &s, in, out) == TT_OK);
    memcpy(last, out, sizeof out);
    s0 = s;
    CHECK(tt_lpf_step(&p, &s, in, out) == TT_ERR_OUTPUT_NONFINITE);
    CHECK(memcmp(&s, &s0, sizeof s) == 0);
    CHECK(memcmp(out, last, sizeof out) == 0);
    CHECK(tt_lpf_step(0, &s, in, out) == TT_ERR_NULL);
    CHECK(tt_lpf_step(&p, &s, 0, out) == TT_ERR_NULL);
}

/* -------------------------------------------------------------------------- attitude estimator */

static void mh_set(tt_mahony_params *p, double kP, double kI, double wh)
{
    int i;
    p->k_P = (tt_real)kP;
    p->k_I = (tt_real)kI;
    p->w_heading = (tt_real)wh;
    p->g = (tt_real)GRAV;
    p->accel_band = TT_R(0.1);
    for (i = 0; i < 3; ++i) p->b0[i] = 0;
}

static void test_mahony_check(void)
{
    tt_mahony_params p;
    tt_mahony_state s;
    const char *f;
    mh_set(&p, 1, 0.1, 1);
    CHECK(tt_mahony_check(&p, 0) == TT_OK);
    CHECK(tt_mahony_check(0, 0) == TT_ERR_NULL);
#define REJECT(stmt, name)                                                                \
    do {                                                                              \
        mh_set(&p, 1, 0.1, 1);                                                        \
        stmt;                                                                         \
        f = 0;                                                                        \
        CHECK(tt_mahony_check(&p, &f) == TT_ERR_PARAM && f && strcmp(f, name) == 0);  \
        CHECK(tt_mahony_init(&p, &s, 0) == TT_ERR_PARAM);                             \
    } while (0)
    REJECT(p.k_P = -1, "k_P");
    REJECT(p.k_P = (tt_real)NAN, "k_P");
    REJECT(p.k_P = (tt_real)INFINITY, "k_P");
    REJECT(p.k_P = 0, "k_P"); /* with k_I > 0: undamped */
    REJECT(p.k_I = TT_R(-0.1), "k_I");
    REJECT(p.k_I = (tt_real)NAN, "k_I");
    REJECT(p.w_heading = -1, "w_heading");
    REJECT(p.w_heading = (tt_real)INFINITY, "w_heading");
    REJECT(p.g = 0, "g");
    REJECT(p.g = (tt_real)-GRAV, "g");
    REJECT(p.accel_band = TT_R(-0.1), "accel_band");
    REJECT(p.accel_band = (tt_real)NAN, "accel_band");
    REJECT(p.b0[2] = (tt_real)NAN, "b0");
#undef REJECT
    mh_set(&p, 0, 0, 0); /* pure gyro integration is a valid setting */
    CHECK(tt_mahony_check(&p, 0) == TT_OK);
}

static void test_mahony_init(void)
{
    tt_mahony_params p;
    tt_mahony_state s;
    const double Z0[3] = {0.3, -0.2, 2.5}, w0[3] = {0, 0, 0};
    const tt_real Zr[3] = {(tt_real)Z0[0], (tt_real)Z0[1], (tt_real)Z0[2]};
    double qt[4];
    tt_real gyro[3], accel[3], psi;
    tt_meas out;
    truth t;
    int i, n;
    mh_set(&p, 1, 0.1, 1);
    p.b0[0] = TT_R(0.01);
    p.b0[1] = TT_R(-0.02);
    p.b0[2] = TT_R(0.03);
    CHECK(tt_mahony_init(&p, &s, Zr) == TT_OK);
    q_from_euler(Z0, qt);
    for (i = 0; i < 4; ++i) CHECK_CLOSE(s.q[i], qt[i], EST_ANG_TOL + 1e-15);
    for (i = 0; i < 3; ++i) {
        CHECK_CLOSE(s.last.Z[i], Z0[i], 4 * EST_ANG_TOL + 1e-15);
        CHECK(s.last.Omega[i] == 0);
        CHECK(s.b_hat[i] == p.b0[i]);
    }
    /* static and exact, with the initial bias as the true bias: nothing moves */
    memcpy(t.q, qt, sizeof qt);
    for (n = 0; n < 1000; ++n) {
        const double b[3] = {0.01, -0.02, 0.03};
        sensors(&t, w0, b, 1, gyro, accel, &psi);
        CHECK(tt_mahony_step(&p, &s, gyro, accel, &psi, TT_R(0.005), &out) == TT_OK);
    }
    for (i = 0; i < 3; ++i) {
        CHECK_CLOSE(out.Z[i], Z0[i], 20 * EST_ANG_TOL + 1e-14);
        CHECK_CLOSE(out.Omega[i], 0, 20 * EST_RATE_TOL + 1e-14);
    }
    /* reset returns to the initial state, bias included; NULL is level and north */
    CHECK(tt_mahony_reset(&p, &s, Zr) == TT_OK);
    for (i = 0; i < 3; ++i) CHECK(s.b_hat[i] == p.b0[i]);
    CHECK(tt_mahony_reset(&p, &s, 0) == TT_OK);
    CHECK(s.q[0] == 1 && s.q[1] == 0 && s.q[2] == 0 && s.q[3] == 0);
    { /* at gimbal lock the output stays finite, theta = pi/2 (the laws reject the attitude) */
        const tt_real Zg[3] = {0, (tt_real)(PI / 2), 0};
        const tt_real up[3] = {(tt_real)GRAV, 0, 0}, none[3] = {0, 0, 0}, hdg = 0;
        CHECK(tt_mahony_reset(&p, &s, Zg) == TT_OK);
        CHECK(tt_mahony_step(&p, &s, none, up, &hdg, TT_R(0.005), &out) == TT_OK);
        CHECK(tt_all_finite(out.Z, 3) && tt_all_finite(out.Omega, 3));
        CHECK_CLOSE(out.Z[1], PI / 2, 1e-3);
    }
    {
        tt_mahony_state s0 = s;
        const tt_real bad[3] = {0, (tt_real)NAN, 0};
        CHECK(tt_mahony_reset(&p, &s, bad) == TT_ERR_INPUT_NONFINITE);
        CHECK(memcmp(&s, &s0, sizeof s) == 0);
    }
}

/* Run the estimator from the attitude estimate qe0 against a static truth qt (true rate 0,
 * exact sensors), recording the error angle every sample. */
static void static_run(const tt_mahony_params *p, const double qt[4], const double qe0[4], double dt,
                       int n_steps, double *err)
{
    tt_mahony_state s;
    tt_real Z0[3], gyro[3], accel[3], psi;
    double Ze[3];
    const double w0[3] = {0, 0, 0};
    tt_meas out;
    truth t;
    int n, i;
    euler_of(qe0, Ze);
    for (i = 0; i < 3; ++i) Z0[i] = (tt_real)Ze[i];
    CHECK(tt_mahony_init(p, &s, Z0) == TT_OK);
    memcpy(t.q, qt, 4 * sizeof(double));
    err[0] = q_err(qt, s.q);
    for (n = 1; n <= n_steps; ++n) {
        sensors(&t, w0, w0, 1, gyro, accel, &psi);
        CHECK(tt_mahony_step(p, &s, gyro, accel, &psi, (tt_real)dt, &out) == TT_OK);
        err[n] = q_err(qt, s.q);
    }
}

static double first_below(const double *err, int n_steps, double level, double dt)
{
    int n;
    for (n = 0; n <= n_steps; ++n)
        if (err[n] <= level) return n * dt;
    return -1;
}

/* A 10 deg attitude error, static vehicle, exact accel and heading.
 * (a) tilt error only, k_I = 0: exactly tan(eps/2) = tan(eps0/2) e^(-k_P t) in continuous time,
 *     so eps falls to eps0/e at t = ln(tan(5 deg)/tan(5 deg/e))/k_P = 1.0022/k_P. The one-step
 *     Euler discretisation shifts the rate by k_P dt/2 = 0.25 %, and the sample grid quantises the
 *     crossing to dt = 0.5 % of 1/k_P: checked within 1 %, and the trajectory within 1 % of eps0.
 * (b) error about a general axis, k_P = 1, k_I = 0.1, w_heading = 1: each component follows
 *     eps_dd + k_P eps_d + k_I eps = 0, eps(0) = eps0, eps_d(0) = -k_P eps0, i.e.
 *     eps/eps0 = (s1 e^(s1 t) - s2 e^(s2 t))/(s1 - s2), poles s1 = -0.113, s2 = -0.887 1/s:
 *     eps0/e at 0.937 s, then an undershoot of 7 % of eps0 that returns with e^(s1 t).
 *     Departures: sin(eps) for eps (0.5 % at 10 deg), the heading term's cos(theta_hat) (1.5 % at
 *     a 10 deg pitch error), the Euler step (0.25 %), the sample grid (0.5 %): the 1/e time
 *     within 5 %, the trajectory within 3 % of eps0. */
static void test_mahony_decay(void)
{
    enum { N = 1600 };
    const double dt = 0.005, e0 = 10 * DEG, kP = 1;
    double err[N + 1];
    tt_mahony_params p;
    double qt[4], qe[4], d[4], Zt[3] = {0, 0, 0.4};
    int n;

    /* (a) roll error about body x of a level vehicle: the heading term stays 0 */
    {
        const double v[3] = {e0, 0, 0};
        double t1e, pred = log(tan(e0 / 2) / tan(e0 / (2 * exp(1.0)))) / kP, worst = 0;
        mh_set(&p, kP, 0, 1);
        q_from_euler(Zt, qt);
        qexp(v, d);
        qmul(qt, d, qe);
        static_run(&p, qt, qe, dt, N, err);
        t1e = first_below(err, N, e0 / exp(1.0), dt);
        CHECK(fabs(t1e - pred) <= 0.01 * pred);
        for (n = 0; n <= N; n += 20) {
            const double ref = 2 * atan(tan(e0 / 2) * exp(-kP * n * dt));
            if (fabs(err[n] - ref) > worst) worst = fabs(err[n] - ref);
        }
        CHECK(worst <= 0.01 * e0);
        printf("mahony: 10 deg tilt error, k_P = 1, k_I = 0: 1/e time %.4f s (predicted %.4f s), "
               "worst departure from tan(e/2) = tan(e0/2) exp(-k_P t): %.2g of e0\n", t1e, pred, worst / e0);
    }
    /* (b) general axis, with bias estimation */
    {
        const double kI = 0.1, u[3] = {1, -2, 1.5}, nu = sqrt(1 + 4 + 2.25);
        const double v[3] = {e0 * u[0] / nu, e0 * u[1] / nu, e0 * u[2] / nu};
        const double disc = sqrt(kP * kP - 4 * kI), s1 = (-kP + disc) / 2, s2 = (-kP - disc) / 2;
        double t1e, pred, lo = 0, hi = 5, worst = 0;
        int it;
        for (it = 0; it < 100; ++it) { /* bisect the linear solution for its 1/e time */
            const double m = (lo + hi) / 2;
            if ((s1 * exp(s1 * m) - s2 * exp(s2 * m)) / (s1 - s2) > exp(-1.0)) lo = m; else hi = m;
        }
        pred = lo;
        mh_set(&p, kP, kI, 1);
        q_from_euler(Zt, qt);
        qexp(v, d);
        qmul(qt, d, qe);
        static_run(&p, qt, qe, dt, N, err);
        t1e = first_below(err, N, e0 / exp(1.0), dt);
        CHECK(fabs(t1e - pred) <= 0.05 * pred);
        for (n = 0; n <= N; n += 20) {
            const double t = n * dt, ref = e0 * fabs(s1 * exp(s1 * t) - s2 * exp(s2 * t)) / (s1 - s2);
            if (fabs(err[n] - ref) > worst) worst = fabs(err[n] - ref);
        }
        CHECK(worst <= 0.03 * e0);
        printf("mahony: 10 deg error about a general axis, k_P = 1, k_I = 0.1: 1/e time %.4f s "
               "(predicted %.4f s), worst departure from the linear solution %.2g of e0\n", t1e, pred, worst / e0);
    }
}

/* A constant gyro bias of 1 deg/s on each axis, level static vehicle, b_hat(0) = 0, k_P = 1,
 * k_I = 0.1, w_heading = 1. Per axis the bias error e_b = b_hat - b obeys
 * e_b_dd + k_P e_b_d + k_I e_b = 0, e_b(0) = -b, e_b_d(0) = 0:
 *   e_b/b = -(s2 e^(s1 t) - s1 e^(s2 t))/(s2 - s1),  s1 = -0.1127, s2 = -0.8873 1/s
 * (overdamped, zeta = k_P/(2 sqrt(k_I)) = 1.58). Within 5 % once 1.1455 e^(s1 t) < 0.05:
 * t5 = 27.8 s. Checked: every axis within 5 % by 1.1 t5 and still outside at 0.8 t5 (9 %
 * predicted), and e_b/b within 0.01 of the linear solution over the run. */
static void test_mahony_bias(void)
{
    const double dt = 0.005, kP = 1, kI = 0.1, b = 1 * DEG;
    const double disc = sqrt(kP * kP - 4 * kI), s1 = (-kP + disc) / 2, s2 = (-kP - disc) / 2;
    const double t5 = log(s2 / (s2 - s1) / 0.05) / -s1;
    const int n_end = (int)(1.1 * t5 / dt), n_early = (int)(0.8 * t5 / dt);
    const double w0[3] = {0, 0, 0}, bias[3] = {b, b, b}, Zt[3] = {0, 0, 0.4};
    tt_mahony_params p;
    tt_mahony_state s;
    tt_real gyro[3], accel[3], psi, Z0[3];
    tt_meas out;
    truth t;
    double worst = 0, early_min = 1, end_max = 0;
    int n, i;
    mh_set(&p, kP, kI, 1);
    for (i = 0; i < 3; ++i) Z0[i] = (tt_real)Zt[i];
    CHECK(tt_mahony_init(&p, &s, Z0) == TT_OK);
    q_from_euler(Zt, t.q);
    for (n = 1; n <= n_end; ++n) {
        const double tt = n * dt;
        const double ref = -(s2 * exp(s1 * tt) - s1 * exp(s2 * tt)) / (s2 - s1);
        sensors(&t, w0, bias, 1, gyro, accel, &psi);
        CHECK(tt_mahony_step(&p, &s, gyro, accel, &psi, (tt_real)dt, &out) == TT_OK);
        for (i = 0; i < 3; ++i) {
            const double eb = ((double)s.b_hat[i] - b) / b;
            if (fabs(eb - ref) > worst) worst = fabs(eb - ref);
            if (n == n_early && fabs(eb) < early_min) early_min = fabs(eb);
            if (n == n_end && fabs(eb) > end_max) end_max = fabs(eb);
        }
    }
    CHECK(early_min > 0.05);
    CHECK(end_max <= 0.05);
    CHECK(worst <= 0.01);
    for (i = 0; i < 3; ++i) CHECK_CLOSE(out.Omega[i], 0, 0.05 * b); /* gyro - b_hat */
    printf("mahony: 1 deg/s bias, k_P = 1, k_I = 0.1: t5 predicted %.2f s; bias error %.3f at 0.8 t5, "
           "%.4f at 1.1 t5; worst departure from the linear solution %.2g\n", t5, early_min, end_max, worst);
}

/* True rate constant about one body axis, exact sensors, exact initial estimate: the estimate
 * tracks the truth (attitude) and Omega the true rate, within EST_TRACK_TOL (derived above). */
static void test_mahony_rotating(void)
{
    const double dt = 0.005;
    const double rates[2][3] = {{1.0, 0, 0}, {0, 0, 0.5}};      /* full rolls; yaw spin */
    const double Zs[2][3] = {{0, 0, 0.7}, {15 * DEG, 10 * DEG, 0}};
    int c, n, i;
    for (c = 0; c < 2; ++c) {
        const double zero[3] = {0, 0, 0};
        tt_mahony_params p;
        tt_mahony_state s;
        tt_real gyro[3], accel[3], psi, Z0[3];
        tt_meas out;
        truth t;
        double worst_q = 0, worst_Z = 0, worst_w = 0, Zt[3];
        mh_set(&p, 1, 0.1, 1);
        for (i = 0; i < 3; ++i) Z0[i] = (tt_real)Zs[c][i];
        CHECK(tt_mahony_init(&p, &s, Z0) == TT_OK);
        q_from_euler(Zs[c], t.q);
        for (n = 1; n <= 4000; ++n) { /* 20 s: 3.2 rolls, or 1.6 turns of yaw */
            /* accel and heading at the sample's start (where the estimate is), the gyro the
             * rate over the sample; the estimate after the step is that of the sample's end */
            sensors(&t, rates[c], zero, 1, gyro, accel, &psi);
            truth_step(&t, rates[c], dt);
            euler_of(t.q, Zt);
            CHECK(tt_mahony_step(&p, &s, gyro, accel, &psi, (tt_real)dt, &out) == TT_OK);
            if (q_err(t.q, s.q) > worst_q) worst_q = q_err(t.q, s.q);
            for (i = 0; i < 3; ++i) {
                const double dz = fabs(wrap((double)out.Z[i] - Zt[i]));
                if (dz > worst_Z) worst_Z = dz;
                if (fabs((double)out.Omega[i] - rates[c][i]) > worst_w)
                    worst_w = fabs((double)out.Omega[i] - rates[c][i]);
            }
        }
        CHECK(worst_q <= EST_TRACK_TOL);
        CHECK(worst_Z <= 2 * EST_TRACK_TOL);
        CHECK(worst_w <= EST_TRACK_TOL);
        printf("mahony: constant rate %s: worst attitude error %.2g rad, Euler %.2g rad, rate %.2g rad/s\n",
               c == 0 ? "1 rad/s about x (rolls)" : "0.5 rad/s about z (tilted spin)", worst_q, worst_Z, worst_w);
    }
}

/* The accelerometer trust window: outside the band no gravity correction, inside it corrects. */
static void test_mahony_trust_window(void)
{
    const double dt = 0.005, w0[3] = {0, 0, 0}, Zt[3] = {0, 0, 0}, Ze[3] = {10 * DEG, 0, 0};
    tt_mahony_params p;
    tt_mahony_state s;
    tt_real gyro[3], accel[3], psi, Z0[3];
    tt_meas out;
    truth t;
    double qs[4];
    int n, i;
    mh_set(&p, 1, 0.1, 1);
    for (i = 0; i < 3; ++i) Z0[i] = (tt_real)Ze[i];
    q_from_euler(Zt, t.q);
    /* 1.5 g (a manoeuvre) with band 0.1: roll error untouched, bias untouched */
    CHECK(tt_mahony_init(&p, &s, Z0) == TT_OK);
    for (i = 0; i < 4; ++i) qs[i] = (double)s.q[i];
    for (n = 0; n < 400; ++n) {
        sensors(&t, w0, w0, 1.5, gyro, accel, &psi);
        CHECK(tt_mahony_step(&p, &s, gyro, accel, 0, (tt_real)dt, &out) == TT_OK);
    }
    CHECK(q_err(qs, s.q) <= 1e-5);
    for (i = 0; i < 3; ++i) CHECK(s.b_hat[i] == 0);
    /* zero specific force (free fall), band wide enough to contain it: skipped, no NaN */
    p.accel_band = 2;
    for (i = 0; i < 3; ++i) accel[i] = 0;
    CHECK(tt_mahony_step(&p, &s, gyro, accel, 0, (tt_real)dt, &out) == TT_OK);
    CHECK(q_err(qs, s.q) <= 1e-5);
    /* 1.05 g: inside the band, the roll error decays (to below 10 % after 3 s) */
    p.accel_band = TT_R(0.1);
    for (n = 0; n < 600; ++n) {
        sensors(&t, w0, w0, 1.05, gyro, accel, &psi);
        CHECK(tt_mahony_step(&p, &s, gyro, accel, 0, (tt_real)dt, &out) == TT_OK);
    }
    CHECK(q_err(t.q, s.q) < 1 * DEG);
    /* without a heading the yaw error stays; the heading wraps freely (psi + 2 pi is psi) */
    {
        const double Zy[3] = {0, 0, 20 * DEG};
        double qe[4];
        tt_mahony_state s2;
        tt_meas out2;
        for (i = 0; i < 3; ++i) Z0[i] = (tt_real)Zy[i];
        CHECK(tt_mahony_init(&p, &s, Z0) == TT_OK);
        s2 = s;
        q_from_euler(Zy, qe);
        for (n = 0; n < 400; ++n) {
            tt_real psi2;
            sensors(&t, w0, w0, 1, gyro, accel, &psi);
            psi2 = psi + (tt_real)(2 * PI);
            CHECK(tt_mahony_step(&p, &s, gyro, accel, 0, (tt_real)dt, &out) == TT_OK);
            CHECK(tt_mahony_step(&p, &s2, gyro, accel, &psi2, (tt_real)dt, &out2) == TT_OK);
        }
        CHECK(q_err(qe, s.q) <= 1e-5);                  /* no heading: yaw held */
        CHECK(q_err(t.q, s2.q) < 0.3 * 20 * DEG);       /* heading psi + 2 pi: corrected */
    }
}

static void test_mahony_errors(void)
{
    const double dt = 0.005, w[3] = {0.1, -0.2, 0.3}, Zt[3] = {0.1, 0.2, 0.3};
    const double zero[3] = {0, 0, 0};
    tt_mahony_params p;
    tt_mahony_state s, s0;
    tt_real gyro[3], accel[3], psi, Z0[3];
    tt_meas out, last;
    truth t;
    int n, k, i;
    mh_set(&p, 1, 0.1, 1);
    for (i = 0; i < 3; ++i) Z0[i] = (tt_real)Zt[i];
    CHECK(tt_mahony_init(&p, &s, Z0) == TT_OK);
    q_from_euler(Zt, t.q);
    for (n = 0; n < 50; ++n) {
        sensors(&t, w, zero, 1, gyro, accel, &psi);
        truth_step(&t, w, dt);
        CHECK(tt_mahony_step(&p, &s, gyro, accel, &psi, (tt_real)dt, &out) == TT_OK);
    }
    last = out;
    CHECK(memcmp(&last, &s.last, sizeof last) == 0);
    for (k = 0; k < 10; ++k) {
        tt_real g[3], a[3], ps = psi, h = (tt_real)dt;
        tt_status want = TT_ERR_INPUT_NONFINITE, st;
        memcpy(g, gyro, sizeof g);
        memcpy(a, accel, sizeof a);
        switch (k) {
        case 0: g[0] = (tt_real)NAN; break;
        case 1: g[2] = (tt_real)INFINITY; break;
        case 2: a[1] = (tt_real)NAN; break;
        case 3: a[2] = (tt_real)-INFINITY; break;
        case 4: ps = (tt_real)NAN; break;
        case 5: ps = (tt_real)INFINITY; break;
        case 6: h = 0; want = TT_ERR_DT; break;
        case 7: h = -h; want = TT_ERR_DT; break;
        case 8: h = (tt_real)NAN; want = TT_ERR_DT; break;
        default: h = (tt_real)INFINITY; want = TT_ERR_DT; break;
        }
        s0 = s;
        memset(&out, 0x55, sizeof out);
        st = tt_mahony_step(&p, &s, g, a, &ps, h, &out);
        CHECK(st == want);
        CHECK(memcmp(&s, &s0, sizeof s) == 0);
        CHECK(memcmp(&out, &last, sizeof out) == 0);
    }
    /* params made invalid after init */
    s0 = s;
    p.k_I = -1;
    CHECK(tt_mahony_step(&p, &s, gyro, accel, &psi, (tt_real)dt, &out) == TT_ERR_PARAM);
    CHECK(memcmp(&s, &s0, sizeof s) == 0);
    CHECK(memcmp(&out, &last, sizeof out) == 0);
    p.k_I = TT_R(0.1);
    /* overflow: a finite gyro so large the quaternion step overflows */
    for (i = 0; i < 3; ++i) gyro[i] = TT_REAL_MAX;
    CHECK(tt_mahony_step(&p, &s, gyro, accel, &psi, (tt_real)dt, &out) == TT_ERR_OUTPUT_NONFINITE);
    CHECK(memcmp(&s, &s0, sizeof s) == 0);
    CHECK(memcmp(&out, &last, sizeof out) == 0);
    CHECK(tt_mahony_step(&p, &s, 0, accel, &psi, (tt_real)dt, &out) == TT_ERR_NULL);
    CHECK(tt_mahony_step(&p, &s, gyro, 0, &psi, (tt_real)dt, &out) == TT_ERR_NULL);
    CHECK(tt_mahony_step(&p, &s, gyro, accel, &psi, (tt_real)dt, 0) == TT_ERR_NULL);
}

/* The equations of tt_mahony.h in double, written out again: the reference the library (double
 * or float) is held to sample by sample. */
typedef struct {
    double q[4], b[3];
} ref_est;

static void ref_step(const tt_mahony_params *p, ref_est *r, const double gyro[3], const double a[3],
                     const double *psi, double dt, double Z[3], double Om[3])
{
    const double kP = (double)p->k_P, kI = (double)p->k_I, wh = (double)p->w_heading;
    const double g = (double)p->g, band = (double)p->accel_band;
    const double e3[3] = {0, 0, 1}, ex[3] = {1, 0, 0};
    double down[3], bx[3], mes[3] = {0, 0, 0}, na, dq[4], qn[4], n;
    int i;
    rot_t(r->q, e3, down);
    rot(r->q, ex, bx);
    na = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    if (na > 0 && fabs(na - g) <= band * g) {
        const double v[3] = {-a[0] / na, -a[1] / na, -a[2] / na};
        mes[0] = v[1] * down[2] - v[2] * down[1];
        mes[1] = v[2] * down[0] - v[0] * down[2];
        mes[2] = v[0] * down[1] - v[1] * down[0];
    }
    if (psi && wh > 0) {
        const double e = wh * (bx[0] * sin(*psi) - bx[1] * cos(*psi));
        for (i = 0; i < 3; ++i) mes[i] += e * down[i];
    }
    dq[0] = 0;
    for (i = 0; i < 3; ++i) {
        r->b[i] -= kI * dt * mes[i];
        Om[i] = gyro[i] - r->b[i];
        dq[i + 1] = 0.5 * dt * (Om[i] + kP * mes[i]);
    }
    qmul(r->q, dq, qn);
    for (i = 0; i < 4; ++i) qn[i] += r->q[i];
    n = sqrt(qn[0] * qn[0] + qn[1] * qn[1] + qn[2] * qn[2] + qn[3] * qn[3]);
    for (i = 0; i < 4; ++i) r->q[i] = qn[i] / n;
    euler_of(r->q, Z);
}

/* Everything at once for 30 s: a varying rate, a bias, a 10 deg initial error, the accel
 * leaving the trust window for a while, the heading every 4th sample. The library against
 * ref_step: 1e-12 in double (the same equations), EST_ANG_TOL / EST_RATE_TOL in float. */
static void test_float_vs_double(void)
{
    const double dt = 0.004, bias[3] = {0.02, -0.015, 0.01}, Zt[3] = {0.2, -0.1, 1.0};
    tt_mahony_params p;
    tt_mahony_state s;
    tt_real gyro[3], accel[3], psi, Z0[3];
    tt_meas out;
    truth t;
    ref_est r;
    double worst_q = 0, worst_Z = 0, worst_w = 0, worst_b = 0, max_th = 0, qe[4], d[4];
    const double v[3] = {0, 10 * DEG, 0};
    int n, i;
    mh_set(&p, 1.5, 0.2, 0.8);
    for (i = 0; i < 3; ++i) p.b0[i] = TT_R(0.005);
    q_from_euler(Zt, t.q);
    qexp(v, d);
    qmul(t.q, d, qe);
    {
        double Ze[3];
        euler_of(qe, Ze);
        for (i = 0; i < 3; ++i) Z0[i] = (tt_real)Ze[i];
    }
    CHECK(tt_mahony_init(&p, &s, Z0) == TT_OK);
    for (i = 0; i < 4; ++i) r.q[i] = (double)s.q[i]; /* the same start, as rounded into tt_real */
    for (i = 0; i < 3; ++i) r.b[i] = (double)p.b0[i];
    for (n = 0; n < 7500; ++n) {
        const double tt = n * dt;
        const double w[3] = {0.6 * sin(0.7 * tt), 0.4 * cos(0.3 * tt), 0.3 + 0.2 * sin(0.2 * tt)};
        const double scale = (tt > 10 && tt < 12) ? 1.3 : 1.0;
        double gd[3], ad[3], pd, Zr[3], Or[3];
        const int hdg = n % 4 == 0;
        sensors(&t, w, bias, scale, gyro, accel, &psi);
        for (i = 0; i < 3; ++i) {
            gd[i] = (double)gyro[i];
            ad[i] = (double)accel[i];
        }
        pd = (double)psi;
        truth_step(&t, w, dt);
        CHECK(tt_mahony_step(&p, &s, gyro, accel, hdg ? &psi : 0, (tt_real)dt, &out) == TT_OK);
        ref_step(&p, &r, gd, ad, hdg ? &pd : 0, (double)(tt_real)dt, Zr, Or);
        if (q_err(r.q, s.q) > worst_q) worst_q = q_err(r.q, s.q);
        if (fabs(Zr[1]) > max_th) max_th = fabs(Zr[1]);
        for (i = 0; i < 3; ++i) {
            /* in units of the attitude error, i.e. times cos(theta)/2 (EST_ANG_TOL's comment) */
            const double dz = fabs(wrap((double)out.Z[i] - Zr[i])) * cos(Zr[1]) / 2;
            if (dz > worst_Z) worst_Z = dz;
            if (fabs((double)out.Omega[i] - Or[i]) > worst_w) worst_w = fabs((double)out.Omega[i] - Or[i]);
            if (fabs((double)s.b_hat[i] - r.b[i]) > worst_b) worst_b = fabs((double)s.b_hat[i] - r.b[i]);
        }
    }
    CHECK(max_th > 75 * DEG); /* the run comes near gimbal lock */
    CHECK(worst_q <= EST_ANG_TOL);
    CHECK(worst_Z <= EST_ANG_TOL);
    CHECK(worst_w <= EST_RATE_TOL);
    CHECK(worst_b <= EST_RATE_TOL);
    CHECK(q_err(t.q, s.q) < 0.5 * DEG); /* and the estimate converged on the truth */
    for (i = 0; i < 3; ++i) CHECK_CLOSE(s.b_hat[i], bias[i], 0.1 * fabs(bias[i]));
    printf("mahony (%s) vs the same equations in double, 30 s, pitch up to %.0f deg: worst attitude "
           "%.2g rad, Z cos(theta)/2 %.2g rad, Omega %.2g rad/s, b_hat %.2g rad/s\n",
           sizeof(tt_real) == 4 ? "float" : "double", max_th / DEG, worst_q, worst_Z, worst_w, worst_b);
}

int main(void)
{
    test_lpf_check();
    test_lpf_frequency_response();
    test_lpf_dc();
    test_lpf_pass_through();
    test_lpf_params_change();
    test_lpf_errors();
    test_mahony_check();
    test_mahony_init();
    test_mahony_decay();
    test_mahony_bias();
    test_mahony_rotating();
    test_mahony_trust_window();
    test_mahony_errors();
    test_float_vs_double();
    TEST_MAIN_END();
}

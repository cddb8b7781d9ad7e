/* test_eskf.c - properties of the error-state Kalman filter with delayed horizon (tt_eskf.h), on a
 * simulated vehicle whose truth follows the filter's own discrete kinematics (so the model is exact
 * and only the noises and the estimation remain), its GNSS position and barometer off by
 * Gauss-Markov biases where a test asks for them. Runs in both precisions; the truth is double. */
#include <stddef.h>
#include <stdint.h>

#include "tt_test.h"
#include "tiltri/flight/tt_eskf.h"

#define DT 0.005 /* 200 Hz IMU */
#define G0 9.80665
#define HIST 256 /* truth history, >= the largest delay */

typedef struct {
    uint64_t rng;
    double q[4], v[3], p[3], bg[3], ba[3]; /* truth now (index k) */
    double hq[HIST][4], hv[HIST][3], hp[HIST][3];
    int k;           /* IMU samples so far */
    int moving;      /* 0: at rest level */
    double gstd, astd; /* per-sample IMU noise std */
    /* the sensor biases (sim_biases): GNSS position wander w (NED) and baro bias c, Gauss-Markov of
     * std sw (per axis) / sc and time tw / tc; none (no draw) while a std is 0 */
    double w[3], c, sw[3], tw, sc, tc, hw[HIST][3], hc[HIST];
} sim;

static double urand(sim *s)
{
    s->rng ^= s->rng << 13;
    s->rng ^= s->rng >> 7;
    s->rng ^= s->rng << 17;
    return ((double)(s->rng >> 11) + 0.5) / 9007199254740992.0;
}

static double nrand(sim *s)
{
    const double u = urand(s), w = urand(s);
    return sqrt(-2 * log(u)) * cos(6.283185307179586 * w);
}

static void dq_mul(const double a[4], const double b[4], double c[4])
{
    c[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    c[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    c[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    c[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

static void dq_rot(const double q[4], double R[3][3])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    R[0][0] = 1 - 2 * (y * y + z * z); R[0][1] = 2 * (x * y - w * z); R[0][2] = 2 * (x * z + w * y);
    R[1][0] = 2 * (x * y + w * z); R[1][1] = 1 - 2 * (x * x + z * z); R[1][2] = 2 * (y * z - w * x);
    R[2][0] = 2 * (x * z - w * y); R[2][1] = 2 * (y * z + w * x); R[2][2] = 1 - 2 * (x * x + y * y);
}

static void euler_q(double ph, double th, double ps, double q[4])
{
    const double cr = cos(ph / 2), sr = sin(ph / 2), cp = cos(th / 2), sp = sin(th / 2), cy = cos(ps / 2),
                 sy = sin(ps / 2);
    q[0] = cr * cp * cy + sr * sp * sy;
    q[1] = sr * cp * cy - cr * sp * sy;
    q[2] = cr * sp * cy + sr * cp * sy;
    q[3] = cr * cp * sy - sr * sp * cy;
}

static double q_yaw(const double q[4])
{
    return atan2(2 * (q[1] * q[2] + q[0] * q[3]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
}

static void record(sim *s)
{
    const int h = s->k % HIST;
    memcpy(s->hq[h], s->q, sizeof s->q);
    memcpy(s->hv[h], s->v, sizeof s->v);
    memcpy(s->hp[h], s->p, sizeof s->p);
    memcpy(s->hw[h], s->w, sizeof s->w);
    s->hc[h] = s->c;
}

/* x <- exp(-DT / tau) x + sd sqrt(1 - exp(-2 DT / tau)) n: the Gauss-Markov step at the IMU rate */
static double gm_step(sim *s, double x, double sd, double tau)
{
    const double f = exp(-DT / tau);
    return sd > 0 ? f * x + sd * sqrt(1 - f * f) * nrand(s) : x;
}

/* Gauss-Markov GNSS wander (std sh, sh, sv; time tw) and baro bias (std sc; time tc), stationary: drawn
 * from their distribution at the current sample (call after sim_init). */
static void sim_biases(sim *s, double sh, double sv, double tw, double sc, double tc)
{
    int i;
    s->sw[0] = s->sw[1] = sh;
    s->sw[2] = sv;
    s->tw = tw;
    s->sc = sc;
    s->tc = tc;
    for (i = 0; i < 3; ++i) s->w[i] = s->sw[i] * nrand(s);
    s->c = sc * nrand(s);
    record(s);
}

/* the smooth path: Euler angles Z(t) with rates, world acceleration; body rate w = E(Z) Z_dot */
static void path(double t, double w[3], double a[3])
{
    const double ph = 0.3 * sin(0.7 * t), th = 0.25 * sin(0.5 * t + 1);
    const double dph = 0.21 * cos(0.7 * t), dth = 0.125 * cos(0.5 * t + 1), dps = 0.1 + 0.1 * cos(0.2 * t);
    w[0] = dph - sin(th) * dps;
    w[1] = cos(ph) * dth + cos(th) * sin(ph) * dps;
    w[2] = -sin(ph) * dth + cos(th) * cos(ph) * dps;
    a[0] = -0.8 * sin(0.1 * t);
    a[1] = 0.8 * cos(0.1 * t);
    a[2] = 0.15 * cos(0.3 * t);
}

static void sim_init(sim *s, uint64_t seed, int moving, double noise)
{
    memset(s, 0, sizeof *s);
    s->rng = seed * 2654435761u + 88172645463325252ull;
    s->moving = moving;
    if (moving) {
        euler_q(0, 0.25 * sin(1.0), 0, s->q);
        s->v[0] = 8;
    } else {
        s->q[0] = 1;
    }
    s->gstd = noise * 3e-3 / sqrt(DT);
    s->astd = noise * 3e-2 / sqrt(DT);
    record(s);
}

/* IMU sample of [t_k, t_k+1] and the truth's step to k+1 (the filter's discrete kinematics) */
static void sim_imu(sim *s, tt_real gyro[3], tt_real accel[3])
{
    double w[3] = {0, 0, 0}, a[3] = {0, 0, 0}, R[3][3], f[3], th[3], n, dq[4], qn[4];
    int i;
    if (s->moving) path(s->k * DT, w, a);
    dq_rot(s->q, R);
    for (i = 0; i < 3; ++i) f[i] = R[0][i] * a[0] + R[1][i] * a[1] + R[2][i] * (a[2] - G0);
    for (i = 0; i < 3; ++i) {
        gyro[i] = (tt_real)(w[i] + s->bg[i] + s->gstd * nrand(s));
        accel[i] = (tt_real)(f[i] + s->ba[i] + s->astd * nrand(s));
    }
    for (i = 0; i < 3; ++i) {
        s->p[i] += s->v[i] * DT + 0.5 * a[i] * DT * DT;
        s->v[i] += a[i] * DT;
        th[i] = w[i] * DT;
    }
    n = sqrt(th[0] * th[0] + th[1] * th[1] + th[2] * th[2]);
    dq[0] = cos(n / 2);
    for (i = 0; i < 3; ++i) dq[1 + i] = n > 0 ? sin(n / 2) * th[i] / n : 0;
    dq_mul(s->q, dq, qn);
    n = sqrt(qn[0] * qn[0] + qn[1] * qn[1] + qn[2] * qn[2] + qn[3] * qn[3]);
    for (i = 0; i < 4; ++i) s->q[i] = qn[i] / n;
    for (i = 0; i < 3; ++i) s->w[i] = gm_step(s, s->w[i], s->sw[i], s->tw);
    s->c = gm_step(s, s->c, s->sc, s->tc);
    ++s->k;
    record(s);
}

static void params(tt_eskf_params *p)
{
    memset(p, 0, sizeof *p);
    p->gyro_noise = TT_R(3e-3);
    p->accel_noise = TT_R(3e-2);
    p->gyro_bias_rw = TT_R(1e-5);
    p->accel_bias_rw = TT_R(1e-4);
    p->gnss_pos = TT_R(0.5);
    p->gnss_vel = TT_R(0.3);
    p->baro = TT_R(1.0);
    p->mag_yaw = TT_R(0.05);
    p->gate = 5;
    p->init_att_std = TT_R(0.1);
    p->init_vel_std = TT_R(0.5);
    p->init_pos_std = TT_R(1.0);
    p->init_gyro_bias_std = TT_R(0.03);
    p->init_accel_bias_std = TT_R(0.2);
    p->delay = 32;
    p->g = TT_R(9.80665);
    p->tilt_align_std = TT_R(0.05235987755982988);
    p->gnss_reject_k = 10;
    p->std_max_att = TT_R(0.5);
    p->std_max_vel = 20;
    p->std_max_pos = 200;
    p->std_max_gyro_bias = TT_R(0.05);
    p->std_max_accel_bias = 1;
    /* no sensor bias states (sigma 0: inert, the 15-state filter); the times valid */
    p->gnss_wander_tau = 100;
    p->baro_bias_tau = 300;
}

/* measurements of sample k (after the k-th predict): GNSS 10 Hz delayed 30 samples (150 ms), baro
 * 50 Hz delayed 2, mag 50 Hz current; noise per the params (scale: 0 noise-free) */
typedef struct {
    int gnss, baro, mag;
    double scale;
    double jump[3]; /* added to the next GNSS position, then cleared */
    int gnss_delay, gnss_claimed_delay;
} meas_cfg;

static void measure(const tt_eskf_params *p, tt_eskf_state *e, sim *s, meas_cfg *m)
{
    const int k = s->k;
    int i;
    if (m->gnss && k % 20 == 0 && k >= m->gnss_delay) {
        const int h = (k - m->gnss_delay) % HIST;
        tt_real pos[3], vel[3];
        for (i = 0; i < 3; ++i) {
            pos[i] = (tt_real)(s->hp[h][i] + s->hw[h][i] + m->jump[i] + m->scale * 0.5 * nrand(s));
            vel[i] = (tt_real)(s->hv[h][i] + m->scale * 0.3 * nrand(s));
            m->jump[i] = 0;
        }
        CHECK(tt_eskf_fuse_gnss(p, e, pos, vel, m->gnss_claimed_delay) == TT_OK);
    }
    if (m->baro && k % 4 == 0 && k >= 2)
        CHECK(tt_eskf_fuse_baro(p, e, (tt_real)(-s->hp[(k - 2) % HIST][2] + s->hc[(k - 2) % HIST] + m->scale * 1.0 * nrand(s)),
                                2) == TT_OK);
    if (m->mag && k % 4 == 0)
        CHECK(tt_eskf_fuse_mag_yaw(p, e, (tt_real)(q_yaw(s->q) + m->scale * 0.05 * nrand(s)), 0) == TT_OK);
}

static meas_cfg all_meas(double scale)
{
    meas_cfg m;
    memset(&m, 0, sizeof m);
    m.gnss = m.baro = m.mag = 1;
    m.scale = scale;
    m.gnss_delay = m.gnss_claimed_delay = 30;
    return m;
}

/* the filter's initial state from the truth, with a fixed error */
static void init_from(const tt_eskf_params *p, tt_eskf_state *e, const sim *s)
{
    double dq[4], q[4];
    tt_real q0[4], p0[3], v0[3];
    int i;
    euler_q(0.03, -0.02, 0.05, dq);
    dq_mul(s->q, dq, q);
    for (i = 0; i < 4; ++i) q0[i] = (tt_real)q[i];
    for (i = 0; i < 3; ++i) {
        p0[i] = (tt_real)(s->p[i] + 0.7 * (i - 1));
        v0[i] = (tt_real)(s->v[i] - 0.2);
    }
    CHECK(tt_eskf_init(p, e, q0, p0, v0) == TT_OK);
}

/* Cholesky of the (double) copy of P over its live states (an inert bias state's row and column
 * must be exactly 0): 1 when that is positive definite */
static int cholesky_ok(const tt_eskf_state *e)
{
    double L[TT_ESKF_N][TT_ESKF_N];
    int ix[TT_ESKF_N], n = 0, i, j, k;
    for (i = 0; i < TT_ESKF_N; ++i) {
        if (e->P[i][i] != 0) {
            ix[n++] = i;
            continue;
        }
        for (j = 0; j < TT_ESKF_N; ++j)
            if (e->P[i][j] != 0 || e->P[j][i] != 0) return 0;
    }
    for (i = 0; i < n; ++i)
        for (j = 0; j <= i; ++j) {
            double acc = (double)e->P[ix[i]][ix[j]];
            for (k = 0; k < j; ++k) acc -= L[i][k] * L[j][k];
            if (i == j) {
                if (!(acc > 0)) return 0;
                L[i][i] = sqrt(acc);
            } else {
                L[i][j] = acc / L[j][j];
            }
        }
    return 1;
}

static int symmetric(const tt_eskf_state *e)
{
    int i, j;
    for (i = 0; i < TT_ESKF_N; ++i)
        for (j = 0; j < i; ++j)
            if (e->P[i][j] != e->P[j][i]) return 0;
    return 1;
}

/* position error at the horizon [m], axis i */
static double pos_err(const tt_eskf_state *e, const sim *s, int i)
{
    return (double)e->p[i] - s->hp[(s->k - e->buf_n) % HIST][i];
}

/* At rest level, exact IMU and exact measurements: nothing moves, to the bit. */
static void test_rest_exact(void)
{
    tt_eskf_params p;
    tt_eskf_state e;
    tt_eskf_output o;
    sim s;
    meas_cfg m = all_meas(0);
    tt_real gyro[3], accel[3];
    int k, i;
    params(&p);
    sim_init(&s, 1, 0, 0);
    CHECK(tt_eskf_init(&p, &e, 0, 0, 0) == TT_OK);
    for (k = 0; k < 4000; ++k) {
        sim_imu(&s, gyro, accel);
        CHECK(accel[2] == -p.g && gyro[0] == 0 && accel[0] == 0);
        CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_OK);
        measure(&p, &e, &s, &m);
    }
    tt_eskf_output_get(&p, &e, &o);
    CHECK(e.q[0] == 1 && e.q[1] == 0 && e.q[2] == 0 && e.q[3] == 0);
    CHECK(o.q[0] == 1 && o.q[1] == 0 && o.q[2] == 0 && o.q[3] == 0);
    for (i = 0; i < 3; ++i) {
        CHECK(e.v[i] == 0 && e.p[i] == 0 && e.bg[i] == 0 && e.ba[i] == 0);
        CHECK(o.pos[i] == 0 && o.vel[i] == 0 && o.Z[i] == 0 && o.Omega[i] == 0);
    }
    /* 199 fixes (k = 40, ..., 4000), the last one still 2 samples short of the horizon; 1000 headings,
     * the last 8 still queued (delay 0: 32 samples to wait) */
    CHECK(o.fused[0] == 3 * 198 && o.fused[1] == 3 * 198 && o.fused[3] == 992 && o.rejected[0] == 0);
    CHECK(e.q_n[0] == 1 && e.q_n[2] == 8 && o.rejected[1] + o.rejected[2] + o.rejected[3] == 0);
    CHECK(o.status == 0); /* tilt aligned by the GNSS velocity, nothing bad */
    printf("eskf rest: exact after 20 s; std roll %.3g rad, yaw %.3g rad, b_g z %.3g rad/s\n", (double)o.std[0],
           (double)o.std[2], (double)o.std[11]);
}

/* The output predictor: with no measurement, the filter D = 32 behind gives now exactly the
 * solution of a filter with no delay (the same arithmetic on the same samples). */
static void test_output_predictor(void)
{
    tt_eskf_params p, p0;
    tt_eskf_state e, e0;
    tt_eskf_output o, o0;
    sim s;
    tt_real gyro[3], accel[3];
    int k;
    params(&p);
    p0 = p;
    p0.delay = 0;
    sim_init(&s, 2, 1, 1);
    init_from(&p, &e, &s);
    init_from(&p0, &e0, &s);
    for (k = 0; k < 1000; ++k) {
        sim_imu(&s, gyro, accel);
        CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_OK);
        CHECK(tt_eskf_predict(&p0, &e0, gyro, accel, (tt_real)DT) == TT_OK);
    }
    CHECK(e.buf_n == 32 && e0.buf_n == 0);
    tt_eskf_output_get(&p, &e, &o);
    tt_eskf_output_get(&p0, &e0, &o0);
    CHECK(memcmp(o.q, o0.q, sizeof o.q) == 0 && memcmp(o.pos, o0.pos, sizeof o.pos) == 0
          && memcmp(o.vel, o0.vel, sizeof o.vel) == 0);
    CHECK(memcmp(e0.q, e.oq, sizeof e.oq) == 0);
}

/* A constant gyro bias is learnt with GNSS + baro + mag on the moving vehicle. */
static void test_gyro_bias(void)
{
    tt_eskf_params p;
    tt_eskf_state e;
    tt_eskf_output o;
    sim s;
    meas_cfg m = all_meas(1);
    const double bg[3] = {0.01, -0.02, 0.015}, T = 60, BOUND = 1.5e-3;
    tt_real gyro[3], accel[3];
    double worst = 0;
    int k, i;
    params(&p);
    sim_init(&s, 3, 1, 1);
    memcpy(s.bg, bg, sizeof bg);
    s.ba[0] = 0.1; s.ba[1] = -0.05; s.ba[2] = 0.08;
    init_from(&p, &e, &s);
    for (k = 0; k < (int)(T / DT); ++k) {
        sim_imu(&s, gyro, accel);
        CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_OK);
        measure(&p, &e, &s, &m);
    }
    tt_eskf_output_get(&p, &e, &o);
    for (i = 0; i < 3; ++i) {
        const double err = fabs((double)o.gyro_bias[i] - bg[i]);
        if (err > worst) worst = err;
        CHECK(err < BOUND);
        CHECK(err < 3 * (double)o.std[9 + i]);
    }
    printf("eskf gyro bias (0.01, -0.02, 0.015) rad/s: learnt (%.5f, %.5f, %.5f) in %.0f s, worst error %.2e rad/s"
           " (bound %.1e), std (%.1e, %.1e, %.1e)\n", (double)o.gyro_bias[0], (double)o.gyro_bias[1],
           (double)o.gyro_bias[2], T, worst, BOUND, (double)o.std[9], (double)o.std[10], (double)o.std[11]);
}

/* 600 s of noisy flight: P symmetric and positive definite (Cholesky) at every sample, the error
 * bounded; the health word clean. */
static void test_covariance_600s(void)
{
    tt_eskf_params p;
    tt_eskf_state e;
    tt_eskf_output o;
    sim s;
    meas_cfg m = all_meas(1);
    tt_real gyro[3], accel[3];
    int k, i, bad = 0, nonsym = 0, outside = 0, n = 0;
    double emax = 0;
    params(&p);
    sim_init(&s, 4, 1, 1);
    s.bg[0] = 0.005; s.bg[2] = -0.004; s.ba[1] = 0.1;
    init_from(&p, &e, &s);
    for (k = 0; k < (int)(600 / DT); ++k) {
        sim_imu(&s, gyro, accel);
        CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_OK);
        measure(&p, &e, &s, &m);
        bad += !cholesky_ok(&e);
        nonsym += !symmetric(&e);
        if (k > 2000)
            for (i = 0; i < 3; ++i) {
                const double err = fabs(pos_err(&e, &s, i));
                if (err > emax) emax = err;
                outside += err > 3 * sqrt((double)e.P[6 + i][6 + i]);
                ++n;
            }
    }
    tt_eskf_output_get(&p, &e, &o);
    printf("eskf 600 s: Cholesky failed %d times, asymmetric %d, max |pos error| %.3f m, outside 3 sigma %.2f %%,"
           " GNSS rejected %d of %d scalars, status %d, sizeof state %lu B\n", bad, nonsym, emax,
           100.0 * outside / n, o.rejected[0] + o.rejected[1], o.fused[0] + o.fused[1] + o.rejected[0] + o.rejected[1],
           o.status, (unsigned long)sizeof e);
    CHECK(bad == 0 && nonsym == 0);
    CHECK(emax < 2.0);
    CHECK(outside < 0.02 * n);
    CHECK(o.status == 0);
    CHECK(o.rejected[0] + o.rejected[1] < 20); /* 5 sigma: about 6e-7 of 36000 scalars expected */
}

/* settle 30 s, then hand in extra measurements */
static void settle(const tt_eskf_params *p, tt_eskf_state *e, sim *s, meas_cfg *m, double T)
{
    tt_real gyro[3], accel[3];
    int k;
    for (k = 0; k < (int)(T / DT); ++k) {
        sim_imu(s, gyro, accel);
        CHECK(tt_eskf_predict(p, e, gyro, accel, (tt_real)DT) == TT_OK);
        measure(p, e, s, m);
    }
}

/* A 20 m GNSS jump north is rejected by the 5-sigma gate and counted; ten in a row raise the bit. */
static void test_gating(void)
{
    tt_eskf_params p;
    tt_eskf_state e;
    tt_eskf_output o0, o1;
    sim s;
    meas_cfg m = all_meas(1);
    double before;
    int j;
    params(&p);
    sim_init(&s, 5, 1, 1);
    init_from(&p, &e, &s);
    settle(&p, &e, &s, &m, 30);
    tt_eskf_output_get(&p, &e, &o0);
    CHECK(o0.rejected[0] == 0);
    before = pos_err(&e, &s, 0);
    m.jump[0] = 20;
    settle(&p, &e, &s, &m, 0.2); /* the jumped fix reaches the horizon 30 samples later */
    tt_eskf_output_get(&p, &e, &o1);
    CHECK(o1.rejected[0] == 1 && o1.rejected[1] == 0);
    CHECK(o1.ratio_pos[0] > 1 && o1.ratio_pos[1] <= 1);
    CHECK(fabs((double)o1.innov_pos[0] - 20) < 3);
    CHECK(fabs(pos_err(&e, &s, 0)) < 1.5 && fabs(before) < 1.5);
    CHECK(!(o1.status & TT_ESKF_GNSS_REJECTED));
    printf("eskf gate: 20 m jump, innovation %.2f m, test ratio %.1f, rejected %d; error after %.3f m\n",
           (double)o1.innov_pos[0], (double)o1.ratio_pos[0], o1.rejected[0], pos_err(&e, &s, 0));
    for (j = 0; j < 10; ++j) {
        m.jump[0] = 20;
        settle(&p, &e, &s, &m, 0.1);
    }
    settle(&p, &e, &s, &m, 0.02); /* the 11th jumped fix reaches the horizon */
    tt_eskf_output_get(&p, &e, &o1);
    CHECK(o1.rejected[0] == 11 && o1.rejected[1] == 0 && e.gnss_run == 10 && (o1.status & TT_ESKF_GNSS_REJECTED));
    settle(&p, &e, &s, &m, 1.0);
    tt_eskf_output_get(&p, &e, &o1);
    CHECK(e.gnss_run == 0 && !(o1.status & TT_ESKF_GNSS_REJECTED));
}

/* A 30 s GNSS outage (baro and mag go on): the position error stays inside the filter's own
 * 3-sigma band in >= 95 % of the samples, per axis. */
static void test_outage(void)
{
    tt_eskf_params p;
    tt_eskf_state e;
    sim s;
    meas_cfg m = all_meas(1);
    tt_real gyro[3], accel[3];
    int k, i, inside[3] = {0, 0, 0}, n = 0;
    double sd_end = 0, err_end = 0;
    params(&p);
    sim_init(&s, 6, 1, 1);
    s.bg[1] = 0.004; s.ba[0] = -0.08; s.ba[2] = 0.05;
    init_from(&p, &e, &s);
    settle(&p, &e, &s, &m, 60);
    m.gnss = 0;
    for (k = 0; k < (int)(30 / DT); ++k) {
        sim_imu(&s, gyro, accel);
        CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_OK);
        measure(&p, &e, &s, &m);
        for (i = 0; i < 3; ++i) inside[i] += fabs(pos_err(&e, &s, i)) <= 3 * sqrt((double)e.P[6 + i][6 + i]);
        ++n;
    }
    sd_end = sqrt((double)e.P[6][6]);
    err_end = pos_err(&e, &s, 0);
    printf("eskf 30 s outage: inside 3 sigma N %.1f %%, E %.1f %%, D %.1f %%; at the end north error %.2f m,"
           " std %.2f m\n", 100.0 * inside[0] / n, 100.0 * inside[1] / n, 100.0 * inside[2] / n, err_end, sd_end);
    for (i = 0; i < 3; ++i) CHECK(inside[i] >= 0.95 * n);
    CHECK(sd_end > 1.0); /* the band did grow: without GNSS the horizontal position drifts */
}

/* Delayed fusion: a GNSS fix valid 20 samples ago, fused at its time of validity, beats the same fix
 * fused as if current (on the vehicle moving at 8 m/s, 0.8 m in those 100 ms). */
static double delayed_run(int claimed)
{
    tt_eskf_params p;
    tt_eskf_state e;
    tt_eskf_output o;
    sim s;
    meas_cfg m = all_meas(1);
    tt_real gyro[3], accel[3];
    double se = 0;
    int k, i, n = 0;
    params(&p);
    m.gnss_delay = 20;
    m.gnss_claimed_delay = claimed;
    sim_init(&s, 7, 1, 1);
    init_from(&p, &e, &s);
    for (k = 0; k < (int)(60 / DT); ++k) {
        sim_imu(&s, gyro, accel);
        CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_OK);
        measure(&p, &e, &s, &m);
        if (k * DT > 20) {
            tt_eskf_output_get(&p, &e, &o);
            for (i = 0; i < 2; ++i) se += ((double)o.pos[i] - s.p[i]) * ((double)o.pos[i] - s.p[i]);
            ++n;
        }
    }
    return sqrt(se / n);
}

static void test_delayed_fusion(void)
{
    const double at_validity = delayed_run(20), as_current = delayed_run(0);
    printf("eskf delayed GNSS (20 samples): horizontal rms error of the output %.3f m at the time of validity,"
           " %.3f m fused as if current\n", at_validity, as_current);
    CHECK(at_validity < 0.6 * as_current);
    CHECK(at_validity < 0.4);
}

static void test_nonfinite(void)
{
    tt_eskf_params p;
    tt_eskf_state e, before;
    sim s;
    meas_cfg m = all_meas(1);
    tt_real gyro[3], accel[3], pos[3] = {0, 0, 0}, vel[3] = {0, 0, 0};
    const size_t filt = offsetof(tt_eskf_state, status);
    params(&p);
    sim_init(&s, 8, 1, 1);
    init_from(&p, &e, &s);
    settle(&p, &e, &s, &m, 2);
    before = e;
    sim_imu(&s, gyro, accel);
    gyro[1] = (tt_real)NAN;
    CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_ERR_INPUT_NONFINITE);
    CHECK(memcmp(&before, &e, filt) == 0 && (e.status & TT_ESKF_NONFINITE) && e.nonfinite == 1);
    gyro[1] = 0;
    accel[2] = (tt_real)INFINITY;
    CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_ERR_INPUT_NONFINITE);
    accel[2] = (tt_real)-G0;
    CHECK(tt_eskf_predict(&p, &e, gyro, accel, 0) == TT_ERR_DT);
    CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)NAN) == TT_ERR_DT);
    pos[0] = (tt_real)NAN;
    CHECK(tt_eskf_fuse_gnss(&p, &e, pos, vel, 0) == TT_ERR_INPUT_NONFINITE);
    CHECK(tt_eskf_fuse_baro(&p, &e, (tt_real)INFINITY, 0) == TT_ERR_INPUT_NONFINITE);
    CHECK(tt_eskf_fuse_mag_yaw(&p, &e, (tt_real)NAN, 0) == TT_ERR_INPUT_NONFINITE);
    CHECK(memcmp(&before, &e, filt) == 0 && e.nonfinite == 5);
    pos[0] = 0;
    CHECK(tt_eskf_fuse_gnss(&p, &e, pos, vel, 33) == TT_ERR_PARAM); /* beyond D = 32 */
    CHECK(tt_eskf_fuse_baro(&p, &e, 0, -1) == TT_ERR_PARAM);
    CHECK(memcmp(&before, &e, filt) == 0 && e.dropped[0] == 1 && e.dropped[2] == 1);
    CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_OK);
    CHECK(!(e.status & TT_ESKF_NONFINITE));
    CHECK(tt_eskf_predict(0, &e, gyro, accel, (tt_real)DT) == TT_ERR_NULL);
    CHECK(tt_eskf_fuse_gnss(&p, &e, 0, vel, 0) == TT_ERR_NULL);
}

static void test_reset_and_health(void)
{
    tt_eskf_params p;
    tt_eskf_state e, fresh;
    tt_eskf_output o;
    sim s;
    meas_cfg m = all_meas(1);
    const tt_real q0[4] = {2, 0, 0, 0}, bad[4] = {0, 0, 0, 0};
    params(&p);
    sim_init(&s, 9, 1, 1);
    memset(&fresh, 0x5a, sizeof fresh);
    CHECK(tt_eskf_init(&p, &fresh, q0, 0, 0) == TT_OK);
    CHECK(fresh.q[0] == 1 && fresh.P[0][0] == p.init_att_std * p.init_att_std);
    tt_eskf_output_get(&p, &fresh, &o);
    CHECK(o.status == TT_ESKF_TILT_UNALIGNED); /* 0.1 rad > 1 deg */
    init_from(&p, &e, &s);
    settle(&p, &e, &s, &m, 5);
    tt_eskf_output_get(&p, &e, &o);
    CHECK(!(o.status & TT_ESKF_TILT_UNALIGNED));
    CHECK(tt_eskf_reset(&p, &e, q0, 0, 0) == TT_OK);
    CHECK(memcmp(&e, &fresh, sizeof e) == 0);
    CHECK(tt_eskf_reset(&p, &e, bad, 0, 0) == TT_ERR_INPUT_NONFINITE);
    CHECK(memcmp(&e, &fresh, sizeof e) == 0);
    /* no GNSS for long: the position std passes std_max_pos */
    p.std_max_pos = 3;
    m.gnss = 0;
    settle(&p, &e, &s, &m, 20);
    tt_eskf_output_get(&p, &e, &o);
    CHECK(o.status & TT_ESKF_COV_BOUND);
}

/* ---- the sensor bias states (b_p, b_b) ------------------------------------------------------ */

/* The 15-state filter's output, recorded by this test's build of that filter (before b_p and b_b
 * joined it) after 20 s of noisy flight with every kind of measurement (seed 11, below): q, v, p,
 * b_g, b_a at the horizon and the output position (19), P's diagonal (15) and P[0][9], P[3][12],
 * P[6][3], P[8][14]. */
static const double GOLDEN_15[38] = {
#ifdef TT_SINGLE_PRECISION
    0x1.524d82p-1, 0x1.93b56cp-3, 0x1.f6bd7ap-7, 0x1.72bd2p-1,
    -0x1.9ac0a4p+1, 0x1.dbe666p+2, -0x1.f10288p-3, 0x1.25e55ep+6,
    0x1.c05e92p+6, 0x1.2afd12p-4, 0x1.2ce74cp-9, 0x1.892546p-12,
    0x1.f1b4e4p-14, 0x1.1bef22p-4, 0x1.13f9fp-5, 0x1.e66b7p-5,
    0x1.23c95cp+6, 0x1.c51e54p+6, 0x1.251eep-5, 0x1.d0e58ap-15,
    0x1.c2b1aep-15, 0x1.be7b0ep-16, 0x1.e2e34p-8, 0x1.e44b6ap-8,
    0x1.6ee05ap-9, 0x1.e8c3f2p-7, 0x1.e9f2d4p-7, 0x1.dfab44p-8,
    0x1.ad9802p-21, 0x1.9f19aep-21, 0x1.4f0808p-21, 0x1.780274p-9,
    0x1.3235bap-9, 0x1.5b5a2ep-14, -0x1.5ad052p-19, -0x1.3b6d2p-11,
    0x1.bf2d0cp-8, -0x1.12669ep-13,
#else
    0x1.524d92e6c4d32p-1, 0x1.93b4ef7918773p-3, 0x1.f6b569b4782afp-7, 0x1.72bd1a213d49ap-1,
    -0x1.9abf6c659b72fp+1, 0x1.dbe683df1f71ap+2, -0x1.f1015cc1e0235p-3, 0x1.25e55d2bc1f91p+6,
    0x1.c05e88a481ca6p+6, 0x1.2af9c52420e53p-4, 0x1.2cf09ac8c6442p-9, 0x1.897d8fa6800b6p-12,
    0x1.f01c00357f3aap-14, 0x1.1bea01f0c9f6ep-4, 0x1.13da0f0dff2c2p-5, 0x1.e668450203025p-5,
    0x1.23c962a31ade3p+6, 0x1.c51e4aec7ce66p+6, 0x1.25191f6fa1c8fp-5, 0x1.d0e618162740ap-15,
    0x1.c2b158080120bp-15, 0x1.be7b171dde3d5p-16, 0x1.e2e3d26e7657bp-8, 0x1.e44bdb41a54d7p-8,
    0x1.6ee0f9af69e79p-9, 0x1.e8c407f95577fp-7, 0x1.e9f2ead6adce5p-7, 0x1.dfab6fbd429e5p-8,
    0x1.ada0d3b98649dp-21, 0x1.9f212159981e3p-21, 0x1.4f0853e456f0fp-21, 0x1.7802df68584fp-9,
    0x1.323737cd22e1cp-9, 0x1.5b5bf2edbbaf4p-14, -0x1.5ad6b53797536p-19, -0x1.3b6bedf011545p-11,
    0x1.bf2d57b159b1dp-8, -0x1.1266702359079p-13,
#endif
};

/* With the four bias sigmas 0 the bias states are inert (rows and columns of P exactly 0, estimates
 * 0) and the first 15 give the 15-state filter's numbers: bit for bit with this compiler (the worst
 * difference printed is 0); the bound allows another compiler's contraction into fused multiply-adds
 * (measured with clang -march=haswell -ffp-contract=fast: 1e-13 in double, 2e-4 in float). */
static void test_inert_bias_states(void)
{
#ifdef TT_SINGLE_PRECISION
    const double TOL = 1e-3;
#else
    const double TOL = 1e-9;
#endif
    tt_eskf_params p;
    tt_eskf_state e;
    tt_eskf_output o;
    sim s;
    meas_cfg m = all_meas(1);
    double got[38], worst = 0;
    int i, j, nonzero = 0;
    params(&p);
    sim_init(&s, 11, 1, 1);
    s.bg[0] = 0.004;
    s.ba[2] = 0.06;
    init_from(&p, &e, &s);
    for (i = 0; i < (int)(20 / DT); ++i) {
        tt_real gyro[3], accel[3];
        sim_imu(&s, gyro, accel);
        CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_OK);
        measure(&p, &e, &s, &m);
        for (j = 0; j < TT_ESKF_N; ++j) {
            int c;
            for (c = 15; c < TT_ESKF_N; ++c) nonzero += e.P[c][j] != 0 || e.P[j][c] != 0;
        }
    }
    tt_eskf_output_get(&p, &e, &o);
    for (i = 0; i < 4; ++i) got[i] = (double)e.q[i];
    for (i = 0; i < 3; ++i) {
        got[4 + i] = (double)e.v[i];
        got[7 + i] = (double)e.p[i];
        got[10 + i] = (double)e.bg[i];
        got[13 + i] = (double)e.ba[i];
        got[16 + i] = (double)o.pos[i];
    }
    for (i = 0; i < 15; ++i) got[19 + i] = (double)e.P[i][i];
    got[34] = (double)e.P[0][9];
    got[35] = (double)e.P[3][12];
    got[36] = (double)e.P[6][3];
    got[37] = (double)e.P[8][14];
    for (i = 0; i < 38; ++i) {
        const double d = fabs(got[i] - GOLDEN_15[i]) / fabs(GOLDEN_15[i]);
        if (d > worst) worst = d;
    }
    printf("eskf bias states inert (sigma 0): worst relative difference from the 15-state filter %.3g"
           " (bound %.0e), non-zero bias entries of P %d, fused %d %d %d %d\n", worst, TOL, nonzero, o.fused[0],
           o.fused[1], o.fused[2], o.fused[3]);
    CHECK(worst <= TOL);
    CHECK(nonzero == 0);
    CHECK(o.fused[0] == 594 && o.fused[1] == 594 && o.fused[2] == 992 && o.fused[3] == 992);
    for (i = 0; i < 3; ++i) CHECK(e.bp[i] == 0 && o.gnss_bias[i] == 0 && o.std[15 + i] == 0);
    CHECK(e.bb == 0 && o.baro_bias == 0 && o.std[18] == 0);
}

/* No measurement: the bias covariance from 0 follows sigma^2 (1 - exp(-2 t / tau)) and from sigma^2
 * stays there; an estimate decays as exp(-t / tau); the bias states stay uncorrelated with the other
 * 15 (exactly 0 off their block). t counts the horizon's samples (D = 32 behind). */
static void test_gauss_markov_propagation(void)
{
#ifdef TT_SINGLE_PRECISION
    const double TOL = 1e-4; /* measured 9.5e-6 */
#else
    const double TOL = 1e-12; /* measured 1.8e-14 */
#endif
    const double sig[4] = {2.0, 2.0, 4.0, 0.5}, tau[4] = {100, 100, 100, 300}, T = 300;
    tt_eskf_params p;
    tt_eskf_state e, st;
    const tt_real gyro[3] = {0, 0, 0}, accel[3] = {0, 0, (tt_real)-G0};
    double worst_grow = 0, worst_stay = 0, worst_decay = 0;
    int k, c, i, cross = 0;
    params(&p);
    p.gnss_wander_h = TT_R(2.0);
    p.gnss_wander_v = TT_R(4.0);
    p.gnss_wander_tau = 100;
    p.baro_bias_std = TT_R(0.5);
    p.baro_bias_tau = 300;
    CHECK(tt_eskf_init(&p, &e, 0, 0, 0) == TT_OK);
    st = e; /* from the stationary variance, with estimates 1 m */
    for (c = 0; c < 4; ++c) CHECK(e.P[15 + c][15 + c] == (tt_real)(sig[c] * sig[c]));
    for (c = 0; c < 3; ++c) st.bp[c] = 1;
    st.bb = 1;
    for (c = 15; c < TT_ESKF_N; ++c) e.P[c][c] = 0; /* from 0 */
    for (k = 1; k <= (int)(T / DT); ++k) {
        CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_OK);
        CHECK(tt_eskf_predict(&p, &st, gyro, accel, (tt_real)DT) == TT_OK);
        if ((k - p.delay) % 2000 == 0 && k > p.delay) {
            const double t = (k - p.delay) * DT;
            for (c = 0; c < 4; ++c) {
                const double want = sig[c] * sig[c] * (1 - exp(-2 * t / tau[c])), s2 = sig[c] * sig[c];
                const double d = fabs((double)e.P[15 + c][15 + c] - want) / want;
                const double ds = fabs((double)st.P[15 + c][15 + c] - s2) / s2;
                const double b = c < 3 ? (double)st.bp[c] : (double)st.bb;
                const double dd = fabs(b - exp(-t / tau[c])) / exp(-t / tau[c]);
                if (d > worst_grow) worst_grow = d;
                if (ds > worst_stay) worst_stay = ds;
                if (dd > worst_decay) worst_decay = dd;
            }
        }
        for (c = 15; c < TT_ESKF_N; ++c)
            for (i = 0; i < 15; ++i) cross += e.P[c][i] != 0 || e.P[i][c] != 0 || st.P[c][i] != 0;
    }
    printf("eskf Gauss-Markov, %.0f s without measurements: P_bb from 0 against sigma^2 (1 - exp(-2 t/tau)) worst"
           " relative %.2e, from sigma^2 %.2e, estimate against exp(-t/tau) %.2e (bound %.0e); at the end"
           " std (%.3f, %.3f, %.3f, %.3f) m\n", T, worst_grow, worst_stay, worst_decay, TOL,
           sqrt((double)e.P[15][15]), sqrt((double)e.P[16][16]), sqrt((double)e.P[17][17]), sqrt((double)e.P[18][18]));
    CHECK(worst_grow < TOL && worst_stay < TOL && worst_decay < TOL);
    CHECK(cross == 0);
}

/* A constant baro bias of 1.5 m is learnt on the moving vehicle from the GNSS height (no wander in
 * the truth; the filter's GNSS bias states off, sigma 0) and the barometer, both noisy; the filter's
 * baro bias is a near random walk (sigma 3 m, tau 1e5 s). */
static void test_baro_bias_learnt(void)
{
    tt_eskf_params p;
    tt_eskf_state e;
    tt_eskf_output o;
    sim s;
    meas_cfg m = all_meas(1);
    const double B = 1.5, BOUND = 0.1, T = 60;
    double err;
    params(&p);
    p.baro_bias_std = 3;
    p.baro_bias_tau = TT_R(1e5);
    sim_init(&s, 12, 1, 1);
    s.c = B; /* constant: its std sc stays 0 */
    record(&s);
    init_from(&p, &e, &s);
    settle(&p, &e, &s, &m, T);
    tt_eskf_output_get(&p, &e, &o);
    err = fabs((double)o.baro_bias - B);
    printf("eskf baro bias %.1f m, GNSS height and baro fused: learnt %.4f m in %.0f s (error %.4f m, bound %.2f m),"
           " std %.4f m; height error %.4f m\n", B, (double)o.baro_bias, T, err, BOUND, (double)o.std[18],
           pos_err(&e, &s, 2));
    CHECK(err < BOUND);
    CHECK(err < 3 * (double)o.std[18]);
    CHECK(o.std[18] < TT_R(0.1));
    CHECK(fabs(pos_err(&e, &s, 2)) < 0.3);
    CHECK(o.status == 0);
}

/* 600 s of noisy flight with the GNSS wander (2, 2, 4 m; 100 s) and the baro bias (0.5 m; 300 s) in
 * the truth and in the filter: P symmetric and positive definite (all 19 states live) at every
 * sample, the position and every bias error inside the filter's 3 sigma in >= 95 % of the samples
 * per state. */
static void test_bias_states_600s(void)
{
    tt_eskf_params p;
    tt_eskf_state e;
    tt_eskf_output o;
    sim s;
    meas_cfg m = all_meas(1);
    tt_real gyro[3], accel[3];
    int k, i, bad = 0, nonsym = 0, inside[7] = {0, 0, 0, 0, 0, 0, 0}, n = 0;
    double worst = 1;
    params(&p);
    p.gnss_wander_h = 2;
    p.gnss_wander_v = 4;
    p.gnss_wander_tau = 100;
    p.baro_bias_std = TT_R(0.5);
    p.baro_bias_tau = 300;
    sim_init(&s, 13, 1, 1);
    sim_biases(&s, 2, 4, 100, 0.5, 300);
    s.bg[1] = 0.003; s.ba[0] = 0.05;
    init_from(&p, &e, &s);
    for (k = 0; k < (int)(600 / DT); ++k) {
        sim_imu(&s, gyro, accel);
        CHECK(tt_eskf_predict(&p, &e, gyro, accel, (tt_real)DT) == TT_OK);
        measure(&p, &e, &s, &m);
        bad += !cholesky_ok(&e);
        nonsym += !symmetric(&e);
        if (k % 20 == 0) {
            const int h = (s.k - e.buf_n) % HIST;
            for (i = 0; i < 7; ++i) {
                const double err = i < 3 ? pos_err(&e, &s, i)
                                         : (i < 6 ? (double)e.bp[i - 3] - s.hw[h][i - 3] : (double)e.bb - s.hc[h]);
                const int ix = i < 3 ? 6 + i : 12 + i;
                inside[i] += fabs(err) <= 3 * sqrt((double)e.P[ix][ix]);
            }
            ++n;
        }
    }
    tt_eskf_output_get(&p, &e, &o);
    for (i = 0; i < 7; ++i)
        if ((double)inside[i] / n < worst) worst = (double)inside[i] / n;
    printf("eskf 600 s with GNSS wander and baro bias: Cholesky failed %d times, asymmetric %d; inside 3 sigma:"
           " p %.1f %.1f %.1f %%, b_p %.1f %.1f %.1f %%, b_b %.1f %%; end std p (%.2f, %.2f, %.2f) m, b_b %.2f m,"
           " status %d, sizeof state %lu B\n", bad, nonsym, 100.0 * inside[0] / n, 100.0 * inside[1] / n,
           100.0 * inside[2] / n, 100.0 * inside[3] / n, 100.0 * inside[4] / n, 100.0 * inside[5] / n,
           100.0 * inside[6] / n, (double)o.std[6], (double)o.std[7], (double)o.std[8], (double)o.std[18], o.status,
           (unsigned long)sizeof e);
    CHECK(bad == 0 && nonsym == 0);
    CHECK(worst >= 0.95);
    CHECK(o.status == 0);
}

static void test_check_names(void)
{
    static const char *const names[] = {"gyro_noise", "accel_noise", "gyro_bias_rw", "accel_bias_rw", "gnss_pos",
                                        "gnss_vel", "baro", "mag_yaw", "gate", "init_att_std", "init_vel_std",
                                        "init_pos_std", "init_gyro_bias_std", "init_accel_bias_std", "delay", "g",
                                        "tilt_align_std", "gnss_reject_k", "std_max_att", "std_max_vel",
                                        "std_max_pos", "std_max_gyro_bias", "std_max_accel_bias", "gnss_wander_h",
                                        "gnss_wander_v", "gnss_wander_tau", "baro_bias_std", "baro_bias_tau"};
    tt_eskf_params p;
    tt_eskf_state e;
    const char *field = 0;
    int i;
    params(&p);
    CHECK(tt_eskf_check(&p, &field) == TT_OK && field == 0);
    p.gyro_bias_rw = 0;
    p.accel_bias_rw = 0;
    CHECK(tt_eskf_check(&p, &field) == TT_OK); /* constant biases allowed */
    p.gnss_wander_h = p.gnss_wander_v = p.baro_bias_std = 0;
    CHECK(tt_eskf_check(&p, &field) == TT_OK); /* no sensor bias states */
    for (i = 0; i < (int)(sizeof names / sizeof names[0]); ++i) {
        params(&p);
        switch (i) {
        case 0: p.gyro_noise = 0; break;
        case 1: p.accel_noise = (tt_real)NAN; break;
        case 2: p.gyro_bias_rw = -1; break;
        case 3: p.accel_bias_rw = (tt_real)INFINITY; break;
        case 4: p.gnss_pos = -1; break;
        case 5: p.gnss_vel = 0; break;
        case 6: p.baro = (tt_real)NAN; break;
        case 7: p.mag_yaw = 0; break;
        case 8: p.gate = 0; break;
        case 9: p.init_att_std = 0; break;
        case 10: p.init_vel_std = -1; break;
        case 11: p.init_pos_std = (tt_real)INFINITY; break;
        case 12: p.init_gyro_bias_std = 0; break;
        case 13: p.init_accel_bias_std = 0; break;
        case 14: p.delay = TT_ESKF_MAX_DELAY + 1; break;
        case 15: p.g = 0; break;
        case 16: p.tilt_align_std = 0; break;
        case 17: p.gnss_reject_k = 0; break;
        case 18: p.std_max_att = 0; break;
        case 19: p.std_max_vel = 0; break;
        case 20: p.std_max_pos = 0; break;
        case 21: p.std_max_gyro_bias = 0; break;
        case 22: p.std_max_accel_bias = 0; break;
        case 23: p.gnss_wander_h = -1; break;
        case 24: p.gnss_wander_v = (tt_real)NAN; break;
        case 25: p.gnss_wander_tau = 0; break;
        case 26: p.baro_bias_std = (tt_real)INFINITY; break;
        default: p.baro_bias_tau = -1; break;
        }
        field = 0;
        CHECK(tt_eskf_check(&p, &field) == TT_ERR_PARAM && field && strcmp(field, names[i]) == 0);
        CHECK(tt_eskf_init(&p, &e, 0, 0, 0) == TT_ERR_PARAM);
    }
    params(&p);
    p.delay = -1;
    CHECK(tt_eskf_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "delay") == 0);
    CHECK(tt_eskf_check(0, &field) == TT_ERR_NULL);
}

int main(void)
{
    test_rest_exact();
    test_output_predictor();
    test_gyro_bias();
    test_covariance_600s();
    test_gating();
    test_outage();
    test_delayed_fusion();
    test_nonfinite();
    test_reset_and_health();
    test_inert_bias_states();
    test_gauss_markov_propagation();
    test_baro_bias_learnt();
    test_bias_states_600s();
    test_check_names();
    TEST_MAIN_END();
}

/* test_sensors.c - the counter-based generator (tt_rng.h) and the simulated sensors
 * (tt_sensors.h): the statistics of the noise, the Allan deviation, the bias random walk,
 * exactness of the ideal sensor, delay, hold, determinism and the rejection of bad params and
 * inputs. The sensors compute in double in both precisions. */
#include "tt_test.h"

#include <stdint.h>
#include <stdlib.h>

#include "tiltri/world/tt_rng.h"
#include "tiltri/world/tt_sensors.h"

#define GOLDEN UINT64_C(0x9e3779b97f4a7c15)
#define NBIG 1000000L

/* The first outputs of SplitMix64 from state 0, as published with the generator. */
static void test_splitmix64_reference(void)
{
    static const uint64_t ref[4] = {UINT64_C(0xe220a8397b1dcdaf), UINT64_C(0x6e789e6aa1b965f4),
                                    UINT64_C(0x06c45d188009454f), UINT64_C(0xf88bb8a8724c81ec)};
    uint64_t state = 0;
    int i;
    for (i = 0; i < 4; ++i) {
        CHECK(tt_splitmix64(state) == ref[i]);
        state += GOLDEN;
    }
}

/* 10^6 normals: mean and variance within 5 sigma of their sampling error, lag-1 correlation
 * below 3e-3, the tail beyond 3 within 5 sigma of 0.0027; two streams uncorrelated; uniforms
 * inside (0, 1) with mean 1/2. */
static void test_rng_statistics(void)
{
    const double n = (double)NBIG;
    double s = 0, s2 = 0, lag = 0, cross = 0, prev = 0, su = 0, umin = 1, umax = 0, tail = 0, sb = 0, sb2 = 0;
    double mean, var, rho, rho_x, p3, mean_b, var_b;
    long k;
    for (k = 0; k < NBIG; ++k) {
        const double z = tt_rng_normal(12345, 7, (uint64_t)k), w = tt_rng_normal(12345, 8, (uint64_t)k);
        const double u = tt_rng_uniform(99, 1, (uint64_t)k);
        s += z;
        s2 += z * z;
        sb += w;
        sb2 += w * w;
        if (k > 0) lag += z * prev;
        cross += z * w;
        prev = z;
        if (fabs(z) > 3.0) tail += 1.0;
        su += u;
        if (u < umin) umin = u;
        if (u > umax) umax = u;
    }
    mean = s / n;
    var = s2 / n - mean * mean;
    mean_b = sb / n;
    var_b = sb2 / n - mean_b * mean_b;
    rho = (lag / (n - 1) - mean * mean) / var;
    rho_x = (cross / n - mean * mean_b) / sqrt(var * var_b);
    p3 = tail / n;
    printf("rng: mean %.2e (5 sigma %.1e), var %.6f (5 sigma %.1e), lag-1 %.2e, cross-stream %.2e, "
           "P(|z|>3) %.5f (0.00270), uniform mean %.6f in [%.3g, %.6f]\n",
           mean, 5 / sqrt(n), var, 5 * sqrt(2 / n), rho, rho_x, p3, su / n, umin, umax);
    CHECK(fabs(mean) < 5 / sqrt(n));
    CHECK(fabs(var - 1) < 5 * sqrt(2 / n));
    CHECK(fabs(rho) < 3e-3);
    CHECK(fabs(rho_x) < 3e-3);
    CHECK(fabs(p3 - 0.0026998) < 5 * sqrt(0.0026998 / n));
    CHECK(fabs(su / n - 0.5) < 5 * sqrt(1 / (12 * n)));
    CHECK(umin > 0 && umax < 1);
}

/* A pure function of (seed, stream, k): the same arguments give the same bits, the stateful
 * stream gives the same values as the function, however far apart it is started; other seeds,
 * streams or counters give other values. */
static void test_rng_determinism(void)
{
    tt_rng_stream r, t;
    int k, same_seed = 0, same_stream = 0;
    CHECK(tt_rng_u64(1, 2, 3) == tt_rng_u64(1, 2, 3));
    CHECK(tt_rng_normal(1, 2, 3) == tt_rng_normal(1, 2, 3));
    tt_rng_stream_init(&r, 42, 5);
    for (k = 0; k < 1000; ++k) CHECK(tt_rng_next_normal(&r) == tt_rng_normal(42, 5, (uint64_t)k));
    tt_rng_stream_init(&t, 42, 5);
    t.k = 500; /* a chunk started in the middle of the stream */
    for (k = 500; k < 1000; ++k) CHECK(tt_rng_next_normal(&t) == tt_rng_normal(42, 5, (uint64_t)k));
    tt_rng_stream_init(&r, 42, 5);
    for (k = 0; k < 1000; ++k) CHECK(tt_rng_next_uniform(&r) == tt_rng_uniform(42, 5, (uint64_t)k));
    for (k = 0; k < 1000; ++k) {
        same_seed += tt_rng_u64(42, 5, (uint64_t)k) == tt_rng_u64(43, 5, (uint64_t)k);
        same_stream += tt_rng_u64(42, 5, (uint64_t)k) == tt_rng_u64(42, 6, (uint64_t)k);
    }
    CHECK(same_seed == 0 && same_stream == 0);
    CHECK(tt_rng_u64(42, 5, 0) != tt_rng_u64(42, 5, 1));
    CHECK(tt_rng_normal(42, 5, 0) != tt_rng_normal(42, 5, 1));
}

/* The normal from the shared parts (the stream's key, the counter's hash) is tt_rng_normal, bit
 * for bit; the normal k is a function of the value of counter k: its fast path (98.5 % of the
 * draws) is +-m W[i] of that value alone. */
static void test_rng_normal_at(void)
{
    const uint64_t key = tt_rng_key(42, 5);
    uint64_t k;
    for (k = 0; k < 20000; ++k) CHECK(tt_rng_normal_at(key, tt_rng_counter(k)) == tt_rng_normal(42, 5, k));
    CHECK(tt_rng_counter(7) == tt_splitmix64(7));
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The ziggurat's normals, 10^6 of one stream: the Kolmogorov-Smirnov distance to the normal CDF
 * below its 0.1 % critical value 1.95 / sqrt(n); the frequencies of |z| > 1, 2, 3, 4 (the last
 * two in the wedges and the tail beyond R = 3.654) within 5 binomial standard deviations of the
 * exact 2 Phi(-t); the third moment 0 and the fourth 3 within 5 sigma of their sampling error;
 * the six streams of one sensor sample (3 axes x 2 sensors, one shared counter hash) pairwise
 * uncorrelated, and each uncorrelated with its own lag 1, within 5 / sqrt(n). */
static void test_rng_ziggurat(void)
{
    static double z[NBIG];
    static const double t[4] = {1, 2, 3, 4};
    const double n = (double)NBIG;
    double cnt[4] = {0, 0, 0, 0}, m3 = 0, m4 = 0, d = 0, sx[6] = {0}, sxx[6][6] = {{0}}, lag[6] = {0}, prev[6] = {0};
    double worst_x = 0, worst_l = 0;
    uint64_t key[6];
    long k;
    int i, a, b;
    for (a = 0; a < 6; ++a) key[a] = tt_rng_key(3, TT_SENSOR_STREAM(1 + a / 3, a % 3, TT_SENSOR_NOISE));
    for (k = 0; k < NBIG; ++k) {
        const uint64_t ck = tt_rng_counter((uint64_t)k);
        double y[6];
        z[k] = tt_rng_normal(2024, 11, (uint64_t)k);
        for (i = 0; i < 4; ++i) cnt[i] += fabs(z[k]) > t[i];
        m3 += z[k] * z[k] * z[k];
        m4 += z[k] * z[k] * z[k] * z[k];
        for (a = 0; a < 6; ++a) {
            y[a] = tt_rng_normal_at(key[a], ck);
            sx[a] += y[a];
            if (k > 0) lag[a] += y[a] * prev[a];
            for (b = 0; b < a; ++b) sxx[a][b] += y[a] * y[b];
        }
        for (a = 0; a < 6; ++a) prev[a] = y[a];
    }
    qsort(z, NBIG, sizeof z[0], cmp_double);
    for (k = 0; k < NBIG; ++k) {
        const double F = 0.5 * erfc(-z[k] / sqrt(2.0));
        const double lo = F - (double)k / n, hi = (double)(k + 1) / n - F;
        if (lo > d) d = lo;
        if (hi > d) d = hi;
    }
    printf("ziggurat: KS %.2e (< %.2e), skew %.2e, kurtosis %.4f", d, 1.95 / sqrt(n), m3 / n, m4 / n);
    CHECK(d < 1.95 / sqrt(n));
    CHECK(fabs(m3 / n) < 5 * sqrt(15 / n));
    CHECK(fabs(m4 / n - 3) < 5 * sqrt(96 / n));
    for (i = 0; i < 4; ++i) {
        const double pe = erfc(t[i] / sqrt(2.0)), f = cnt[i] / n;
        printf(", P(|z|>%g) %.3e (%.3e)", t[i], f, pe);
        CHECK(fabs(f - pe) < 5 * sqrt(pe * (1 - pe) / n));
    }
    for (a = 0; a < 6; ++a) {
        const double r = lag[a] / (n - 1);
        if (fabs(r) > worst_l) worst_l = fabs(r);
        CHECK(fabs(r) < 5 / sqrt(n));
        CHECK(fabs(sx[a] / n) < 5 / sqrt(n));
        for (b = 0; b < a; ++b) {
            const double c = sxx[a][b] / n;
            if (fabs(c) > worst_x) worst_x = fabs(c);
            CHECK(fabs(c) < 5 / sqrt(n));
        }
    }
    printf("; across 6 streams |rho| <= %.2e, lag-1 |rho| <= %.2e (< %.1e)\n", worst_x, worst_l, 5 / sqrt(n));
}

/* The first normals of a stream, pinned: a change of the generator changes them. The values lie
 * in the rectangles, whose normals use no libm function, so they hold on every platform. */
static void test_rng_reference(void)
{
    static const double ref[4] = {-0x1.feefe7bf5653ep-1, 0x1.0f9fe0560d996p-1, 0x1.06343979e177fp-2, 0x1.371a5a8b2e79dp-1};
    int k;
    for (k = 0; k < 4; ++k) CHECK(tt_rng_normal(1, 8, (uint64_t)k) == ref[k]);
}

static void gyro_only(tt_sensors_params *p, double N, double K)
{
    tt_sensors_ideal(p, 1e-3);
    p->gyro.noise_density = N;
    p->gyro.bias_walk = K;
    p->gyro.seed = 2024;
}

static void truth(tt_sensors_input *in, long k)
{
    const double t = 1e-3 * (double)k;
    in->rate[0] = 0.3 * sin(2.0 * t);
    in->rate[1] = -0.2 + 0.1 * cos(5.0 * t);
    in->rate[2] = 0.05 * t;
    in->specific_force[0] = 0.5 * sin(t);
    in->specific_force[1] = -0.25 * cos(3.0 * t);
    in->specific_force[2] = -9.80665 + 0.1 * sin(7.0 * t);
    in->yaw = 0.5 * t - 1.0;
}

/* 10^6 gyro samples at 1 kHz on a constant rate: the standard deviation of the error per sample
 * is N sqrt(f_s) within 2 %; the overlapping Allan deviation at tau = 1 s (the Allan variance
 * averaged over the three axes, relative spread 1.3 %) is N within 5 %. */
#define AM 1000L /* tau = AM / f_s = 1 s */
static void test_gyro_white_noise(void)
{
    static double theta[3][2 * AM + 1]; /* integrated error of the last 2 AM + 1 samples [rad] */
    const double N = 1e-3, fs = 1000.0, sigma = N * sqrt(fs), tau = (double)AM / fs;
    tt_sensors_params p;
    tt_sensors_state s;
    tt_sensors_input in;
    tt_sensors_output out;
    double s1[3] = {0}, s2[3] = {0}, avar = 0, adev, th[3] = {0};
    long k, terms = 0;
    int a;
    gyro_only(&p, N, 0.0);
    p.gyro.bias[0] = 0.01; /* a constant bias changes neither the standard nor the Allan deviation */
    CHECK(tt_sensors_init(&p, &s) == TT_OK);
    memset(&in, 0, sizeof in);
    in.rate[0] = 0.1; in.rate[1] = -0.2; in.rate[2] = 0.3;
    for (a = 0; a < 3; ++a) theta[a][0] = 0.0;
    for (k = 0; k < NBIG; ++k) {
        const long now = (k + 1) % (2 * AM + 1); /* theta_i lives in slot i % (2 AM + 1) */
        CHECK(tt_sensors_step(&p, &s, &in, &out) == TT_OK);
        for (a = 0; a < 3; ++a) {
            const double e = out.gyro[a] - in.rate[a];
            s1[a] += e;
            s2[a] += e * e;
            th[a] += e / fs;
            theta[a][now] = th[a];
            if (k + 1 >= 2 * AM) { /* theta_{k+1} - 2 theta_{k+1-AM} + theta_{k+1-2 AM} */
                const double d = th[a] - 2 * theta[a][(k + 1 - AM) % (2 * AM + 1)]
                                 + theta[a][(k + 1 - 2 * AM) % (2 * AM + 1)];
                avar += d * d;
                if (a == 0) ++terms;
            }
        }
    }
    for (a = 0; a < 3; ++a) {
        const double mu = s1[a] / (double)NBIG, sd = sqrt(s2[a] / (double)NBIG - mu * mu);
        printf("gyro axis %d: error std %.6e, N sqrt(f_s) %.6e, ratio %.5f\n", a, sd, sigma, sd / sigma);
        CHECK(fabs(sd / sigma - 1) < 0.02);
    }
    CHECK_CLOSE(s1[0] / (double)NBIG, 0.01, 5 * sigma / sqrt((double)NBIG));
    CHECK(terms == NBIG - 2 * AM + 1);
    avar /= 3.0 * 2.0 * tau * tau * (double)terms;
    adev = sqrt(avar);
    printf("gyro Allan deviation at tau = 1 s: %.6e rad/s, N = %.6e, ratio %.5f\n", adev, N, adev / N);
    CHECK(fabs(adev / N - 1) < 0.05);
}

/* Bias random walk only: over 1000 independent seeds the variance of the bias after T seconds
 * is K^2 T within 10 % (T = 0.25 s and 1 s, three axes each: 3000 walks). */
static void test_bias_random_walk(void)
{
    const double K = 2e-3, b0[3] = {0.01, -0.02, 0.0};
    const long n_seeds = 1000, k1 = 250, k2 = 1000; /* samples: T = 0.25 s and 1 s */
    double v1 = 0, v2 = 0, m2 = 0, ratio1, ratio2;
    tt_sensors_params p;
    tt_sensors_state s;
    tt_sensors_input in;
    tt_sensors_output out;
    long i, k;
    int a;
    memset(&in, 0, sizeof in);
    in.rate[0] = 0.25;
    for (i = 0; i < n_seeds; ++i) {
        gyro_only(&p, 0.0, K);
        for (a = 0; a < 3; ++a) p.gyro.bias[a] = b0[a];
        p.gyro.seed = (uint64_t)i + 1000;
        CHECK(tt_sensors_init(&p, &s) == TT_OK);
        for (k = 0; k <= k2; ++k) {
            CHECK(tt_sensors_step(&p, &s, &in, &out) == TT_OK);
            if (k == 0)
                for (a = 0; a < 3; ++a) CHECK_CLOSE(out.gyro[a] - in.rate[a], b0[a], 1e-16); /* b_0 at sample 0 */
            if (k == k1 || k == k2) {
                for (a = 0; a < 3; ++a) {
                    const double b = out.gyro[a] - in.rate[a] - b0[a];
                    if (k == k1) v1 += b * b;
                    else {
                        v2 += b * b;
                        m2 += b;
                    }
                }
            }
        }
    }
    v1 /= 3.0 * (double)n_seeds;
    v2 /= 3.0 * (double)n_seeds;
    m2 /= 3.0 * (double)n_seeds;
    ratio1 = v1 / (K * K * 0.25);
    ratio2 = v2 / (K * K * 1.0);
    printf("bias walk: var after 0.25 s / K^2 T = %.4f, after 1 s / K^2 T = %.4f, mean after 1 s %.2e (K sqrt(T) %.1e)\n",
           ratio1, ratio2, m2, K);
    CHECK(fabs(ratio1 - 1) < 0.10);
    CHECK(fabs(ratio2 - 1) < 0.10);
    CHECK(fabs(m2) < 5 * K / sqrt(3.0 * (double)n_seeds));
}

/* No noise, bias or walk, scale error 0, period 1, delay 0: the input, bit for bit (-0, subnormals and
 * large values included); a noisy gyro leaves the other sensors exact. */
static void test_ideal_bit_identical(void)
{
    static const double vals[] = {0.0, -0.0, 1e-310, -4.9e-324, 1.0 / 3.0, -7.25, 1e300, -123456.789};
    const int nv = (int)(sizeof vals / sizeof vals[0]);
    tt_sensors_params p;
    tt_sensors_state s;
    tt_sensors_input in;
    tt_sensors_output out;
    int k, a, pass;
    for (pass = 0; pass < 2; ++pass) {
        tt_sensors_ideal(&p, 2.5e-3);
        if (pass == 1) p.gyro.noise_density = 1e-2;
        CHECK(tt_sensors_init(&p, &s) == TT_OK);
        for (k = 0; k < 200; ++k) {
            for (a = 0; a < 3; ++a) {
                in.rate[a] = vals[(k + a) % nv];
                in.specific_force[a] = vals[(k + 3 * a + 1) % nv];
            }
            in.yaw = vals[(k + 5) % nv];
            if (k >= 2 * nv) truth(&in, k);
            CHECK(tt_sensors_step(&p, &s, &in, &out) == TT_OK);
            if (pass == 0) CHECK(memcmp(out.gyro, in.rate, sizeof out.gyro) == 0);
            else CHECK(memcmp(out.gyro, in.rate, sizeof out.gyro) != 0);
            CHECK(memcmp(out.accel, in.specific_force, sizeof out.accel) == 0);
            CHECK(memcmp(&out.heading, &in.yaw, sizeof out.heading) == 0);
        }
    }
}

/* A run of n samples of the truth(), outputs to o. */
static void run(const tt_sensors_params *p, long n, tt_sensors_output *o)
{
    tt_sensors_state s;
    tt_sensors_input in;
    long k;
    CHECK(tt_sensors_init(p, &s) == TT_OK);
    for (k = 0; k < n; ++k) {
        truth(&in, k);
        CHECK(tt_sensors_step(p, &s, &in, &o[k]) == TT_OK);
    }
}

static void noisy(tt_sensors_params *p)
{
    int a;
    tt_sensors_ideal(p, 1e-3);
    p->gyro.noise_density = 2e-3;
    p->gyro.bias_walk = 1e-3;
    p->accel.noise_density = 5e-3;
    p->accel.bias_walk = 2e-3;
    p->heading.noise_density = 1e-2;
    p->heading.bias_walk = 1e-3;
    p->heading.bias = 0.05;
    for (a = 0; a < 3; ++a) {
        p->gyro.bias[a] = 0.01 * (a + 1);
        p->accel.bias[a] = -0.1 * (a + 1);
        p->gyro.scale_error[a] = 0.01 * a;
        p->accel.scale_error[a] = -0.02 * a;
    }
    p->gyro.seed = p->accel.seed = p->heading.seed = 77;
}

#define NRUN 400

/* A delay of d samples shifts the output by exactly d samples; before the first measurement
 * comes through, the output is that of sample 0. */
static void test_delay(void)
{
    static tt_sensors_output o0[NRUN], od[NRUN];
    static const int delays[3][3] = {{5, 0, 1}, {TT_SENSOR_MAX_DELAY, 3, 17}, {1, TT_SENSOR_MAX_DELAY, 0}};
    tt_sensors_params p, q;
    int c, k, a;
    noisy(&p);
    run(&p, NRUN, o0);
    for (c = 0; c < 3; ++c) {
        const int dg = delays[c][0], da = delays[c][1], dh = delays[c][2];
        q = p;
        q.gyro.delay = dg;
        q.accel.delay = da;
        q.heading.delay = dh;
        run(&q, NRUN, od);
        for (k = 0; k < NRUN; ++k) {
            const int kg = k >= dg ? k - dg : 0, ka = k >= da ? k - da : 0, kh = k >= dh ? k - dh : 0;
            for (a = 0; a < 3; ++a) {
                CHECK(od[k].gyro[a] == o0[kg].gyro[a]);
                CHECK(od[k].accel[a] == o0[ka].accel[a]);
            }
            CHECK(od[k].heading == o0[kh].heading);
        }
    }
}

/* A sample period of 4 holds each measurement for 4 controller samples (with a delay of 3 on
 * top); the held value is the measurement at its sample with the noise of that sensor sample:
 * y = s x + b + N sqrt(f_s) n_j, n_j = tt_rng_normal(seed, TT_SENSOR_STREAM(stream, axis,
 * TT_SENSOR_NOISE), j). */
static void test_hold(void)
{
    static tt_sensors_output o[NRUN], od[NRUN];
    tt_sensors_params p;
    tt_sensors_input in;
    int k, a, changes = 0;
    tt_sensors_ideal(&p, 1e-3);
    p.gyro.noise_density = 2e-3;
    p.gyro.scale_error[1] = 0.05;
    p.gyro.bias[2] = 0.02;
    p.gyro.period = 4;
    p.gyro.seed = 5;
    p.heading.period = 4;
    run(&p, NRUN, o);
    for (k = 0; k < NRUN; ++k) {
        const int k0 = k - k % 4;
        for (a = 0; a < 3; ++a) CHECK(o[k].gyro[a] == o[k0].gyro[a]);
        CHECK(o[k].heading == o[k0].heading);
        if (k > 0 && k % 4 == 0) changes += o[k].gyro[0] != o[k - 1].gyro[0];
        if (k % 4 == 0) {
            const double sig = p.gyro.noise_density / sqrt(4e-3);
            truth(&in, k);
            for (a = 0; a < 3; ++a) {
                const double n = tt_rng_normal(5, TT_SENSOR_STREAM(1, a, TT_SENSOR_NOISE), (uint64_t)(k / 4));
                const double y = (1.0 + p.gyro.scale_error[a]) * in.rate[a] + p.gyro.bias[a] + sig * n;
                CHECK_CLOSE(o[k].gyro[a], y, 1e-15);
            }
            CHECK(o[k].heading == in.yaw);
        }
        if (k > 0 && k % 4 != 0) CHECK(o[k].accel[0] != o[k - 1].accel[0]); /* period 1: every sample */
    }
    CHECK(changes == NRUN / 4 - 1);
    p.gyro.delay = 3;
    run(&p, NRUN, od);
    for (k = 0; k < NRUN; ++k) CHECK(od[k].gyro[0] == o[k >= 3 ? k - 3 : 0].gyro[0]);
}

/* Same seed: identical runs, also after a reset and from a copy of the state taken mid-run
 * (the noise is a function of the counter only); another seed: different outputs. */
static void test_determinism(void)
{
    static tt_sensors_output a[NRUN], b[NRUN];
    tt_sensors_params p;
    tt_sensors_state s, c;
    tt_sensors_input in;
    tt_sensors_output x, y;
    int k, differ = 0;
    noisy(&p);
    run(&p, NRUN, a);
    run(&p, NRUN, b);
    CHECK(memcmp(a, b, sizeof a) == 0);
    CHECK(tt_sensors_init(&p, &s) == TT_OK);
    c = s;
    for (k = 0; k < NRUN; ++k) {
        truth(&in, k);
        if (k == NRUN / 2) c = s;
        CHECK(tt_sensors_step(&p, &s, &in, &x) == TT_OK);
        CHECK(memcmp(&x, &a[k], sizeof x) == 0);
    }
    for (k = NRUN / 2; k < NRUN; ++k) {
        truth(&in, k);
        CHECK(tt_sensors_step(&p, &c, &in, &y) == TT_OK);
        CHECK(memcmp(&y, &a[k], sizeof y) == 0);
    }
    /* a copy taken after an even sample holds the second normals of its pairs; one whose kept
     * draws are gone (as after other params) draws them again: the same values either way */
    CHECK(tt_sensors_init(&p, &s) == TT_OK);
    for (k = 0; k < NRUN; ++k) {
        truth(&in, k);
        if (k == NRUN / 2 + 1) {
            c = s;
            memset(c.draws, 0, sizeof c.draws);
        }
        CHECK(tt_sensors_step(&p, &s, &in, &x) == TT_OK);
        if (k > NRUN / 2) {
            CHECK(tt_sensors_step(&p, &c, &in, &y) == TT_OK);
            CHECK(memcmp(&x, &a[k], sizeof x) == 0 && memcmp(&y, &a[k], sizeof y) == 0);
        }
    }
    tt_sensors_reset(&p, &s);
    truth(&in, 0);
    CHECK(tt_sensors_step(&p, &s, &in, &x) == TT_OK && memcmp(&x, &a[0], sizeof x) == 0);
    p.accel.seed = 78;
    run(&p, NRUN, b);
    for (k = 0; k < NRUN; ++k) {
        CHECK(memcmp(b[k].gyro, a[k].gyro, sizeof b[k].gyro) == 0); /* the gyro keeps its seed */
        differ += b[k].accel[0] != a[k].accel[0] && b[k].accel[1] != a[k].accel[1];
        CHECK(b[k].heading == a[k].heading);
    }
    CHECK(differ == NRUN);
}

/* Each bad member is rejected with its name; init refuses the same; a step with a period or
 * delay out of range returns TT_ERR_PARAM. */
static void test_bad_params(void)
{
    tt_sensors_params p, q;
    tt_sensors_state s;
    tt_sensors_input in;
    tt_sensors_output out;
    const char *field = 0;
    int i;
    enum { NCASE = 25 };
    noisy(&p);
    CHECK(tt_sensors_check(&p, &field) == TT_OK);
    CHECK(tt_sensors_check(0, &field) == TT_ERR_NULL);
    for (i = 0; i < NCASE; ++i) {
        const char *want = 0;
        q = p;
        switch (i) {
        case 0: q.dt = 0.0; want = "dt"; break;
        case 1: q.dt = (double)NAN; want = "dt"; break;
        case 2: q.gyro.noise_density = -1e-3; want = "gyro.noise_density"; break;
        case 3: q.gyro.bias[1] = (double)NAN; want = "gyro.bias"; break;
        case 4: q.gyro.bias_walk = (double)INFINITY; want = "gyro.bias_walk"; break;
        case 5: q.gyro.scale_error[2] = -1.0; want = "gyro.scale_error"; break;
        case 6: q.gyro.period = 0; want = "gyro.period"; break;
        case 7: q.gyro.delay = TT_SENSOR_MAX_DELAY + 1; want = "gyro.delay"; break;
        case 8: q.gyro.delay = -1; want = "gyro.delay"; break;
        case 9: q.gyro.stream = TT_SENSOR_STREAM_MAX; want = "gyro.stream"; break;
        case 10: q.accel.noise_density = (double)NAN; want = "accel.noise_density"; break;
        case 11: q.accel.bias[0] = -(double)INFINITY; want = "accel.bias"; break;
        case 12: q.accel.bias_walk = -1.0; want = "accel.bias_walk"; break;
        case 13: q.accel.scale_error[0] = -2.0; want = "accel.scale_error"; break;
        case 14: q.accel.period = -3; want = "accel.period"; break;
        case 15: q.accel.delay = 100; want = "accel.delay"; break;
        case 16: q.accel.stream = q.gyro.stream; want = "accel.stream"; break;
        case 17: q.heading.noise_density = -0.5; want = "heading.noise_density"; break;
        case 18: q.heading.bias = (double)NAN; want = "heading.bias"; break;
        case 19: q.heading.bias_walk = (double)NAN; want = "heading.bias_walk"; break;
        case 20: q.heading.period = 0; want = "heading.period"; break;
        case 21: q.heading.delay = TT_SENSOR_MAX_DELAY + 1; want = "heading.delay"; break;
        case 22: q.heading.stream = q.accel.stream; want = "heading.stream"; break;
        case 23: q.dt = 1e-300; q.gyro.noise_density = 1e200; want = "gyro.noise_density"; break;
        default: q.heading.stream = ~UINT64_C(0); want = "heading.stream"; break;
        }
        field = 0;
        CHECK(tt_sensors_check(&q, &field) == TT_ERR_PARAM);
        CHECK(field != 0 && strcmp(field, want) == 0);
        if (field && strcmp(field, want) != 0) fprintf(stderr, "case %d: %s, not %s\n", i, field, want);
        CHECK(tt_sensors_init(&q, &s) == TT_ERR_PARAM);
    }
    q = p; /* the same stream under another seed is another stream */
    q.accel.stream = q.gyro.stream;
    q.accel.seed = q.gyro.seed + 1;
    CHECK(tt_sensors_check(&q, 0) == TT_OK);
    q.gyro.delay = TT_SENSOR_MAX_DELAY;
    CHECK(tt_sensors_check(&q, 0) == TT_OK);
    /* a step with unvalidated params out of range */
    CHECK(tt_sensors_init(&p, &s) == TT_OK);
    truth(&in, 0);
    q = p;
    q.heading.delay = TT_SENSOR_MAX_DELAY + 1;
    CHECK(tt_sensors_step(&q, &s, &in, &out) == TT_ERR_PARAM && s.k == 0);
    q = p;
    q.accel.period = 0;
    CHECK(tt_sensors_step(&q, &s, &in, &out) == TT_ERR_PARAM && s.k == 0);
    CHECK(tt_sensors_step(&p, &s, &in, 0) == TT_ERR_NULL && s.k == 0);
    CHECK(tt_sensors_init(&p, 0) == TT_ERR_NULL);
}

/* A NaN or Inf in any input leaves the state untouched and returns the last output; so does an
 * overflowing measurement. */
static void test_nonfinite_input(void)
{
    tt_sensors_params p;
    tt_sensors_state s, before;
    tt_sensors_input in, bad;
    tt_sensors_output out, last;
    int k, c;
    noisy(&p);
    p.gyro.period = 3;
    p.accel.delay = 4;
    p.accel.scale_error[0] = 1.0;
    CHECK(tt_sensors_init(&p, &s) == TT_OK);
    for (k = 0; k < 10; ++k) {
        truth(&in, k);
        CHECK(tt_sensors_step(&p, &s, &in, &last) == TT_OK);
    }
    truth(&in, 10);
    for (c = 0; c < 2 * TT_SENSORS_NCH; ++c) {
        const double v = c < TT_SENSORS_NCH ? (double)NAN : -(double)INFINITY;
        const int ch = c % TT_SENSORS_NCH;
        bad = in;
        if (ch < 3) bad.rate[ch] = v;
        else if (ch < 6) bad.specific_force[ch - 3] = v;
        else bad.yaw = v;
        before = s;
        memset(&out, 0, sizeof out);
        CHECK(tt_sensors_step(&p, &s, &bad, &out) == TT_ERR_INPUT_NONFINITE);
        CHECK(memcmp(&s, &before, sizeof s) == 0);
        CHECK(memcmp(&out, &last, sizeof out) == 0);
    }
    bad = in;
    bad.specific_force[0] = -1e308; /* times a scale of 2 */
    before = s;
    CHECK(tt_sensors_step(&p, &s, &bad, &out) == TT_ERR_OUTPUT_NONFINITE);
    CHECK(memcmp(&s, &before, sizeof s) == 0 && memcmp(&out, &last, sizeof out) == 0);
    CHECK(tt_sensors_step(&p, &s, &in, &out) == TT_OK && s.k == 11); /* and it goes on */
}

int main(void)
{
    test_splitmix64_reference();
    test_rng_statistics();
    test_rng_determinism();
    test_rng_normal_at();
    test_rng_ziggurat();
    test_rng_reference();
    test_gyro_white_noise();
    test_bias_random_walk();
    test_ideal_bit_identical();
    test_delay();
    test_hold();
    test_determinism();
    test_bad_params();
    test_nonfinite_input();
    TEST_MAIN_END();
}

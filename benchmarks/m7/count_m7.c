/*
 * count_m7.c - instructions that the Cortex-M7 object code of the navigation filter (tt_eskf.h) and of
 * the RASTC law (tt_rastc.h) executes, on QEMU's mps2-an500 (Cortex-M7), linked against `make
 * embedded`'s build/embedded/libtiltri_ctrl_m7.a (and the toolchain's newlib libm and libc: sinf,
 * atan2f, memcpy, ... are counted as the calls execute them). Run by benchmarks/count_m7.py, which reads
 * the lines this program prints (semihosting) and checks them.
 *
 * The count. QEMU runs with -icount shift=0: its virtual clock advances by exactly 1 ns per guest
 * instruction, and a device read sees the clock of the instruction that reads it. The CMSDK APB timer
 * 0 (0x40000000) counts down at the board's 25 MHz: one tick per P = 40 instructions (P is measured at
 * start, below). A call is counted by a loop of P + 1 passes, each pass reading the timer, restoring
 * what the call changes (setup) and making the call; P passes of L instructions each are P L ns, so the
 * timer moves by exactly L ticks from the first reading to the last, whatever its phase: the reading
 * is L instructions, not L to within a tick. The call's count is L minus the L of the same loop with an
 * empty function (bx lr): its caller's argument set-up and status check, the call and everything it
 * executes. Every pass of a count must take the same ticks to within one (else `uneven` counts it:
 * the call did not repeat itself).
 *
 * The checks it prints for count_m7.py: calibration (m7_spin(n) counts 2 n and m7_nops37 37, calib.S);
 * a straight run of each measured sequence, timed once with the real calls and once with every call
 * replaced by the empty function, whose difference must equal the sum of the per-call counts to within
 * two ticks (the straight run's two readings); the state after the straight run equal, byte for byte,
 * to the state after the counted one (the counted calls followed the filter's own trajectory).
 *
 * The navigation sequence (the flight stack's, tt_vehicle_fcs.h): IMU at 1 kHz, the filter every 4th
 * sample on their mean (250 Hz, dt = 4 ms), GNSS position + velocity at 10 Hz with a delay of 28 filter
 * samples (the u-blox M8 preset's 110 ms), barometer at 50 Hz delayed 3 (10 ms), magnetometer heading at
 * 50 Hz delayed 1 (2 ms), the filter's horizon D = 28; every other parameter is its table's default
 * (TT_TABLE_tt_eskf_params). A filter step is what the stack calls: tt_eskf_predict and
 * tt_eskf_output_get, then the measurements that arrived (tt_eskf_fuse_*) and, after any, the output
 * again. The truth is a smooth flight (an 8 m circle at 1.6 m/s, roll and pitch within 6 deg, a 0.25
 * rad/s turn), the sensors add the table's noises and constant IMU biases. 1 s runs uncounted, then
 * 10 s are counted. The sensors' phases put each fusion on a step of its own; a second run puts the
 * baro and mag fusions on the GNSS step (the worst single step).
 */
#include <stdint.h>
#include <string.h>

#include "m7.h"
#include "paper_params.h"
#include "tiltri/flight/tt_eskf.h"
#include "tiltri/flight/tt_rastc.h"

/* ---- output: one line at a time by semihosting ---- */

static char line[200];
static int len;

static void put_s(const char *s)
{
    while (*s && len < (int)sizeof line - 2) line[len++] = *s++;
}

static void put_u(uint64_t v)
{
    char b[24];
    int i = 0;
    do {
        b[i++] = (char)('0' + (int)(v % 10));
        v /= 10;
    } while (v);
    while (i && len < (int)sizeof line - 2) line[len++] = b[--i];
}

static void put_field_u(uint64_t v)
{
    put_s(" ");
    put_u(v);
}

static void end_line(void)
{
    line[len++] = '\n';
    line[len] = 0;
    m7_puts(line);
    len = 0;
}

/* ---- the timer and the count ---- */

#define TIMER ((volatile uint32_t *)0x40000000u) /* CMSDK APB timer 0: CTRL, VALUE, RELOAD */
#define MAXREPS 256

typedef void (*m7_fn)(void *ctx);

static uint32_t reps;            /* P: instructions per timer tick, and the passes of a count */
static unsigned long uneven;     /* counts with a pass that took another number of ticks */
static unsigned long bad_status; /* filter or law calls that did not return TT_OK */

/* The loops that a count compares (one with the call, one with m7_empty) must be the same code but
 * for the function they call: none of them is inlined or specialised for a constant function. */
#define ONE_LOOP __attribute__((noinline, noclone))

/* reps + 1 passes of setup(ctx); fn(ctx), one timer reading at the top of each: the ticks from the
 * first reading to the last, which are the instructions of one pass (the timer counts down) */
static ONE_LOOP uint32_t loop_count(m7_fn setup, m7_fn fn, void *ctx)
{
    uint32_t t[MAXREPS + 1], total, i;
    for (i = 0; i <= reps; ++i) {
        t[i] = TIMER[1];
        setup(ctx);
        fn(ctx);
    }
    total = t[0] - t[reps];
    for (i = 0; i < reps; ++i) {
        const uint32_t d = t[i] - t[i + 1]; /* one pass: floor or ceil of total / reps ticks */
        if (d * reps + reps <= total || d * reps >= total + reps) ++uneven;
    }
    return total;
}

/* instructions of fn(ctx) beyond the empty function, setup run before each pass (base: the count of
 * the same loop with m7_empty, from base_of) */
static uint32_t base_of(m7_fn setup, void *ctx) { return loop_count(setup, m7_empty, ctx); }

static uint32_t count_call(m7_fn setup, m7_fn fn, void *ctx, uint32_t base)
{
    return loop_count(setup, fn, ctx) - base;
}

/* ---- tallies: count, sum, min and max of the counts of one kind of call ---- */

typedef struct {
    char name[48];
    unsigned long n;
    uint64_t sum;
    uint32_t min, max;
} tally;

#define NTALLY 40
static tally tallies[NTALLY];
static int ntallies;

static void tally_add(const char *name, uint32_t c)
{
    int i;
    for (i = 0; i < ntallies && strcmp(tallies[i].name, name) != 0; ++i) {
    }
    if (i == ntallies) {
        if (ntallies == NTALLY) return;
        ++ntallies;
        memset(&tallies[i], 0, sizeof tallies[i]);
        strncpy(tallies[i].name, name, sizeof tallies[i].name - 1);
        tallies[i].min = UINT32_MAX;
    }
    ++tallies[i].n;
    tallies[i].sum += c;
    if (c < tallies[i].min) tallies[i].min = c;
    if (c > tallies[i].max) tallies[i].max = c;
}

/* row SEQ NAME N SUM MIN MAX, one per tally; then the tallies are cleared */
static void tally_print(const char *seq)
{
    int i;
    for (i = 0; i < ntallies; ++i) {
        put_s("row ");
        put_s(seq);
        put_s(" ");
        put_s(tallies[i].name);
        put_field_u(tallies[i].n);
        put_field_u(tallies[i].sum);
        put_field_u(tallies[i].min);
        put_field_u(tallies[i].max);
        end_line();
    }
    ntallies = 0;
}

/* ---- calibration ---- */

static int calibrate(void)
{
    static const uint32_t spins[] = {1, 2, 3, 5, 7, 13, 39, 40, 41, 97, 1000, 4099};
    uint32_t a, b, single, base;
    unsigned i;
    TIMER[0] = 0;
    TIMER[2] = 0xFFFFFFFFu;
    TIMER[1] = 0xFFFFFFFFu;
    TIMER[0] = 1; /* enable */
    a = TIMER[1];
    m7_spin((void *)(uintptr_t)1000000u); /* 2,000,001 instructions */
    b = TIMER[1];
    single = a - b;
    if (single == 0) {
        put_s("error the timer does not run");
        end_line();
        return 1;
    }
    reps = (2000000u + single / 2) / single;
    put_s("period");
    put_field_u(reps);
    put_field_u(single);
    end_line();
    if (reps < 1 || reps > MAXREPS) {
        put_s("error instructions per tick outside [1, 256]");
        end_line();
        return 1;
    }
    base = base_of(m7_empty, 0);
    for (i = 0; i < sizeof spins / sizeof spins[0]; ++i) {
        put_s("cal spin");
        put_field_u(spins[i]);
        put_field_u(count_call(m7_empty, m7_spin, (void *)(uintptr_t)spins[i], base));
        put_field_u(2 * spins[i]);
        end_line();
    }
    put_s("cal nops37 37");
    put_field_u(count_call(m7_empty, m7_nops37, 0, base));
    put_field_u(37);
    end_line();
    return 0;
}

/* ---- the navigation filter ---- */

/* tt_eskf_params from its table's defaults: one value for every element, or one per element */
#define DEFAULT_S(type, name, n0, n1, def) p->name = (type)((const double[]){TT_LIST def})[0];
#define DEFAULT_V(type, name, n0, n1, def)                                                                     \
    {                                                                                                          \
        const double d_[] = {TT_LIST def};                                                                     \
        int i_;                                                                                                \
        for (i_ = 0; i_ < (n0); ++i_) p->name[i_] = (type)d_[sizeof d_ / sizeof d_[0] == 1 ? 0 : i_];         \
    }
#define DEFAULT_A(type, name, n0, n1, def)                                                                     \
    {                                                                                                          \
        const double d_[] = {TT_LIST def};                                                                     \
        int i_, j_;                                                                                            \
        for (i_ = 0; i_ < (n0); ++i_)                                                                          \
            for (j_ = 0; j_ < (n1); ++j_)                                                                      \
                p->name[i_][j_] = (type)d_[sizeof d_ / sizeof d_[0] == 1 ? 0 : i_ * (n1) + j_];                \
    }
#define DEFAULT_P(shape, type, name, n0, n1, unit, def, lo, hi, ends, key, doc) DEFAULT_##shape(type, name, n0, n1, def)
#define DEFAULT_M(shape, type, name, n0, n1, unit, doc)

static void eskf_defaults(tt_eskf_params *p)
{
    memset(p, 0, sizeof *p);
    TT_TABLE_tt_eskf_params(DEFAULT_P, DEFAULT_M)
}

#define IMU_DT 1e-3   /* s, 1 kHz */
#define DECIM 4       /* IMU samples per filter step (nav_decimation) */
#define WARM 250      /* filter steps run before counting (1 s) */
#define STEPS 2500    /* filter steps counted (10 s) */
#define STEPS_COINCIDENT 250
#define G0 9.80665

enum { CALL_PREDICT, CALL_OUTPUT, CALL_GNSS, CALL_BARO, CALL_MAG, NCALLS };
static const char *const call_names[NCALLS] = {"tt_eskf_predict", "tt_eskf_output_get", "tt_eskf_fuse_gnss",
                                               "tt_eskf_fuse_baro", "tt_eskf_fuse_mag_yaw"};
enum { DUE_GNSS = 1, DUE_BARO = 2, DUE_MAG = 4 };

/* the inputs of one filter step: the mean of its 4 IMU samples, and each sensor's reading of it */
typedef struct {
    tt_real imu[6]; /* gyro [rad/s], accel [m/s^2] */
    tt_real gnss[6];
    tt_real baro, mag;
} nav_input;

/* which step each sensor arrives on: GNSS every 25 steps (10 Hz), baro and mag every 5 (50 Hz) at
 * their phases; delays in filter samples */
typedef struct {
    int gnss_every, baro_every, baro_phase, mag_every, mag_phase;
    int d_gnss, d_baro, d_mag;
} schedule;

typedef struct {
    const tt_eskf_params *p;
    tt_eskf_state *s, *saved;
    tt_eskf_output *out;
    const nav_input *in;
    const schedule *sc;
    tt_real dt;
} nav_ctx;

static nav_input seq[WARM + STEPS + 1];
static tt_eskf_state nav_s, nav_saved, nav_start, nav_after;
static tt_eskf_output nav_out;

static uint64_t rng = 0x9E3779B97F4A7C15ull;

static double urand(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return ((double)(rng >> 11) + 0.5) / 9007199254740992.0;
}

static double nrand(void) /* about N(0, 1): Irwin-Hall, 12 uniforms */
{
    double s = 0;
    int i;
    for (i = 0; i < 12; ++i) s += urand();
    return s - 6;
}

/* the truth at t [s]: Euler angles Z, body rate w, NED position and velocity, specific force f */
static void truth(double t, double Z[3], double w[3], double pos[3], double vel[3], double f[3])
{
    const double ph = 0.1 * sin(0.7 * t), th = 0.08 * sin(0.5 * t + 1), ps = 0.3 + 0.25 * t;
    const double dph = 0.07 * cos(0.7 * t), dth = 0.04 * cos(0.5 * t + 1), dps = 0.25;
    const double a[3] = {-0.32 * sin(0.2 * t), 0.32 * cos(0.2 * t), 0.045 * sin(0.3 * t)};
    const double sph = sin(ph), cph = cos(ph), sth = sin(th), cth = cos(th), sps = sin(ps), cps = cos(ps);
    const double R[3][3] = {{cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps},
                            {cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps},
                            {-sth, sph * cth, cph * cth}};
    const double ag[3] = {a[0], a[1], a[2] - G0};
    int i;
    Z[0] = ph;
    Z[1] = th;
    Z[2] = ps;
    w[0] = dph - sth * dps;
    w[1] = cph * dth + sph * cth * dps;
    w[2] = -sph * dth + cph * cth * dps;
    pos[0] = 8 * sin(0.2 * t);
    pos[1] = 8 * (1 - cos(0.2 * t));
    pos[2] = -10 - 0.5 * sin(0.3 * t);
    vel[0] = 1.6 * cos(0.2 * t);
    vel[1] = 1.6 * sin(0.2 * t);
    vel[2] = -0.15 * cos(0.3 * t);
    for (i = 0; i < 3; ++i) f[i] = R[0][i] * ag[0] + R[1][i] * ag[1] + R[2][i] * ag[2];
}

static void quat_of_euler(const double Z[3], tt_real q[4])
{
    const double cr = cos(Z[0] / 2), sr = sin(Z[0] / 2), cp = cos(Z[1] / 2), sp = sin(Z[1] / 2),
                 cy = cos(Z[2] / 2), sy = sin(Z[2] / 2);
    q[0] = (tt_real)(cr * cp * cy + sr * sp * sy);
    q[1] = (tt_real)(sr * cp * cy - cr * sp * sy);
    q[2] = (tt_real)(cr * sp * cy + sr * cp * sy);
    q[3] = (tt_real)(cr * cp * sy - sr * sp * cy);
}

/* the inputs of steps 1 .. n (step k's newest IMU sample is at k 4 ms) */
static void make_sequence(const tt_eskf_params *p, const schedule *sc, int n)
{
    static const double bg[3] = {0.002, -0.001, 0.0015}, ba[3] = {0.05, -0.03, 0.08};
    const double sg = (double)p->gyro_noise / sqrt(IMU_DT), sa = (double)p->accel_noise / sqrt(IMU_DT);
    const double T = DECIM * IMU_DT;
    double Z[3], w[3], pos[3], vel[3], f[3];
    int k, j, i;
    for (k = 1; k <= n; ++k) {
        nav_input *in = &seq[k];
        double m[6] = {0, 0, 0, 0, 0, 0};
        for (j = 0; j < DECIM; ++j) {
            truth(((k - 1) * DECIM + j + 0.5) * IMU_DT, Z, w, pos, vel, f);
            for (i = 0; i < 3; ++i) {
                m[i] += w[i] + bg[i] + sg * nrand();
                m[3 + i] += f[i] + ba[i] + sa * nrand();
            }
        }
        for (i = 0; i < 6; ++i) in->imu[i] = (tt_real)(m[i] / DECIM);
        truth((k - sc->d_gnss) * T, Z, w, pos, vel, f);
        for (i = 0; i < 3; ++i) {
            in->gnss[i] = (tt_real)(pos[i] + (double)p->gnss_pos * nrand());
            in->gnss[3 + i] = (tt_real)(vel[i] + (double)p->gnss_vel * nrand());
        }
        truth((k - sc->d_baro) * T, Z, w, pos, vel, f);
        in->baro = (tt_real)(-pos[2] + (double)p->baro * nrand());
        truth((k - sc->d_mag) * T, Z, w, pos, vel, f);
        Z[2] += (double)p->mag_yaw * nrand();
        in->mag = (tt_real)atan2(sin(Z[2]), cos(Z[2]));
    }
}

static void call_predict(void *v)
{
    nav_ctx *c = v;
    bad_status += tt_eskf_predict(c->p, c->s, c->in->imu, c->in->imu + 3, c->dt) != TT_OK;
}

static void call_output(void *v)
{
    nav_ctx *c = v;
    tt_eskf_output_get(c->p, c->s, c->out);
}

static void call_gnss(void *v)
{
    nav_ctx *c = v;
    bad_status += tt_eskf_fuse_gnss(c->p, c->s, c->in->gnss, c->in->gnss + 3, c->sc->d_gnss) != TT_OK;
}

static void call_baro(void *v)
{
    nav_ctx *c = v;
    bad_status += tt_eskf_fuse_baro(c->p, c->s, c->in->baro, c->sc->d_baro) != TT_OK;
}

static void call_mag(void *v)
{
    nav_ctx *c = v;
    bad_status += tt_eskf_fuse_mag_yaw(c->p, c->s, c->in->mag, c->sc->d_mag) != TT_OK;
}

static void restore_nav(void *v)
{
    nav_ctx *c = v;
    memcpy(c->s, c->saved, sizeof *c->s);
}

static const m7_fn nav_real[NCALLS] = {call_predict, call_output, call_gnss, call_baro, call_mag};
static const m7_fn nav_empty[NCALLS] = {m7_empty, m7_empty, m7_empty, m7_empty, m7_empty};

static int due(const schedule *sc, int k)
{
    return (k % sc->gnss_every == 0 ? DUE_GNSS : 0) | (k % sc->baro_every == sc->baro_phase ? DUE_BARO : 0)
           | (k % sc->mag_every == sc->mag_phase ? DUE_MAG : 0);
}

/* steps k0 .. k1 straight, every call through fn (the filter's, or the empty one's) */
static ONE_LOOP void nav_run(nav_ctx *c, int k0, int k1, const m7_fn fn[NCALLS])
{
    int k;
    for (k = k0; k <= k1; ++k) {
        const int d = due(c->sc, k);
        c->in = &seq[k];
        fn[CALL_PREDICT](c);
        fn[CALL_OUTPUT](c);
        if (d & DUE_GNSS) fn[CALL_GNSS](c);
        if (d & DUE_BARO) fn[CALL_BARO](c);
        if (d & DUE_MAG) fn[CALL_MAG](c);
        if (d) fn[CALL_OUTPUT](c);
    }
}

/* the sensors (GNSS: kinds 0, 1; baro: 2; mag: 3; any further kind by its index) whose fused or
 * rejected counters moved from before to the state now, as "[gnss+baro]" ("" when none) */
#define LABEL 64
static void moved(const int before[TT_ESKF_KINDS], const tt_eskf_state *s, char buf[LABEL])
{
    static const char *const names[] = {"gnss", "gnss", "baro", "mag"};
    int k, n = 0;
    buf[0] = 0;
    for (k = 0; k < TT_ESKF_KINDS; ++k) {
        char other[8] = "kind";
        const char *name = names[k < 4 ? k : 0];
        if (s->fused[k] + s->rejected[k] == before[k]) continue;
        if (k == 1 && s->fused[0] + s->rejected[0] != before[0]) continue; /* GNSS named once */
        if (k >= 4) {
            other[4] = (char)('0' + k % 10);
            other[5] = 0;
            name = other;
        }
        if (strlen(buf) + strlen(name) + 3 > LABEL) break;
        strcat(buf, n++ ? "+" : "[");
        strcat(buf, name);
    }
    if (n) strcat(buf, "]");
}

static void snapshot(const tt_eskf_state *s, int before[TT_ESKF_KINDS])
{
    int k;
    for (k = 0; k < TT_ESKF_KINDS; ++k) before[k] = s->fused[k] + s->rejected[k];
}

/* one call counted: the state saved, the count taken restoring it before each pass (the state then
 * is the call's result), tallied under the call's name and the sensors it fused */
static uint32_t nav_count(nav_ctx *c, int call, uint32_t base, char *fusions)
{
    int before[TT_ESKF_KINDS];
    char label[2 * LABEL], what[LABEL];
    uint32_t n;
    snapshot(c->s, before);
    memcpy(c->saved, c->s, sizeof *c->s);
    n = count_call(restore_nav, nav_real[call], c, base);
    moved(before, c->s, what);
    label[0] = 0;
    strcat(label, call_names[call]);
    strcat(label, what);
    tally_add(label, n);
    if (what[0] && strlen(fusions) + strlen(what) < LABEL) { /* the step's fusions, for its label */
        size_t f = strlen(fusions);
        const size_t w = strlen(what) - 2; /* without the brackets */
        if (f) fusions[f++] = '+';
        memcpy(fusions + f, what + 1, w);
        fusions[f + w] = 0;
    }
    return n;
}

/* steps k0 .. k1, every call counted; tallies per call and per step; the total returned */
static uint64_t nav_counted(nav_ctx *c, int k0, int k1, const char *seqname)
{
    uint32_t base;
    uint64_t total = 0;
    uint32_t worst = 0;
    int k, worst_k = 0;
    char worst_label[2 * LABEL] = "";
    memcpy(c->saved, c->s, sizeof *c->s); /* the base's passes restore it */
    base = base_of(restore_nav, c);
    for (k = k0; k <= k1; ++k) {
        const int d = due(c->sc, k);
        char fusions[LABEL] = "", label[2 * LABEL] = "step[";
        uint32_t n = 0;
        c->in = &seq[k];
        n += nav_count(c, CALL_PREDICT, base, fusions);
        n += nav_count(c, CALL_OUTPUT, base, fusions);
        if (d & DUE_GNSS) n += nav_count(c, CALL_GNSS, base, fusions);
        if (d & DUE_BARO) n += nav_count(c, CALL_BARO, base, fusions);
        if (d & DUE_MAG) n += nav_count(c, CALL_MAG, base, fusions);
        if (d) n += nav_count(c, CALL_OUTPUT, base, fusions);
        strcat(label, fusions[0] ? fusions : "none");
        strcat(label, "]");
        tally_add(label, n);
        tally_add("step", n);
        total += n;
        if (n > worst) {
            worst = n;
            worst_k = k;
            strcpy(worst_label, label);
        }
    }
    put_s("worst ");
    put_s(seqname);
    put_field_u((uint64_t)worst_k);
    put_field_u(worst);
    put_s(" ");
    put_s(worst_label);
    end_line();
    return total;
}

static int nav_sequence(const char *name, const schedule *sc, int steps, int straight)
{
    static tt_eskf_params p;
    nav_ctx c;
    double Z[3], w[3], pos[3], vel[3], f[3];
    tt_real q0[4], p0[3], v0[3];
    int i, k;
    uint64_t total;
    eskf_defaults(&p);
    p.delay = sc->d_gnss;
    rng = 0x9E3779B97F4A7C15ull;
    make_sequence(&p, sc, WARM + steps);
    truth(0, Z, w, pos, vel, f);
    quat_of_euler(Z, q0);
    for (i = 0; i < 3; ++i) {
        p0[i] = (tt_real)pos[i];
        v0[i] = (tt_real)vel[i];
    }
    if (tt_eskf_init(&p, &nav_s, q0, p0, v0) != TT_OK) {
        put_s("error tt_eskf_init refused the table's defaults");
        end_line();
        return 1;
    }
    c.p = &p;
    c.s = &nav_s;
    c.saved = &nav_saved;
    c.out = &nav_out;
    c.sc = sc;
    c.dt = (tt_real)(DECIM * IMU_DT);
    put_s("schedule ");
    put_s(name);
    put_field_u((uint64_t)sc->gnss_every);
    put_field_u((uint64_t)sc->d_gnss);
    put_field_u((uint64_t)sc->baro_every);
    put_field_u((uint64_t)sc->d_baro);
    put_field_u((uint64_t)sc->mag_every);
    put_field_u((uint64_t)sc->d_mag);
    put_field_u(DECIM);
    end_line();
    nav_run(&c, 1, WARM, nav_real);
    memcpy(&nav_start, &nav_s, sizeof nav_s);
    total = nav_counted(&c, WARM + 1, WARM + steps, name);
    tally_print(name);
    put_s("total ");
    put_s(name);
    put_field_u((uint64_t)steps);
    put_field_u((uint64_t)steps * DECIM);
    put_field_u(total);
    end_line();
    for (k = 0; k < TT_ESKF_KINDS; ++k) {
        put_s("kind ");
        put_s(name);
        put_field_u((uint64_t)k);
        put_field_u((uint64_t)(nav_s.fused[k] - nav_start.fused[k]));
        put_field_u((uint64_t)(nav_s.rejected[k] - nav_start.rejected[k]));
        put_field_u((uint64_t)(nav_s.dropped[k] - nav_start.dropped[k]));
        end_line();
    }
    if (straight) { /* the same steps straight, with the filter's calls and with empty ones */
        uint32_t a, b, ta, tb;
        memcpy(&nav_after, &nav_s, sizeof nav_s);
        memcpy(&nav_s, &nav_start, sizeof nav_s);
        a = TIMER[1];
        nav_run(&c, WARM + 1, WARM + steps, nav_real);
        b = TIMER[1];
        ta = a - b;
        a = TIMER[1];
        nav_run(&c, WARM + 1, WARM + steps, nav_empty);
        b = TIMER[1];
        tb = a - b;
        put_s("straight ");
        put_s(name);
        put_field_u(ta);
        put_field_u(tb);
        put_field_u(memcmp(&nav_s, &nav_after, sizeof nav_s) == 0);
        end_line();
    }
    return 0;
}

/* ---- the RASTC law ---- */

#define RASTC_STEPS 1000

typedef struct {
    const tt_rastc_params *p;
    tt_rastc_state *s, *saved;
    const tt_meas *m;
    const tt_ref *ref;
    tt_output *out;
} rastc_ctx;

static tt_meas rastc_in[RASTC_STEPS];

static void call_rastc(void *v)
{
    rastc_ctx *c = v;
    bad_status += tt_rastc_step(c->p, c->s, c->m, c->ref, TT_R(1e-3), c->out) != TT_OK;
}

static void restore_rastc(void *v)
{
    rastc_ctx *c = v;
    memcpy(c->s, c->saved, sizeof *c->s);
}

static ONE_LOOP void rastc_run(rastc_ctx *c, m7_fn fn)
{
    int k;
    for (k = 0; k < RASTC_STEPS; ++k) {
        c->m = &rastc_in[k];
        fn(c);
    }
}

/* the paper's RASTC (paper_params.h) on bench_step.c's inputs: a smooth flight, attitude within
 * 0.05 rad, rates within 0.8 rad/s, zero command, 1 kHz */
static int rastc_sequence(void)
{
    static tt_rastc_params p;
    static tt_rastc_state s, saved, start, after;
    tt_ref ref;
    tt_output out;
    rastc_ctx c;
    uint64_t total = 0;
    uint32_t base, a, b, ta, tb;
    int k, i;
    for (k = 0; k < RASTC_STEPS; ++k) {
        const double t = 1e-3 * k;
        memset(&rastc_in[k], 0, sizeof rastc_in[k]);
        for (i = 0; i < 3; ++i) {
            rastc_in[k].Z[i] = (tt_real)(0.05 * sin(1.3 * t + i));
            rastc_in[k].Omega[i] = (tt_real)(0.8 * cos(2.1 * t + 2 * i));
        }
    }
    paper_rastc(&p, 1);
    memset(&ref, 0, sizeof ref);
    if (tt_rastc_init(&p, &s) != TT_OK) {
        put_s("error tt_rastc_init refused the paper's parameters");
        end_line();
        return 1;
    }
    c.p = &p;
    c.s = &s;
    c.saved = &saved;
    c.ref = &ref;
    c.out = &out;
    memcpy(&start, &s, sizeof s);
    memcpy(&saved, &s, sizeof s); /* the base's passes restore it */
    base = base_of(restore_rastc, &c);
    for (k = 0; k < RASTC_STEPS; ++k) {
        uint32_t n;
        c.m = &rastc_in[k];
        memcpy(&saved, &s, sizeof s);
        n = count_call(restore_rastc, call_rastc, &c, base);
        tally_add("tt_rastc_step", n);
        total += n;
    }
    tally_print("rastc");
    put_s("total rastc");
    put_field_u(RASTC_STEPS);
    put_field_u(RASTC_STEPS);
    put_field_u(total);
    end_line();
    memcpy(&after, &s, sizeof s);
    memcpy(&s, &start, sizeof s);
    a = TIMER[1];
    rastc_run(&c, call_rastc);
    b = TIMER[1];
    ta = a - b;
    a = TIMER[1];
    rastc_run(&c, m7_empty);
    b = TIMER[1];
    tb = a - b;
    put_s("straight rastc");
    put_field_u(ta);
    put_field_u(tb);
    put_field_u(memcmp(&s, &after, sizeof s) == 0);
    end_line();
    return 0;
}

int main(void)
{
    /* the flight stack's: GNSS 10 Hz delayed 28, baro 50 Hz delayed 3, mag 50 Hz delayed 1; the baro
     * queued on steps 1 mod 5 fuses 25 steps later (1 mod 5), the mag queued on 0 mod 5 27 later
     * (2 mod 5), the GNSS at once on 0 mod 25: each on a step of its own. Then the phases that put
     * the baro and the mag fusions on the GNSS step. */
    static const schedule apart = {25, 5, 1, 5, 0, 28, 3, 1}, together = {25, 5, 0, 5, 3, 28, 3, 1};
    int err;
    put_s("start");
    end_line();
    if (calibrate()) return 1;
    put_s("eskf state_bytes");
    put_field_u(sizeof(tt_eskf_state));
    put_s(" error_states");
    put_field_u(TT_ESKF_N);
    put_s(" delay");
    put_field_u((uint64_t)apart.d_gnss);
    end_line();
    err = nav_sequence("nav", &apart, STEPS, 1);
    if (!err) err = nav_sequence("nav_coincident", &together, STEPS_COINCIDENT, 0);
    if (!err) err = rastc_sequence();
    put_s("uneven");
    put_field_u(uneven);
    end_line();
    put_s("bad_status");
    put_field_u(bad_status);
    end_line();
    put_s(err ? "failed" : "done");
    end_line();
    return err;
}

/* test_batch.c - the batch engine (tt_batch.h) against the one-world loop (tt_sim_run): the same
 * status, rows, t_stop, final plant state and final law state, bit for bit, for SMC, RASTC and
 * RASTC without CUC at 1, 7 and 64 worlds whose gains, faults, disturbances, initial states,
 * torque limits and computation delays differ; the indices equal those formed from tt_sim_run's
 * log by the same sums; a world that stops leaves the others as they are alone. */
#include <stdint.h>

#include "tt_test.h"
#include "sensing_params.h"

#define MAXW 160
#define ROWS 20001

static double tl[ROWS], e1l[3 * ROWS], ul[3 * ROWS];
static double work[65536]; /* 512 KiB, more than tt_batch_work_size() (checked) */

typedef union {
    tt_smc_state smc;
    tt_rastc_state rastc;
} law_state;

typedef union {
    tt_smc_params smc;
    tt_rastc_params rastc;
} law_params;

static tt_sim_params sims[MAXW];
static tt_plant_params plants[MAXW];
static law_params laws[MAXW];
static tt_batch_world worlds[MAXW];
static tt_batch_result results[MAXW];
static law_state finals[MAXW];
static tt_sensing_params sensing_p[MAXW]; /* the worlds with a sensing stage (sensed[w]) */
static tt_sensing_state sensing_s[MAXW];
static tt_sensing sensing[MAXW];
static int sensed[MAXW];
static law_state ctrl_state[MAXW]; /* TT_BATCH_CONTROLLER: each world's law */
static tt_controller ctrls[MAXW];

/* world w's sensing stage, fresh: a noisy gyro and accelerometer (seeded by w), a 40 Hz gyro
 * low-pass, the Mahony estimator on odd worlds */
static void sensing_init(int w, const double *x0)
{
    CHECK(sensing_stage(&sensing_p[w], &sensing_s[w], &sensing[w], (uint64_t)(100 + w), w % 2, TT_R(0.1), x0,
                        0) == TT_OK);
}

static int same_bits(const double *a, const double *b, int n)
{
    return memcmp(a, b, (size_t)n * sizeof(double)) == 0;
}

/* the indices of tt_batch.h from a log, summed in the engine's order */
static void series_metrics(long rows, tt_batch_result *m)
{
    long k;
    int i;
    m->ise = m->iae = m->itae = m->energy = m->chattering = 0;
    for (i = 0; i < 3; ++i) m->ise_axis[i] = 0;
    for (k = 1; k < rows; ++k) {
        const double *e = e1l + 3 * k, *pe = e - 3, *u = ul + 3 * k, *pu = u - 3, t = tl[k], tp = tl[k - 1];
        const double d = t - tp;
        const double y = e[0] * e[0] + e[1] * e[1] + e[2] * e[2], yp = pe[0] * pe[0] + pe[1] * pe[1] + pe[2] * pe[2];
        const double a = fabs(e[0]) + fabs(e[1]) + fabs(e[2]), ap = fabs(pe[0]) + fabs(pe[1]) + fabs(pe[2]);
        const double us = u[0] * u[0] + u[1] * u[1] + u[2] * u[2], usp = pu[0] * pu[0] + pu[1] * pu[1] + pu[2] * pu[2];
        m->ise += d * (y + yp) / 2.0;
        for (i = 0; i < 3; ++i) m->ise_axis[i] += d * (e[i] * e[i] + pe[i] * pe[i]) / 2.0;
        m->iae += d * (a + ap) / 2.0;
        m->itae += d * (t * a + tp * ap) / 2.0;
        m->energy += d * (us + usp) / 2.0;
        m->chattering += fabs(u[0] - pu[0]) + fabs(u[1] - pu[1]) + fabs(u[2] - pu[2]);
    }
    if (rows >= 2) m->chattering /= tl[rows - 1] - tl[0];
}

/* world w alone through tt_sim_run; 1 when the batch's result and final law state are its own */
static int matches_alone(int law, int w, int verbose)
{
    tt_attitude_work aw;
    tt_sim_plant plant;
    tt_controller c;
    tt_log log;
    tt_sim_report rep;
    law_state s;
    tt_batch_result m;
    const tt_batch_result *r = &results[w];
    int ok = 1;
    memset(&s, 0, sizeof s);
    if (law == TT_BATCH_SMC) {
        CHECK(tt_smc_init(&laws[w].smc, &s.smc) == TT_OK);
        tt_controller_smc(&c, &laws[w].smc, &s.smc);
    } else {
        CHECK(tt_rastc_init(&laws[w].rastc, &s.rastc) == TT_OK);
        tt_controller_rastc(&c, &laws[w].rastc, &s.rastc);
    }
    memset(&log, 0, sizeof log);
    log.t = tl;
    log.e1 = e1l;
    log.u = ul;
    plant.model = &tt_attitude_model;
    plant.params = &plants[w];
    plant.work = &aw;
    if (sensed[w]) sensing_init(w, worlds[w].x0); /* the batch's stage advanced: a fresh one */
    tt_sim_run(&sims[w], &plant, worlds[w].x0, sensed[w] ? &sensing[w] : 0, &c, 0, &log, &rep);
    series_metrics(rep.rows, &m);
    ok &= r->status == rep.status && r->rows == rep.rows && r->nonfinite == rep.nonfinite;
    ok &= same_bits(&r->t_stop, &rep.t_stop, 1) && same_bits(r->x_stop, rep.x_stop, TT_PLANT_NX);
    if (worlds[w].law_state) ok &= memcmp(&finals[w], &s, law == TT_BATCH_SMC ? sizeof s.smc : sizeof s.rastc) == 0;
    if (rep.rows >= 2) {
        ok &= same_bits(&r->ise, &m.ise, 1) && same_bits(r->ise_axis, m.ise_axis, 3) && same_bits(&r->iae, &m.iae, 1)
              && same_bits(&r->itae, &m.itae, 1) && same_bits(&r->energy, &m.energy, 1)
              && same_bits(&r->chattering, &m.chattering, 1);
    } else {
        ok &= isnan(r->ise) && isnan(r->energy) && isnan(r->chattering);
    }
    if (!ok || verbose)
        printf("  world %d: batch status %d rows %ld t_stop %.17g ise %.17g | alone status %d rows %ld t_stop %.17g ise %.17g\n",
               w, r->status, r->rows, r->t_stop, r->ise, rep.status, rep.rows, rep.t_stop, m.ise);
    return ok;
}

/* World w of a varied set: the paper's scenario with its gains, faults, disturbance phases and
 * initial state moved by w; some with a torque limit, a computation delay, in-flight faults, a
 * fast initial spin (the stage trig leaves the polynomial's range), or made to diverge. */
static void make_world(int law, int w, double duration, int variety)
{
    tt_sim_params *sp = &sims[w];
    tt_plant_params *pp = &plants[w];
    const double f = (double)w;
    int i;
    paper_sim(sp, duration);
    sp->theta_max = 1.5533430342749532;
    paper_plant(pp);
    for (i = 0; i < 3; ++i) {
        pp->K_u[i] = 0.6 + 0.35 * fmod(0.37 * f + 0.11 * i, 1.0);
        pp->tau_f[i] = 0.3 * sin(1.3 * f + i);
        pp->dist_phase[i] = 0.7 * f + 1.1 * i;
        pp->dist_freq[i] = 0.2 + 0.05 * fmod(f + i, 7.0);
        pp->dist_amp[i] = 0.3 + 0.1 * fmod(3.0 * f + i, 5.0);
    }
    pp->J[1] = 0.2 * (0.9 + 0.02 * fmod(f, 10.0));
    pp->lambda_coef = 2.0 + 0.25 * fmod(f, 3.0);
    memset(&worlds[w], 0, sizeof worlds[w]);
    worlds[w].x0[0] = (-2.0 + 0.3 * fmod(f, 7.0)) * DEG;
    worlds[w].x0[1] = (2.0 - 0.2 * fmod(f, 5.0)) * DEG;
    worlds[w].x0[2] = 0.1 * f * DEG;
    if (law == TT_BATCH_SMC) {
        paper_smc(&laws[w].smc);
        for (i = 0; i < 3; ++i) {
            laws[w].smc.outer.k1[i] *= (tt_real)(1.0 + 0.05 * fmod(f, 4.0));
            laws[w].smc.eta[i] = (tt_real)(8.0 + fmod(f + i, 5.0));
        }
    } else {
        paper_rastc(&laws[w].rastc, law == TT_BATCH_RASTC + 10 ? 0 : 1);
        for (i = 0; i < 3; ++i) laws[w].rastc.outer.k1[i] *= (tt_real)(1.0 + 0.05 * fmod(f, 4.0));
        laws[w].rastc.ups1 = (tt_real)(2.0 + 0.1 * fmod(f, 3.0));
        laws[w].rastc.Gamma_Theta = (tt_real)(20.0 - fmod(f, 5.0));
    }
    if (variety) {
        tt_outer_params *o = law == TT_BATCH_SMC ? &laws[w].smc.outer : &laws[w].rastc.outer;
        if (w % 5 == 1) /* in-flight faults */ {
            pp->n_faults = 2;
            pp->fault_t[0] = 0.25 * duration + 0.0013 * f;
            pp->fault_t[1] = 0.6 * duration;
            for (i = 0; i < 3; ++i) {
                pp->fault_K_u[0][i] = 0.5;
                pp->fault_tau_f[0][i] = -0.2;
                pp->fault_K_u[1][i] = 0.8;
                pp->fault_tau_f[1][i] = 0.1 * i;
            }
        }
        if (w % 6 == 2) /* a torque limit, with anti-windup */
            for (i = 0; i < 3; ++i) o->u_max[i] = (tt_real)(0.8 + 0.1 * i);
        if (w % 7 == 3) sp->compute_delay = 1;
        if (w % 9 == 4) worlds[w].x0[3] = 20.0; /* 20 rad/s of roll rate: stage shifts beyond 2^-7 rad */
        if (w % 11 == 5) pp->dist_amp[1] = 60.0; /* tips over: the envelope stops it */
        if (w % 13 == 6) {                       /* no envelope: the state overflows */
            pp->dist_amp[1] = 1e6;
            sp->theta_max = 0;
        }
    }
    worlds[w].sim = sp;
    worlds[w].plant = pp;
    worlds[w].law = &laws[w];
    worlds[w].law_state = &finals[w];
    sensed[w] = 0;
}

static int run_batch(int law, int n)
{
    const unsigned long need = tt_batch_work_size();
    CHECK(need <= sizeof work);
    memset(finals, 0, sizeof finals);
    return tt_batch_run(law, n, worlds, results, work, need);
}

/* law: TT_BATCH_SMC, TT_BATCH_RASTC, or TT_BATCH_RASTC + 10 for RASTC without CUC */
static void check_batch(int law, int n, double duration, int variety, const char *what)
{
    const int kind = law > TT_BATCH_RASTC ? TT_BATCH_RASTC : law;
    int w, good = 0, stopped = 0, completed = 0;
    for (w = 0; w < n; ++w) make_world(law, w, duration, variety);
    CHECK(run_batch(kind, n) == TT_OK);
    for (w = 0; w < n; ++w) {
        const int ok = matches_alone(kind, w, 0);
        good += ok;
        stopped += results[w].status != TT_OK;
        completed += results[w].status == TT_OK && results[w].rows == sims[w].n_samples + 1;
    }
    printf("%s, %d worlds: %d of %d equal to tt_sim_run bit for bit (%d completed, %d stopped)\n", what, n, good, n,
           completed, stopped);
    CHECK(good == n);
    CHECK(completed + stopped == n);
    if (variety && n >= 7) CHECK(stopped >= 1 && completed >= 1);
}

/* A world that diverges early (and one the checks refuse) beside others: the others' results
 * are bit for bit those of the same batch without them. */
static void check_masking(int law)
{
    const int kind = law > TT_BATCH_RASTC ? TT_BATCH_RASTC : law, n = 9;
    tt_batch_result alone[9];
    law_state alone_final[9];
    int w;
    for (w = 0; w < n; ++w) make_world(law, w, 3.0, 0);
    CHECK(run_batch(kind, n) == TT_OK);
    memcpy(alone, results, sizeof alone);
    memcpy(alone_final, finals, sizeof alone_final);
    plants[3].dist_offset[1] = 500.0; /* world 3 tips over within a few samples */
    plants[5].J[2] = -1.0;       /* world 5 fails the plant's check: not run */
    CHECK(run_batch(kind, n) == TT_OK);
    CHECK(results[3].status == TT_ERR_ENVELOPE && results[3].rows < 500);
    CHECK(results[5].status == TT_ERR_PARAM && results[5].rows == 0);
    CHECK(same_bits(results[5].x_stop, worlds[5].x0, TT_PLANT_NX));
    for (w = 0; w < n; ++w) {
        if (w == 3 || w == 5) continue;
        CHECK(memcmp(&results[w], &alone[w], sizeof results[w]) == 0);
        CHECK(memcmp(&finals[w], &alone_final[w], sizeof finals[w]) == 0);
    }
    CHECK(matches_alone(kind, 3, 0));
    printf("masking (law %d): world 3 stopped at row %ld (status %d), world 5 refused; the other 7 unchanged\n", law,
           results[3].rows, results[3].status);
}

static void check_arguments(void)
{
    const unsigned long need = tt_batch_work_size();
    make_world(TT_BATCH_SMC, 0, 1.0, 0);
    make_world(TT_BATCH_SMC, 1, 1.0, 0);
    CHECK(tt_batch_run(TT_BATCH_SMC, 2, 0, results, work, need) == TT_ERR_NULL);
    CHECK(tt_batch_run(TT_BATCH_SMC, 2, worlds, results, 0, need) == TT_ERR_NULL);
    CHECK(tt_batch_run(7, 2, worlds, results, work, need) == TT_ERR_PARAM);
    CHECK(tt_batch_run(TT_BATCH_SMC, -1, worlds, results, work, need) == TT_ERR_PARAM);
    CHECK(tt_batch_run(TT_BATCH_SMC, 2, worlds, results, work, need - 1) == TT_ERR_PARAM);
    CHECK(tt_batch_run(TT_BATCH_SMC, 0, worlds, results, work, need) == TT_OK);
    sims[1].n_samples += 1; /* another time grid */
    CHECK(tt_batch_run(TT_BATCH_SMC, 2, worlds, results, work, need) == TT_ERR_PARAM);
    sims[1].n_samples -= 1;
    worlds[1].plant = 0;
    CHECK(tt_batch_run(TT_BATCH_SMC, 2, worlds, results, work, need) == TT_ERR_NULL);
    make_world(TT_BATCH_RASTC, 0, 1.0, 0);
    make_world(TT_BATCH_RASTC + 10, 1, 1.0, 0);
    CHECK(tt_batch_run(TT_BATCH_RASTC, 2, worlds, results, work, need) == TT_ERR_PARAM); /* cuc differs */
    printf("work area: %lu bytes for any number of worlds; per world %lu + %lu bytes (world, result) and the params\n",
           need, (unsigned long)sizeof(tt_batch_world), (unsigned long)sizeof(tt_batch_result));
}

/* worlds that share one tt_sim_params (the command evaluated once a sample for the chunk), here
 * a piecewise-cubic trajectory (the cursor kept from sample to sample) */
static void check_shared_command(int law)
{
    static double t_knot[4] = {0.0, 1.0, 2.5, 4.0}, coef[3 * 3 * 4];
    const int kind = law > TT_BATCH_RASTC ? TT_BATCH_RASTC : law, n = 70;
    int w, k, good = 0;
    for (k = 0; k < 3 * 3 * 4; ++k) coef[k] = 0.01 * sin(0.7 * k + 0.3); /* small cubics, rad */
    for (w = 0; w < n; ++w) make_world(law, w, 4.0, 0);
    sims[0].command.n_knots = 4;
    sims[0].command.t_knot = t_knot;
    sims[0].command.coef = coef;
    for (w = 0; w < n; ++w) {
        sims[w] = sims[0]; /* the same values, for the one-world runs */
        worlds[w].sim = &sims[0];
    }
    CHECK(run_batch(kind, n) == TT_OK);
    for (w = 0; w < n; ++w) good += matches_alone(kind, w, 0);
    printf("shared trajectory command (law %d), %d worlds: %d equal to tt_sim_run\n", law, n, good);
    CHECK(good == n);
}

/* substeps 4 at a quarter of the plant step: the same results as tt_sim_run */
static void check_substeps(void)
{
    int w;
    for (w = 0; w < 7; ++w) {
        make_world(TT_BATCH_RASTC, w, 2.0, 1);
        sims[w].substeps = 4;
        sims[w].plant_dt = 2.5e-4;
    }
    CHECK(run_batch(TT_BATCH_RASTC, 7) == TT_OK);
    for (w = 0; w < 7; ++w) CHECK(matches_alone(TT_BATCH_RASTC, w, 0));
    printf("substeps 4: 7 worlds equal to tt_sim_run\n");
}

/* Sensing stages (noise, bias, low-pass; the estimator on odd worlds) on every other world: the
 * vector passes read the stage's measurement, and each world equals tt_sim_run with its stage */
static void check_sensing(int law, int n)
{
    const int kind = law > TT_BATCH_RASTC ? TT_BATCH_RASTC : law;
    int w, good = 0, completed = 0;
    for (w = 0; w < n; ++w) {
        make_world(law, w, 2.0, 1);
        if (w % 2 == 0) continue;
        sensed[w] = 1;
        sensing_init(w, worlds[w].x0);
        worlds[w].sensing = &sensing[w];
    }
    CHECK(run_batch(kind, n) == TT_OK);
    for (w = 0; w < n; ++w) {
        good += matches_alone(kind, w, 0);
        completed += results[w].status == TT_OK;
    }
    printf("sensing (law %d), %d worlds, every other one sensed: %d equal to tt_sim_run (%d completed)\n", law, n,
           good, completed);
    CHECK(good == n && completed >= n / 2);
}

/* The same worlds run as each world's own tt_controller (TT_BATCH_CONTROLLER, the path of every
 * law without vector passes), sensed or not: results bit for bit those of the vector passes */
static void check_controller_path(int law, int n)
{
    static tt_batch_result vec[MAXW];
    const int kind = law > TT_BATCH_RASTC ? TT_BATCH_RASTC : law;
    int w;
    for (w = 0; w < n; ++w) {
        make_world(law, w, 2.0, 1);
        if (w % 3 == 1) {
            sensed[w] = 1;
            sensing_init(w, worlds[w].x0);
            worlds[w].sensing = &sensing[w];
        }
    }
    CHECK(run_batch(kind, n) == TT_OK);
    memcpy(vec, results, sizeof(tt_batch_result) * (size_t)n);
    for (w = 0; w < n; ++w) {
        memset(&ctrl_state[w], 0, sizeof ctrl_state[w]);
        if (kind == TT_BATCH_SMC) {
            CHECK(tt_smc_init(&laws[w].smc, &ctrl_state[w].smc) == TT_OK);
            tt_controller_smc(&ctrls[w], &laws[w].smc, &ctrl_state[w].smc);
        } else {
            CHECK(tt_rastc_init(&laws[w].rastc, &ctrl_state[w].rastc) == TT_OK);
            tt_controller_rastc(&ctrls[w], &laws[w].rastc, &ctrl_state[w].rastc);
        }
        worlds[w].controller = &ctrls[w];
        worlds[w].law = 0;
        worlds[w].law_state = 0;
        if (sensed[w]) sensing_init(w, worlds[w].x0);
    }
    CHECK(run_batch(TT_BATCH_CONTROLLER, n) == TT_OK);
    for (w = 0; w < n; ++w) CHECK(memcmp(&results[w], &vec[w], sizeof vec[w]) == 0);
    for (w = 0; w < n; ++w) CHECK(matches_alone(kind, w, 0));
    printf("controller path (law %d), %d worlds: equal to the vector passes and to tt_sim_run\n", law, n);
}

/* response windows: a step window and a recovery window followed by the engine, against the same
 * index formed from tt_sim_run's log (y = y_d + e1; err = max |e1_i| 180/pi) */
static void check_windows(void)
{
    static double ydl[3 * ROWS];
    tt_batch_window win[3];
    tt_batch_window_result wr[3];
    tt_attitude_work aw;
    tt_sim_plant plant;
    tt_controller c;
    tt_log log;
    tt_sim_report rep;
    law_state s;
    long k, nwin[3] = {0, 0, 0};
    double peak0 = -INFINITY, last_out_t[3] = {NAN, NAN, NAN}, band2 = 0.5, pre = -INFINITY;
    int out_last[3] = {0, 0, 0}, j;
    make_world(TT_BATCH_SMC, 0, 20.0, 0);
    plants[0].n_faults = 2; /* a fault at 14 s the law does not hold, gone at 16 s */
    plants[0].fault_t[0] = 14.0;
    plants[0].fault_t[1] = 16.0;
    for (j = 0; j < 3; ++j) {
        plants[0].fault_K_u[0][j] = 0.5;
        plants[0].fault_tau_f[0][j] = 1.0;
        plants[0].fault_K_u[1][j] = 1.0;
        plants[0].fault_tau_f[1][j] = 0.0;
    }
    memset(win, 0, sizeof win);
    win[0].kind = TT_BATCH_STEP; /* roll: 3 deg to -3 deg at 10 s (paper_sim's command) */
    win[0].axis = 0;
    win[0].t0 = 10.0;
    win[0].t1 = 14.0;
    win[0].target = sims[0].command.value[1][0];
    win[0].sign = -1;
    win[0].band = 0.02 * fabs(sims[0].command.value[1][0] - sims[0].command.value[0][0]);
    win[1] = win[0]; /* a band no row meets after the step: never settled */
    win[1].band = 1e-12;
    win[2].kind = TT_BATCH_RECOVERY;
    win[2].t0 = 14.0;
    win[2].t1 = INFINITY;
    win[2].t_pre = 13.0;
    win[2].band = 0.5;
    worlds[0].n_windows = 3;
    worlds[0].windows = win;
    worlds[0].window_results = wr;
    CHECK(run_batch(TT_BATCH_SMC, 1) == TT_OK);
    CHECK(results[0].status == TT_OK);
    memset(&s, 0, sizeof s);
    CHECK(tt_smc_init(&laws[0].smc, &s.smc) == TT_OK);
    tt_controller_smc(&c, &laws[0].smc, &s.smc);
    memset(&log, 0, sizeof log);
    log.t = tl;
    log.e1 = e1l;
    log.u = ul;
    log.y_d = ydl;
    plant.model = &tt_attitude_model;
    plant.params = &plants[0];
    plant.work = &aw;
    tt_sim_run(&sims[0], &plant, worlds[0].x0, 0, &c, 0, &log, &rep);
    for (k = 0; k < rep.rows; ++k) { /* the windows from the log, in the plainest form */
        const double t = tl[k], y = ydl[3 * k] + e1l[3 * k];
        double err = fabs(e1l[3 * k]);
        err = fabs(e1l[3 * k + 1]) > err ? fabs(e1l[3 * k + 1]) : err;
        err = (fabs(e1l[3 * k + 2]) > err ? fabs(e1l[3 * k + 2]) : err) * (180.0 / 3.141592653589793);
        for (j = 0; j < 2; ++j)
            if (t > 10.0 && t <= 14.0) {
                const int o = fabs(y - win[j].target) > win[j].band;
                if (j == 0 && -(y - win[0].target) > peak0) peak0 = -(y - win[0].target);
                if (o) last_out_t[j] = k + 1 < rep.rows ? tl[k + 1] : (double)NAN;
                out_last[j] = o;
                ++nwin[j];
            }
        if (t >= 13.0 && t < 14.0 && err > pre) pre = err;
        if (t >= 14.0) {
            const int o = err > (pre > band2 ? pre : band2);
            if (o) last_out_t[2] = k + 1 < rep.rows ? tl[k + 1] : (double)NAN;
            out_last[2] = o;
            ++nwin[2];
        }
    }
    for (j = 0; j < 3; ++j) CHECK(wr[j].n == nwin[j] && wr[j].n > 1000);
    CHECK(same_bits(&wr[0].peak, &peak0, 1));
    CHECK(!out_last[0] && !isnan(last_out_t[0]) && wr[0].value == last_out_t[0] - 10.0);
    CHECK(out_last[1] && isnan(wr[1].value));
    CHECK(wr[2].peak == (pre > band2 ? pre : band2));
    CHECK(!out_last[2] && wr[2].value == last_out_t[2] - 14.0 && wr[2].value > 2.0); /* recovers after 16 s */
    printf("windows: roll step overshoot peak %.6g rad, settled %.4g s after it; recovery band %.4g deg, %.4g s\n",
           wr[0].peak, wr[0].value, wr[2].peak, wr[2].value);
    worlds[0].n_windows = 0;
}

int main(void)
{
    static const int laws_[3] = {TT_BATCH_SMC, TT_BATCH_RASTC, TT_BATCH_RASTC + 10};
    static const char *names[3] = {"smc", "rastc", "rastc_nocuc"};
    int k;
    check_arguments();
    for (k = 0; k < 3; ++k) {
        check_batch(laws_[k], 1, 20.0, 0, names[k]);
        check_batch(laws_[k], 7, 20.0, 1, names[k]);
        check_batch(laws_[k], 64, 2.0, 1, names[k]);
        check_masking(laws_[k]);
        check_shared_command(laws_[k]);
    }
    check_substeps();
    for (k = 0; k < 3; ++k) {
        check_sensing(laws_[k], 7);
        check_controller_path(laws_[k], 7);
    }
    check_sensing(TT_BATCH_RASTC, 64);
    check_windows();
    TEST_MAIN_END();
}

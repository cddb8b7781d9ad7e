/* test_batch_vehicle.c - the vehicle's batch engine (tt_batch_vehicle.h) against the one-world loop
 * (tt_sim_run with tt_vehicle_model and tt_actuation_vehicle): the same status, rows, t_stop,
 * final plant state, nonfinite, final law state and final flight-control state, bit for bit, at
 * 1, 7 and 64 worlds whose laws (RASTC, RASTC without CUC, SMC, a law of the test's own), gains,
 * rotor and servo faults, wind seeds, world terms and initial states differ, every world term on
 * in most; the indices equal those formed from tt_sim_run's log by the same sums; worlds made to
 * crash, leave the envelope or return a NaN torque early leave the others as they are alone. */
#include <stddef.h>
#include <stdint.h>

#include "tt_test.h"
#include "paper_params.h"
#include "sensing_params.h"
#include "vehicle_params.h"

#define MAXW 70
#define ROWS 8001

static double tl[ROWS], e1l[3 * ROWS], ul[3 * ROWS];
static double work[262144]; /* 2 MiB, more than tt_batch_vehicle_work_size() (checked) */

typedef union {
    tt_smc_state smc;
    tt_rastc_state rastc;
} law_state;

typedef union {
    tt_smc_params smc;
    tt_rastc_params rastc;
} law_params;

/* the test's own law: RASTC whose torque turns NaN from sample nan_at on (a law from outside the core) */
typedef struct {
    tt_rastc_params rastc;
    long nan_at;
} odd_params;
typedef struct {
    tt_rastc_state rastc;
    long k;
} odd_state;

static tt_status odd_step(const void *p, void *s, const tt_meas *m, const tt_ref *ref, tt_real dt, tt_output *out)
{
    const odd_params *op = (const odd_params *)p;
    odd_state *os = (odd_state *)s;
    const tt_status st = tt_rastc_step(&op->rastc, &os->rastc, m, ref, dt, out);
    if (os->k++ >= op->nan_at) out->u[1] = (tt_real)NAN;
    return st;
}

enum { LAW_RASTC, LAW_NOCUC, LAW_SMC, LAW_ODD };

static tt_sim_params sims[MAXW];
static tt_vehicle_params vehs[MAXW];
static tt_vehicle_fcs_params fcss[MAXW];
static tt_vehicle_fcs_state fcs_states[MAXW];
static law_params laws[MAXW];
static odd_params odds[MAXW];
static int law_kind[MAXW];
static union {
    law_state std;
    odd_state odd;
} law_states[MAXW];
static tt_controller ctrls[MAXW];
static tt_sensing_params sensing_p[MAXW]; /* the worlds with a sensing stage (sensed[w]) */
static tt_sensing_state sensing_s[MAXW], sensing_final[MAXW];
static tt_sensing sensing[MAXW];
static int sensed[MAXW];
static tt_batch_vehicle_world worlds[MAXW];
static tt_batch_vehicle_result results[MAXW];

/* world w's sensing stage, fresh: a noisy gyro and accelerometer (seeded by w), a 40 Hz gyro
 * low-pass (sensing_params.h), the Mahony estimator on worlds 1, 5, 9, ... */
static void sensing_init(int w, const double *x0)
{
    CHECK(sensing_stage(&sensing_p[w], &sensing_s[w], &sensing[w], (uint64_t)(100 + w), w % 4 == 1, TT_R(0.5), x0,
                        -9.80665) == TT_OK);
}

static int same_bits(const double *a, const double *b, int n) { return memcmp(a, b, (size_t)n * sizeof(double)) == 0; }

/* the indices of tt_batch_vehicle.h from a log, summed in the engine's order */
static void series_metrics(long rows, tt_batch_vehicle_result *m)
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

/* 1 when two flight-control states hold the same values (the allocator's last output member by
 * member: its padding is whatever a struct copy left there; every other byte as it is) */
static int fcs_same(const tt_vehicle_fcs_state *a, const tt_vehicle_fcs_state *b)
{
    const tt_alloc_output *p = &a->alloc.last, *q = &b->alloc.last;
    const size_t from = offsetof(tt_vehicle_fcs_state, alloc) + offsetof(tt_alloc_state, model);
    int ok = p->saturated == q->saturated && p->lost == q->lost;
    ok &= memcmp(p->w_cmd, q->w_cmd, sizeof p->w_cmd) == 0 && memcmp(p->tilt_cmd, q->tilt_cmd, sizeof p->tilt_cmd) == 0;
    ok &= memcmp(p->thrust, q->thrust, sizeof p->thrust) == 0 && memcmp(p->wrench, q->wrench, sizeof p->wrench) == 0;
    ok &= memcmp(p->error, q->error, sizeof p->error) == 0 && memcmp(p->force, q->force, sizeof p->force) == 0;
    return ok && memcmp((const char *)a + from, (const char *)b + from, sizeof *a - from) == 0;
}

/* the law of world w, initialised, into ctrls[w] with its state in *s */
static void make_law(int w, void *s)
{
    switch (law_kind[w]) {
    case LAW_SMC:
        memset(s, 0, sizeof(tt_smc_state));
        CHECK(tt_smc_init(&laws[w].smc, (tt_smc_state *)s) == TT_OK);
        tt_controller_smc(&ctrls[w], &laws[w].smc, (tt_smc_state *)s);
        break;
    case LAW_ODD: {
        odd_state *os = (odd_state *)s;
        memset(os, 0, sizeof *os);
        CHECK(tt_rastc_init(&odds[w].rastc, &os->rastc) == TT_OK);
        ctrls[w].step = odd_step;
        ctrls[w].params = &odds[w];
        ctrls[w].state = os;
        ctrls[w].weights = 0;
        ctrls[w].n_weights = 0;
        break;
    }
    default:
        memset(s, 0, sizeof(tt_rastc_state));
        CHECK(tt_rastc_init(&laws[w].rastc, (tt_rastc_state *)s) == TT_OK);
        tt_controller_rastc(&ctrls[w], &laws[w].rastc, (tt_rastc_state *)s);
    }
}

static size_t law_state_size(int w)
{
    return law_kind[w] == LAW_SMC ? sizeof(tt_smc_state) : law_kind[w] == LAW_ODD ? sizeof(odd_state)
                                                                                  : sizeof(tt_rastc_state);
}

/* world w alone through tt_sim_run; 1 when the batch's result and final states are its own */
static int matches_alone(int w, int verbose)
{
    static tt_vehicle_work vw;
    static tt_vehicle_fcs_state fs;
    static union {
        law_state std;
        odd_state odd;
    } s;
    tt_controller keep = ctrls[w];
    tt_sim_plant plant;
    tt_actuation act;
    tt_log log;
    tt_sim_report rep;
    tt_batch_vehicle_result m;
    const tt_batch_vehicle_result *r = &results[w];
    int ok = 1;
    make_law(w, &s);
    memset(&fs, 0, sizeof fs);
    CHECK(tt_vehicle_fcs_init(&fcss[w], &fs, 0) == TT_OK);
    tt_actuation_vehicle(&act, &fcss[w], &fs);
    if (sensed[w]) { /* the batch's stage advanced: its end kept, a fresh one for the run alone */
        sensing_final[w] = sensing_s[w];
        sensing_init(w, worlds[w].x0);
    }
    memset(&log, 0, sizeof log);
    log.t = tl;
    log.e1 = e1l;
    log.u = ul;
    plant.model = &tt_vehicle_model;
    plant.params = &vehs[w];
    plant.work = &vw;
    tt_sim_run(&sims[w], &plant, worlds[w].x0, sensed[w] ? &sensing[w] : 0, &ctrls[w], &act, &log, &rep);
    series_metrics(rep.rows, &m);
    ok &= r->status == rep.status && r->rows == rep.rows && r->nonfinite == rep.nonfinite;
    ok &= same_bits(&r->t_stop, &rep.t_stop, 1) && same_bits(r->x_stop, rep.x_stop, TT_VEHICLE_NX);
    ok &= memcmp(&law_states[w], &s, law_state_size(w)) == 0;
    ok &= fcs_same(&fcs_states[w], &fs);
    if (sensed[w]) ok &= memcmp(&sensing_final[w], &sensing_s[w], sizeof sensing_s[w]) == 0;
    if (rep.rows >= 2) {
        ok &= same_bits(&r->ise, &m.ise, 1) && same_bits(r->ise_axis, m.ise_axis, 3) && same_bits(&r->iae, &m.iae, 1)
              && same_bits(&r->itae, &m.itae, 1) && same_bits(&r->energy, &m.energy, 1)
              && same_bits(&r->chattering, &m.chattering, 1);
    } else {
        ok &= isnan(r->ise) && isnan(r->energy) && isnan(r->chattering);
    }
    if (!ok)
        printf("  world %d: status/rows %d t_stop %d x_stop %d law %d fcs %d\n", w,
               r->status == rep.status && r->rows == rep.rows && r->nonfinite == rep.nonfinite,
               same_bits(&r->t_stop, &rep.t_stop, 1), same_bits(r->x_stop, rep.x_stop, TT_VEHICLE_NX),
               memcmp(&law_states[w], &s, law_state_size(w)) == 0, fcs_same(&fcs_states[w], &fs));
    if (!ok || verbose)
        printf("  world %d: batch status %d rows %ld t_stop %.17g ise %.17g | alone status %d rows %ld t_stop %.17g "
               "ise %.17g\n",
               w, r->status, r->rows, r->t_stop, r->ise, rep.status, rep.rows, rep.t_stop, m.ise);
    ctrls[w] = keep;
    return ok;
}

/* World w of a varied set: vehicle_real's world (every term on) under vehicle_paper's command,
 * with the law, gains, wind seed, faults and initial state moved by w; some with terms off, a
 * computation delay, or made to stop early (stop = 1). */
static void make_world(int w, double duration, int stop)
{
    tt_sim_params *sp = &sims[w];
    tt_vehicle_params *v = &vehs[w];
    tt_batch_vehicle_world *wd = &worlds[w];
    const double f = (double)w, w0 = sqrt(2.5 * 9.80665 / (3 * 2.0e-5));
    int i;
    paper_sim(sp, duration);
    sp->command.t_step[0] = 0.8 * duration;
    sp->theta_max = 1.5533430342749532;
    vehicle_real(v, w % 8 != 5, 1 + (uint64_t)w);
    if (w % 8 == 6) v->drag = 0; /* the terms one by one */
    if (w % 8 == 7) v->battery = 0;
    if (w % 10 == 9) v->rotor_inertia = 0;
    v->att.J[1] = 0.2 * (0.9 + 0.02 * fmod(f, 10.0));
    v->att.dist_phase[0] = 0.7 * f;
    v->soc0 = 1.0 - 0.01 * fmod(f, 30.0);
    if (w % 12 == 11) { /* a gust */
        v->wind.n_gusts = 1;
        v->wind.gust_start[0] = 0.2 * duration;
        v->wind.gust_duration[0] = 0.5;
        v->wind.gust_peak[0][0] = 4.0;
    }
    vehicle_faults(v, w, 0.5 * duration, 0.5 * duration, 0.4 * duration, 0.7 * duration); /* none, a rotor, a servo, both */
    if (w % 7 == 3) sp->compute_delay = 1;
    vehicle_fcs(&fcss[w], v);
    law_kind[w] = w % 5 == 4 ? LAW_ODD : w % 3 == 0 ? LAW_RASTC : w % 3 == 1 ? LAW_SMC : LAW_NOCUC;
    if (law_kind[w] == LAW_SMC) {
        paper_smc(&laws[w].smc);
        for (i = 0; i < 3; ++i) laws[w].smc.outer.k1[i] *= (tt_real)(1.0 + 0.05 * fmod(f, 4.0));
    } else {
        tt_rastc_params *rp = law_kind[w] == LAW_ODD ? &odds[w].rastc : &laws[w].rastc;
        paper_rastc(rp, law_kind[w] != LAW_NOCUC);
        for (i = 0; i < 3; ++i) rp->outer.k1[i] *= (tt_real)(1.0 + 0.05 * fmod(f, 4.0));
        rp->Gamma_Theta = (tt_real)(20.0 - fmod(f, 5.0));
        odds[w].nan_at = stop && w % 10 == 4 ? 57 : 1L << 40; /* NaN torque at sample 57 */
    }
    memset(wd, 0, sizeof *wd);
    sensed[w] = 0;
    wd->x0[0] = (-2.0 + 0.3 * fmod(f, 7.0)) * DEG;
    wd->x0[1] = (2.0 - 0.2 * fmod(f, 5.0)) * DEG;
    wd->x0[2] = 0.1 * f * DEG;
    for (i = 0; i < 3; ++i) wd->x0[13 + i] = w0;
    wd->x0[19] = v->soc0;
    if (w % 13 == 7) wd->x0[5] = 20.0; /* 20 rad/s of yaw rate: stage shifts beyond 2^-7 rad (the one-world step) */
    if (stop && w % 9 == 2) { /* falls onto the ground at 5 m/s: crashed */
        v->ground = 1;
        v->ground_height = 0.02;
        wd->x0[12] = 5.0;
    }
    if (stop && w % 11 == 6) sp->theta_max = 2.5 * DEG; /* the pitch command of 3 deg leaves the envelope */
    wd->sim = sp;
    wd->vehicle = v;
    wd->fcs = &fcss[w];
    wd->fcs_state = &fcs_states[w];
    wd->law = &ctrls[w];
}

/* worlds 0 .. n-1 through the batch; 1 when each is its own alone */
static int run_batch(int n, int verbose)
{
    int w, ok = 1;
    for (w = 0; w < n; ++w) {
        make_law(w, &law_states[w]);
        memset(&fcs_states[w], 0, sizeof fcs_states[w]);
        CHECK(tt_vehicle_fcs_init(&fcss[w], &fcs_states[w], 0) == TT_OK);
    }
    CHECK(tt_batch_vehicle_run(n, worlds, results, work, sizeof work) == TT_OK);
    for (w = 0; w < n; ++w) ok &= matches_alone(w, verbose);
    return ok;
}

static void test_against_alone(void)
{
    static const int counts[3] = {1, 7, 64};
    int j, w;
    CHECK(tt_batch_vehicle_work_size() <= sizeof work);
    for (j = 0; j < 3; ++j) {
        const int n = counts[j];
        int ok, completed = 0;
        for (w = 0; w < n; ++w) make_world(w, 2.0, 0);
        ok = run_batch(n, 0);
        for (w = 0; w < n; ++w) completed += results[w].status == TT_OK && results[w].rows == sims[w].n_samples + 1;
        printf("%d worlds: %d completed, every one bit-identical to tt_sim_run: %s\n", n, completed, ok ? "yes" : "NO");
        CHECK(ok);
        CHECK(3 * completed >= n); /* a third or more fly their 2 s; the others leave the envelope (a law that
                                    * cannot hold the command step on that vehicle), and stop there alike */
        CHECK(results[0].ise > 0 && results[0].ise < 1e-2);
    }
}

/* worlds that stop early (a crash, the envelope, a NaN torque) among others: each world's result
 * is its own alone, and the others' equal their results in a batch without the stoppers */
static void test_masking(void)
{
    static tt_batch_vehicle_result calm[MAXW];
    const int n = 40;
    int w, ok, stopped = 0, crashed = 0, envelope = 0, nanu = 0;
    for (w = 0; w < n; ++w) make_world(w, 1.5, 0);
    CHECK(run_batch(n, 0));
    memcpy(calm, results, sizeof calm);
    for (w = 0; w < n; ++w) make_world(w, 1.5, 1);
    ok = run_batch(n, 0);
    CHECK(ok);
    for (w = 0; w < n; ++w) {
        const int stopper = w % 9 == 2 || w % 11 == 6 || (w % 5 == 4 && w % 10 == 4);
        stopped += results[w].status != TT_OK;
        crashed += results[w].status == TT_STOP_CRASHED;
        envelope += results[w].status == TT_ERR_ENVELOPE;
        nanu += results[w].status == TT_ERR_OUTPUT_NONFINITE;
        if (!stopper) CHECK(memcmp(&results[w], &calm[w], sizeof calm[w]) == 0);
        else CHECK(results[w].status != TT_OK && results[w].rows < sims[w].n_samples + 1);
    }
    printf("masking: %d of %d worlds stopped early (%d crashed, %d at the envelope, %d NaN torque), the others "
           "unchanged: %s\n",
           stopped, n, crashed, envelope, nanu, ok ? "yes" : "NO");
    CHECK(crashed >= 3 && envelope >= 2 && nanu >= 3);
    CHECK(results[4].status == TT_ERR_OUTPUT_NONFINITE && results[4].rows == 57);
}

/* sensing stages (noise, bias, low-pass; Mahony on a quarter) on every other world: the
 * accelerometer reads the vehicle's specific force (its truth), the law the stage's measurement */
static void test_sensing(void)
{
    static const int counts[2] = {7, 64};
    int j, w;
    for (j = 0; j < 2; ++j) {
        const int n = counts[j];
        int ok, completed = 0, sensed_completed = 0;
        for (w = 0; w < n; ++w) {
            make_world(w, 2.0, 0);
            if (w % 2 == 0) continue;
            sensed[w] = 1;
            sensing_init(w, worlds[w].x0);
            worlds[w].sensing = &sensing[w];
        }
        ok = run_batch(n, 0);
        for (w = 0; w < n; ++w) {
            completed += results[w].status == TT_OK;
            sensed_completed += sensed[w] && results[w].status == TT_OK;
        }
        printf("sensing, %d worlds, every other one sensed: every one bit-identical to tt_sim_run, its stage's end "
               "state too: %s (%d completed, %d of them sensed)\n", n, ok ? "yes" : "NO", completed, sensed_completed);
        CHECK(ok && 4 * completed >= n && 8 * sensed_completed >= n); /* as above, a law that cannot hold the
                                                                         * step leaves the envelope */
    }
    for (w = 0; w < MAXW; ++w) sensed[w] = 0;
}

/* refusals: a world the checks reject is not run; the batch's shape must agree */
static void test_refusals(void)
{
    tt_batch_vehicle_world bad[3];
    int w;
    for (w = 0; w < 3; ++w) make_world(w, 0.5, 0);
    for (w = 0; w < 3; ++w) {
        make_law(w, &law_states[w]);
        memset(&fcs_states[w], 0, sizeof fcs_states[w]);
        CHECK(tt_vehicle_fcs_init(&fcss[w], &fcs_states[w], 0) == TT_OK);
        bad[w] = worlds[w];
    }
    bad[1].x0[1] = NAN; /* the loop's check of x0 */
    bad[2].x0[7] = NAN;
    CHECK(tt_batch_vehicle_run(3, bad, results, work, sizeof work) == TT_OK);
    CHECK(results[0].status == TT_OK && results[0].rows == sims[0].n_samples + 1);
    CHECK(results[1].status == TT_ERR_PARAM && results[1].rows == 0 && isnan(results[1].ise));
    CHECK(results[2].status == TT_ERR_PARAM && results[2].rows == 0);
    CHECK(tt_batch_vehicle_run(3, bad, results, work, tt_batch_vehicle_work_size() - 1) == TT_ERR_PARAM);
    sims[1].n_samples += 1;
    CHECK(tt_batch_vehicle_run(3, worlds, results, work, sizeof work) == TT_ERR_PARAM);
    sims[1].n_samples -= 1;
    {
        tt_sensing no_step;
        memset(&no_step, 0, sizeof no_step);
        bad[0].sensing = &no_step; /* a sensing stage without its step */
        CHECK(tt_batch_vehicle_run(3, bad, results, work, sizeof work) == TT_ERR_NULL);
        bad[0].sensing = 0;
    }
    bad[0].law = 0;
    CHECK(tt_batch_vehicle_run(3, bad, results, work, sizeof work) == TT_ERR_NULL);
    CHECK(tt_batch_vehicle_run(0, 0, results, work, sizeof work) == TT_OK);
}

int main(void)
{
    test_against_alone();
    test_masking();
    test_sensing();
    test_refusals();
    TEST_MAIN_END();
}

/*
 * bench_batch.c - the batch engine (tt_batch.h) against the one-world loop (tt_sim_run), 20 s
 * torque-level runs at 1 kHz of the paper's plant; benchmarks/bench_batch.py runs it and reads
 * its lines ("key value ...").
 *
 *   bench_batch measure ROUNDS   per round and law (rastc, rastc_nocuc, smc), interleaved: the
 *                                one-world loop (tt_sim_run logging t, e1, u and y_d, as
 *                                tiltri.simulate.run_metrics has it log), median of 3 runs; the
 *                                batch with 1 world, median of 3; the batch with 1024 worlds, one
 *                                call. Wall and CPU ns per world-step.
 *   bench_batch rate LAW SECONDS repeated 1024-world batches for SECONDS: runs and wall time (two
 *                                of these pinned to two cores give the 2-core rate)
 *   bench_batch profile LAW      (bench_batch_prof, the engine built with TT_BATCH_PROFILE) one
 *                                1024-world batch: time stamp counter ticks per pass, as ns per
 *                                world-step
 *
 * The 1024 worlds are the paper's scenario with the campaign envelope's draws
 * (scenarios/campaign_envelope.toml: K_u, tau_f, disturbance amplitude and frequency, the
 * uncertainty's coefficient, initial attitude, inertia +-20 %), from a fixed seed; the laws keep
 * the nominal gains. A world that leaves the envelope stops and is masked, as in a campaign.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "tiltri/tiltri.h"
#include "paper_params.h"

#ifdef TT_BATCH_PROFILE
/* the engine itself, with its pass counters, under other names */
#define tt_batch_run tt_batch_run_prof
#define tt_batch_work_size tt_batch_work_size_prof
#include "../../core/src/sim/batch.c"
#endif

#define W 1024
#define ROWS 20001
#define NLAWS 3

static const char *const law_names[NLAWS] = {"rastc", "rastc_nocuc", "smc"};

static tt_sim_params sim;
static tt_plant_params plants[W];
static tt_rastc_params rastc[2];
static tt_smc_params smc;
static tt_batch_world worlds[W];
static tt_batch_result results[W];
static double work[(1 << 20) / sizeof(double)]; /* 1 MiB: any TT_BATCH_LANES up to 256 */
static double tl[ROWS], e1l[3 * ROWS], ul[3 * ROWS], ydl[3 * ROWS];

static double clock_ns(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median3(double a, double b, double c)
{
    double v[3];
    v[0] = a;
    v[1] = b;
    v[2] = c;
    qsort(v, 3, sizeof v[0], cmp);
    return v[1];
}

/* uniform in [0, 1), SplitMix64 */
static double draw(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return (double)(z >> 11) * 0x1p-53;
}

static void setup(void)
{
    uint64_t seed = 2024;
    int w, i;
    paper_sim(&sim, 20.0);
    sim.theta_max = 1.5533430342749532; /* simulation.max_pitch_deg = 89 */
    paper_rastc(&rastc[0], 1);
    paper_rastc(&rastc[1], 0);
    paper_smc(&smc);
    for (w = 0; w < W; ++w) {
        tt_plant_params *p = &plants[w];
        paper_plant(p);
        for (i = 0; i < 3; ++i) {
            p->K_u[i] = 0.5 + 0.5 * draw(&seed);
            p->tau_f[i] = -0.5 + draw(&seed);
            p->dist_amp[i] = draw(&seed);
            p->dist_freq[i] = 0.1 + 1.9 * draw(&seed);
            p->J[i] *= 0.8 + 0.4 * draw(&seed);
        }
        p->lambda_coef = 1.0 + 2.0 * draw(&seed); /* the envelope's truncated normal, as a uniform */
        memset(&worlds[w], 0, sizeof worlds[w]);
        for (i = 0; i < 3; ++i) worlds[w].x0[i] = (-5.0 + 10.0 * draw(&seed)) * DEG;
        worlds[w].sim = &sim;
        worlds[w].plant = p;
    }
}

static const void *law_params(int law) { return law == 2 ? (const void *)&smc : (const void *)&rastc[law]; }
static int batch_law(int law) { return law == 2 ? TT_BATCH_SMC : TT_BATCH_RASTC; }

/* wall and CPU ns of one batch of n worlds under law */
static void time_batch(int law, int n, double *wall, double *cpu)
{
    const double w0 = clock_ns(CLOCK_MONOTONIC), c0 = clock_ns(CLOCK_PROCESS_CPUTIME_ID);
    int w;
    for (w = 0; w < n; ++w) worlds[w].law = law_params(law);
    tt_batch_run(batch_law(law), n, worlds, results, work, sizeof work);
    *wall = clock_ns(CLOCK_MONOTONIC) - w0;
    *cpu = clock_ns(CLOCK_PROCESS_CPUTIME_ID) - c0;
}

/* wall ns of one one-world run of world 0 through tt_sim_run, logging what run_metrics logs */
static double time_one(int law, double *ise)
{
    tt_rastc_state rs;
    tt_smc_state ss;
    tt_controller c;
    tt_log log;
    tt_sim_report rep;
    tt_attitude_work aw;
    tt_sim_plant plant;
    double t0;
    if (law == 2) {
        tt_smc_init(&smc, &ss);
        tt_controller_smc(&c, &smc, &ss);
    } else {
        tt_rastc_init(&rastc[law], &rs);
        tt_controller_rastc(&c, &rastc[law], &rs);
    }
    memset(&log, 0, sizeof log);
    log.t = tl;
    log.e1 = e1l;
    log.u = ul;
    log.y_d = ydl;
    plant.model = &tt_attitude_model;
    plant.params = &plants[0];
    plant.work = &aw;
    t0 = clock_ns(CLOCK_MONOTONIC);
    tt_sim_run(&sim, &plant, worlds[0].x0, 0, &c, 0, &log, &rep);
    t0 = clock_ns(CLOCK_MONOTONIC) - t0;
    *ise = tl[rep.rows - 1]; /* keeps the run */
    return t0;
}

static void measure(int rounds)
{
    const double steps = (double)sim.n_samples;
    int r, law, w, done;
    printf("lanes %d work_bytes %lu world_bytes %lu result_bytes %lu\n", TT_BATCH_LANES, tt_batch_work_size(),
           (unsigned long)sizeof(tt_batch_world), (unsigned long)sizeof(tt_batch_result));
    for (r = 0; r < rounds; ++r)
        for (law = 0; law < NLAWS; ++law) {
            double one[3], b1[3], bc[3], wall, cpu, sink = 0;
            int k;
            for (k = 0; k < 3; ++k) one[k] = time_one(law, &sink);
            for (k = 0; k < 3; ++k) time_batch(law, 1, &b1[k], &bc[k]);
            time_batch(law, W, &wall, &cpu);
            for (w = 0, done = 0; w < W; ++w) done += results[w].status == TT_OK;
            printf("round %d law %s one_ns %.2f w1_ns %.2f wN_ns %.2f wN_cpu_ns %.2f completed %d of %d\n", r,
                   law_names[law], median3(one[0], one[1], one[2]) / steps, median3(b1[0], b1[1], b1[2]) / steps,
                   wall / steps / W, cpu / steps / W, done, W);
            fflush(stdout);
            (void)sink;
        }
}

static void rate(int law, double seconds)
{
    const double w0 = clock_ns(CLOCK_MONOTONIC), c0 = clock_ns(CLOCK_PROCESS_CPUTIME_ID);
    long runs = 0;
    while (clock_ns(CLOCK_MONOTONIC) - w0 < seconds * 1e9) {
        double wall, cpu;
        time_batch(law, W, &wall, &cpu);
        runs += W;
    }
    printf("rate 1 law %s runs %ld wall_s %.4f cpu_s %.4f\n", law_names[law], runs, (clock_ns(CLOCK_MONOTONIC) - w0) * 1e-9,
           (clock_ns(CLOCK_PROCESS_CPUTIME_ID) - c0) * 1e-9);
}

#ifdef TT_BATCH_PROFILE
static void profile(int law)
{
    static const char *const names[PROF_N] = {"reference", "law_front", "law_exp", "law_back", "row_and_stops",
                                              "exo", "exo_anchor_steps", "faults", "plant_rk4",
                                              "plant_trig_and_checks", "other"};
    const chunk *c = (const chunk *)(void *)((uintptr_t)((char *)work + ALIGN - 1) & ~(uintptr_t)(ALIGN - 1));
    const double steps = (double)sim.n_samples * W;
    double wall, cpu, t0, tick0, ns_per_tick, sum = 0;
    unsigned long long total;
    int k;
    t0 = clock_ns(CLOCK_MONOTONIC); /* the counter's rate against the clock, over 0.2 s */
    tick0 = (double)__rdtsc();
    while (clock_ns(CLOCK_MONOTONIC) - t0 < 2e8) {
    }
    ns_per_tick = (clock_ns(CLOCK_MONOTONIC) - t0) / ((double)__rdtsc() - tick0);
    {
        const unsigned long long a = __rdtsc();
        time_batch(law, W, &wall, &cpu);
        total = __rdtsc() - a;
    }
    for (k = 0; k < PROF_N; ++k)
        if (k != PROF_MISC) sum += (double)c->prof[k];
    printf("profile 1 law %s lanes %d total_ns %.2f", law_names[law], TT_BATCH_LANES, (double)total * ns_per_tick / steps);
    for (k = 0; k < PROF_N; ++k)
        printf(" %s %.2f", names[k],
               (k == PROF_MISC ? (double)total - sum : (double)c->prof[k]) * ns_per_tick / steps);
    printf("\n");
}
#endif

int main(int argc, char **argv)
{
    int law = 0;
    setup();
    if (argc >= 3) {
        for (law = 0; law < NLAWS; ++law)
            if (strcmp(argv[2], law_names[law]) == 0) break;
    }
    if (argc == 3 && strcmp(argv[1], "measure") == 0) {
        measure(atoi(argv[2]));
        return 0;
    }
    if (argc == 4 && strcmp(argv[1], "rate") == 0 && law < NLAWS) {
        rate(law, atof(argv[3]));
        return 0;
    }
#ifdef TT_BATCH_PROFILE
    if (argc == 3 && strcmp(argv[1], "profile") == 0 && law < NLAWS) {
        profile(law);
        return 0;
    }
#endif
    fprintf(stderr, "usage: bench_batch measure ROUNDS | rate LAW SECONDS | profile LAW (bench_batch_prof)\n");
    return 2;
}

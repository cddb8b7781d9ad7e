/*
 * bench_batch_vehicle.c - the vehicle's batch engine (tt_batch_vehicle.h) against the one-world loop
 * (tt_sim_run with tt_vehicle_model and tt_actuation_vehicle), 20 s runs at 1 kHz of
 * scenarios/vehicle_real.toml (every world term on: drag, 5 m/s wind with moderate Dryden
 * turbulence, rotor inertia, battery, ground) under RASTC. Prints lines "key value ...".
 *
 *   bench_batch_vehicle measure ROUNDS N   per round: the one-world loop (tt_sim_run logging t, e1,
 *                                          u and y_d, as tiltri.simulate.run_metrics has it log),
 *                                          median of 3 runs of world 0; the batch with 1 world,
 *                                          median of 3; the batch of N worlds, one call. Wall and
 *                                          CPU ns per world-step (a world-step: one controller
 *                                          sample and its plant step).
 *   bench_batch_vehicle rate SECONDS N     repeated N-world batches for SECONDS: runs and wall time
 *                                          (two of these pinned to two cores give the 2-core rate)
 *   bench_batch_vehicle profile N          (bench_batch_vehicle_prof, the engine built with
 *                                          TT_BATCH_PROFILE) one N-world batch: time stamp counter
 *                                          ticks per pass, as ns per world-step
 *
 * World w: the wind's seed w + 1; a state of charge at start in [0.8, 1]; the initial attitude
 * within +-3 deg; by w mod 4 no fault, the tail rotor at an effectiveness in [0.5, 0.9], the tail
 * servo stuck, or the rotor and a servo bias of 2 deg, from an onset in [5, 15] s (scenarios/vehicle_rotor_fault.toml,
 * vehicle_servo_fault.toml); the law's gains nominal. A world that stops is masked.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "tiltri/tiltri.h"
#include "paper_params.h"
#include "vehicle_params.h"

#ifdef TT_BATCH_PROFILE
/* the engine itself, with its pass counters, under other names */
#define tt_batch_vehicle_run tt_batch_vehicle_run_prof
#define tt_batch_vehicle_work_size tt_batch_vehicle_work_size_prof
#include "../../core/src/sim/batch_vehicle.c"
#endif

#define WMAX 1024
#define ROWS 20001

static tt_sim_params sim;
static tt_vehicle_params vehs[WMAX];
static tt_vehicle_fcs_params fcs;
static tt_vehicle_fcs_state fcs_states[WMAX];
static tt_rastc_params rastc;
static tt_rastc_state law_states[WMAX];
static tt_controller ctrls[WMAX];
static tt_batch_vehicle_world worlds[WMAX];
static tt_batch_vehicle_result results[WMAX];
static double work[(8 << 20) / sizeof(double)]; /* 8 MiB */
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
    uint64_t seed = 2025;
    const double w0 = sqrt(2.5 * 9.80665 / (3 * 2.0e-5));
    int w, i;
    paper_sim(&sim, 20.0);
    sim.theta_max = 1.5533430342749532; /* simulation.max_pitch_deg = 89 */
    paper_rastc(&rastc, 1);
    for (w = 0; w < WMAX; ++w) {
        tt_vehicle_params *v = &vehs[w];
        tt_batch_vehicle_world *wd = &worlds[w];
        const double onset = 5.0 + 10.0 * draw(&seed), eta = 0.5 + 0.4 * draw(&seed);
        vehicle_real(v, 1, 1 + (uint64_t)w);
        v->soc0 = 0.8 + 0.2 * draw(&seed);
        if (w % 4) {
            v->n_faults = 1;
            v->fault_t[0] = onset;
            for (i = 0; i < 3; ++i) v->fault_eta[0][i] = 1.0;
            if (w % 4 != 2) v->fault_eta[0][2] = eta;
            if (w % 4 == 2) v->fault_servo[0][2] = TT_SERVO_STUCK;
            if (w % 4 == 3) {
                v->fault_servo[0][2] = TT_SERVO_BIAS;
                v->fault_servo_value[0][2] = 2 * DEG;
            }
        }
        memset(wd, 0, sizeof *wd);
        for (i = 0; i < 3; ++i) wd->x0[i] = (-3.0 + 6.0 * draw(&seed)) * DEG;
        wd->x0[2] = 0;
        for (i = 0; i < 3; ++i) wd->x0[13 + i] = w0;
        wd->x0[19] = v->soc0;
        wd->sim = &sim;
        wd->vehicle = v;
        wd->fcs = &fcs;
        wd->fcs_state = &fcs_states[w];
        wd->law = &ctrls[w];
    }
    vehicle_fcs(&fcs, &vehs[0]);
}

/* the laws and flight control of worlds 0 .. n-1 back to their start */
static void reset(int n)
{
    int w;
    for (w = 0; w < n; ++w) {
        tt_rastc_init(&rastc, &law_states[w]);
        tt_controller_rastc(&ctrls[w], &rastc, &law_states[w]);
        tt_vehicle_fcs_init(&fcs, &fcs_states[w], 0);
    }
}

/* wall and CPU ns of one batch of n worlds (the reset outside the timing) */
static void time_batch(int n, double *wall, double *cpu)
{
    double w0, c0;
    reset(n);
    w0 = clock_ns(CLOCK_MONOTONIC);
    c0 = clock_ns(CLOCK_PROCESS_CPUTIME_ID);
    tt_batch_vehicle_run(n, worlds, results, work, sizeof work);
    *wall = clock_ns(CLOCK_MONOTONIC) - w0;
    *cpu = clock_ns(CLOCK_PROCESS_CPUTIME_ID) - c0;
}

/* wall ns of one one-world run of world 0 through tt_sim_run, logging what run_metrics logs */
static double time_one(double *sink)
{
    static tt_vehicle_work vw;
    tt_actuation act;
    tt_log log;
    tt_sim_report rep;
    tt_sim_plant plant;
    double t0;
    reset(1);
    tt_actuation_vehicle(&act, &fcs, &fcs_states[0]);
    memset(&log, 0, sizeof log);
    log.t = tl;
    log.e1 = e1l;
    log.u = ul;
    log.y_d = ydl;
    plant.model = &tt_vehicle_model;
    plant.params = &vehs[0];
    plant.work = &vw;
    t0 = clock_ns(CLOCK_MONOTONIC);
    tt_sim_run(&sim, &plant, worlds[0].x0, 0, &ctrls[0], &act, &log, &rep);
    t0 = clock_ns(CLOCK_MONOTONIC) - t0;
    *sink += tl[rep.rows - 1];
    return t0;
}

static void measure(int rounds, int n)
{
    const double steps = (double)sim.n_samples;
    int r, w, done;
    printf("lanes %d work_bytes %lu worlds %d\n", TT_BATCH_VEHICLE_LANES, tt_batch_vehicle_work_size(), n);
    for (r = 0; r < rounds; ++r) {
        double one[3], b1[3], bc[3], wall, cpu, sink = 0;
        int k;
        for (k = 0; k < 3; ++k) one[k] = time_one(&sink);
        for (k = 0; k < 3; ++k) time_batch(1, &b1[k], &bc[k]);
        time_batch(n, &wall, &cpu);
        double run = 0; /* the world-steps the batch ran: a world that stopped ran fewer */
        int cat[4] = {0, 0, 0, 0};
        for (w = 0, done = 0; w < n; ++w) {
            done += results[w].status == TT_OK;
            cat[w % 4] += results[w].status == TT_OK;
            run += (double)(results[w].rows > 0 ? results[w].rows - 1 : 0);
        }
        printf("round %d one_ns %.2f w1_ns %.2f wN_ns %.2f wN_cpu_ns %.2f completed %d of %d (by fault kind %d %d %d %d) "
               "steps_run %.0f\n", r, median3(one[0], one[1], one[2]) / steps, median3(b1[0], b1[1], b1[2]) / steps,
               wall / run, cpu / run, done, n, cat[0], cat[1], cat[2], cat[3], run);
        fflush(stdout);
        (void)sink;
    }
}

static void rate(double seconds, int n)
{
    const double w0 = clock_ns(CLOCK_MONOTONIC), c0 = clock_ns(CLOCK_PROCESS_CPUTIME_ID);
    long runs = 0;
    while (clock_ns(CLOCK_MONOTONIC) - w0 < seconds * 1e9) {
        double wall, cpu;
        time_batch(n, &wall, &cpu);
        runs += n;
    }
    printf("rate 1 runs %ld wall_s %.4f cpu_s %.4f\n", runs, (clock_ns(CLOCK_MONOTONIC) - w0) * 1e-9,
           (clock_ns(CLOCK_PROCESS_CPUTIME_ID) - c0) * 1e-9);
}

#ifdef TT_BATCH_PROFILE
static void profile(int n)
{
    const double steps = (double)sim.n_samples * n;
    double wall, cpu, ghz;
    unsigned long long total = 0;
    int q;
    {
        const double t0 = clock_ns(CLOCK_MONOTONIC);
        const unsigned long long r0 = __rdtsc();
        while (clock_ns(CLOCK_MONOTONIC) - t0 < 2e8) continue;
        ghz = (double)(__rdtsc() - r0) / (clock_ns(CLOCK_MONOTONIC) - t0);
    }
    reset(n);
    wall = clock_ns(CLOCK_MONOTONIC);
    cpu = clock_ns(CLOCK_PROCESS_CPUTIME_ID);
    tt_batch_vehicle_run(n, worlds, results, work, sizeof work);
    wall = clock_ns(CLOCK_MONOTONIC) - wall;
    cpu = clock_ns(CLOCK_PROCESS_CPUTIME_ID) - cpu;
    for (q = 0; q < PROF_N; ++q) total += chunk_of(work)->prof[q];
    for (q = 0; q < PROF_N; ++q)
        printf("pass %s ns %.2f\n", prof_names[q], (double)chunk_of(work)->prof[q] / ghz / steps);
    printf("total_passes_ns %.2f wall_ns %.2f cpu_ns %.2f\n", (double)total / ghz / steps, wall / steps, cpu / steps);
}
#endif

int main(int argc, char **argv)
{
    if (argc >= 4 && atoi(argv[3]) > WMAX) return 2;
    if (argc >= 3 && strcmp(argv[1], "profile") == 0 && atoi(argv[2]) > WMAX) return 2;
    setup();
    if (argc >= 4 && strcmp(argv[1], "measure") == 0) {
        measure(atoi(argv[2]), atoi(argv[3]));
        return 0;
    }
    if (argc >= 4 && strcmp(argv[1], "rate") == 0) {
        rate(atof(argv[2]), atoi(argv[3]));
        return 0;
    }
#ifdef TT_BATCH_PROFILE
    if (argc >= 3 && strcmp(argv[1], "profile") == 0) {
        profile(atoi(argv[2]));
        return 0;
    }
#endif
    fprintf(stderr, "usage: %s measure ROUNDS N | rate SECONDS N | profile N\n", argv[0]);
    return 2;
}

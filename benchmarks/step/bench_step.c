/*
 * bench_step.c - wall time of one controller step (rastc, rastc_nocuc, smc), and a fixed
 * number of rastc steps for instruction counting under callgrind.
 *
 *   bench_step            ns per step of each law: REPS repetitions PAUSE_MS apart, each the
 *                         median over BATCHES batches of BATCH calls, the laws interleaved
 *                         within a repetition; prints the median of the REPS repetitions and their
 *                         min and max, and exits 1 (printing MISSED) when rastc misses its
 *                         target: 250 ns in double, 150 ns in float
 *   bench_step count N    N rastc steps only (run under valgrind --tool=callgrind)
 *
 * Inputs are a smooth synthetic flight (attitude within a few degrees, rates within
 * 1 rad/s) precomputed before timing, so the loop times the law alone. Wall time
 * (CLOCK_MONOTONIC); the process CPU time over all repetitions is printed beside it, so
 * that time lost to other processes shows as CPU / wall under 100 %.
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime, nanosleep */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "tiltri/tiltri.h"
#include "paper_params.h"

#define BATCH 1000
#define BATCHES 301
#define REPS 7
#define PAUSE_MS 500 /* between repetitions, so that they sample several seconds of the machine */
#define NLAWS 3

static double clock_ns(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

static double now_ns(void) { return clock_ns(CLOCK_MONOTONIC); }

static void pause_ms(long ms)
{
    struct timespec ts;
    ts.tv_sec = ms / 1000;
    ts.tv_nsec = (ms % 1000) * 1000000L;
    nanosleep(&ts, NULL);
}

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static tt_meas inputs[BATCH];

static void make_inputs(void)
{
    int k, i;
    for (k = 0; k < BATCH; ++k) {
        const double t = 1e-3 * k;
        for (i = 0; i < 3; ++i) {
            inputs[k].Z[i] = (tt_real)(0.05 * sin(1.3 * t + i));
            inputs[k].Omega[i] = (tt_real)(0.8 * cos(2.1 * t + 2 * i));
        }
    }
}

static volatile double sink;

/* median ns per step of an initialised controller, called as the simulation loop calls it */
static double time_law(const tt_controller *c)
{
    tt_ref ref;
    tt_output out;
    double per[BATCHES];
    int b, k;
    memset(&ref, 0, sizeof ref);
    for (b = 0; b < BATCHES; ++b) {
        const double t0 = now_ns();
        for (k = 0; k < BATCH; ++k) c->step(c->params, c->state, &inputs[k], &ref, TT_R(1e-3), &out);
        per[b] = (now_ns() - t0) / BATCH;
        sink += (double)out.u[0];
    }
    qsort(per, BATCHES, sizeof per[0], cmp);
    return per[BATCHES / 2];
}

static double time_rastc(int cuc)
{
    tt_rastc_params p;
    tt_rastc_state s;
    tt_controller c;
    paper_rastc(&p, cuc);
    if (tt_rastc_init(&p, &s) != TT_OK) return -1;
    tt_controller_rastc(&c, &p, &s);
    return time_law(&c);
}

static double time_smc(void)
{
    tt_smc_params p;
    tt_smc_state s;
    tt_controller c;
    paper_smc(&p);
    if (tt_smc_init(&p, &s) != TT_OK) return -1;
    tt_controller_smc(&c, &p, &s);
    return time_law(&c);
}

int main(int argc, char **argv)
{
    const char *prec = sizeof(tt_real) == sizeof(float) ? "float" : "double";
    make_inputs();
    if (argc == 3 && strcmp(argv[1], "count") == 0) {
        tt_rastc_params p;
        tt_rastc_state s;
        tt_ref ref;
        tt_output out;
        long n = atol(argv[2]), k;
        paper_rastc(&p, 1);
        memset(&ref, 0, sizeof ref);
        tt_rastc_init(&p, &s);
        for (k = 0; k < n; ++k) tt_rastc_step(&p, &s, &inputs[k % BATCH], &ref, TT_R(1e-3), &out);
        printf("%ld rastc steps (%s), u0 = %g\n", n, prec, (double)out.u[0]);
        return 0;
    }
    {
        static const char *const names[NLAWS] = {"rastc", "rastc_nocuc", "smc"};
        const double target = sizeof(tt_real) == sizeof(float) ? 150.0 : 250.0;
        double per[NLAWS][REPS], cpu0, wall0, cpu = 0, wall = 0;
        int r, l, ok;
        for (r = 0; r < REPS; ++r) {
            if (r > 0) pause_ms(PAUSE_MS);
            cpu0 = clock_ns(CLOCK_PROCESS_CPUTIME_ID);
            wall0 = now_ns();
            per[0][r] = time_rastc(1);
            per[1][r] = time_rastc(0);
            per[2][r] = time_smc();
            cpu += clock_ns(CLOCK_PROCESS_CPUTIME_ID) - cpu0;
            wall += now_ns() - wall0;
        }
        printf("controller step, %s: median of %d repetitions (min, max), each the median of %d batches of %d "
               "calls, %d ms apart; process CPU / wall %.0f %%\n", prec, REPS, BATCHES, BATCH, PAUSE_MS, 100 * cpu / wall);
        for (l = 0; l < NLAWS; ++l) {
            for (r = 0; r < REPS; ++r)
                if (per[l][r] < 0) {
                    printf("  %s: init failed\n", names[l]);
                    return 2;
                }
            qsort(per[l], REPS, sizeof per[l][0], cmp);
            printf("  %-11s %7.1f ns (min %.1f, max %.1f)", names[l], per[l][REPS / 2], per[l][0], per[l][REPS - 1]);
            if (l == 0) printf("   [target <= %.0f ns]", target);
            printf("\n");
        }
        ok = per[0][REPS / 2] <= target;
        if (ok)
            printf("  target met\n");
        else
            printf("  MISSED: rastc %s step %.1f ns > %.0f ns\n", prec, per[0][REPS / 2], target);
        return ok ? 0 : 1;
    }
}

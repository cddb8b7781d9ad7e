/*
 * bench_step.c - wall time of one controller step (rastc, rastc_nocuc, smc), and a fixed
 * number of rastc steps for instruction counting under callgrind.
 *
 *   bench_step            median ns per step of each law, over 301 batches of 1000 calls
 *   bench_step count N    N rastc steps only (run under valgrind --tool=callgrind)
 *
 * Inputs are a smooth synthetic flight (attitude within a few degrees, rates within
 * 1 rad/s) precomputed before timing, so the loop times the law alone.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "tiltri/tiltri.h"
#include "paper_params.h"

#define BATCH 1000
#define BATCHES 301

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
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

static double sink;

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
    printf("controller step, %s, median of %d batches of %d calls\n", prec, BATCHES, BATCH);
    printf("  rastc       %7.1f ns\n", time_rastc(1));
    printf("  rastc_nocuc %7.1f ns\n", time_rastc(0));
    printf("  smc         %7.1f ns\n", time_smc());
    return sink == 12345.0;
}

/* test_command.c - set-points, minimum-jerk transitions and piecewise-cubic trajectories. */
#include <stdlib.h>

#include "tt_test.h"

#ifdef TT_SINGLE_PRECISION
#define TOL 2e-6
#else
#define TOL 1e-12
#endif

static void setpoints(tt_command *c, double transition)
{
    memset(c, 0, sizeof *c);
    c->n_steps = 2;
    c->t_step[0] = 1.0;
    c->t_step[1] = 4.0;
    c->value[0][0] = 0.1; c->value[0][1] = -0.2; c->value[0][2] = 0.0;
    c->value[1][0] = -0.3; c->value[1][1] = 0.2; c->value[1][2] = 0.5;
    c->value[2][0] = 0.0; c->value[2][1] = 0.0; c->value[2][2] = 0.0;
    c->transition = transition;
}

static void test_raw_steps(void)
{
    tt_command c;
    tt_ref r;
    setpoints(&c, 0.0);
    CHECK(tt_command_check(&c) == TT_OK);
    tt_command_eval(&c, 1.0, &r); /* the first value holds at the step time itself */
    CHECK_CLOSE(r.yd[0], 0.1, TOL);
    tt_command_eval(&c, 1.0 + 1e-9, &r);
    CHECK_CLOSE(r.yd[0], -0.3, TOL);
    CHECK(r.yd_dot[0] == 0 && r.yd_ddot[0] == 0);
}

/* y, y_dot, y_ddot of the minimum-jerk move from a to b started at t0, lasting T, at t */
static void min_jerk(double a, double b, double t0, double T, double t, double *y)
{
    const double s = (t - t0) / T, d = b - a;
    y[0] = a + d * (10 * pow(s, 3) - 15 * pow(s, 4) + 6 * pow(s, 5));
    y[1] = d * (30 * pow(s, 2) - 60 * pow(s, 3) + 30 * pow(s, 4)) / T;
    y[2] = d * (60 * s - 180 * pow(s, 2) + 120 * pow(s, 3)) / (T * T);
}

static void test_min_jerk(void)
{
    tt_command c;
    tt_ref r;
    double y[3], t;
    int k, j;
    setpoints(&c, 0.8);
    CHECK(tt_command_check(&c) == TT_OK);
    for (j = 0; j <= 400; ++j) {
        t = 1.0 + 0.8 * j / 400.0;
        tt_command_eval(&c, t, &r);
        for (k = 0; k < 3; ++k) {
            min_jerk(c.value[0][k], c.value[1][k], 1.0, 0.8, t, y);
            CHECK_CLOSE(r.yd[k], y[0], TOL);
            CHECK_CLOSE(r.yd_dot[k], y[1], TOL * 10);
            CHECK_CLOSE(r.yd_ddot[k], y[2], TOL * 100);
        }
    }
    /* the ends: start value with zero rate and acceleration, final value likewise */
    tt_command_eval(&c, 1.0, &r);
    for (k = 0; k < 3; ++k) {
        CHECK_CLOSE(r.yd[k], c.value[0][k], TOL);
        CHECK(r.yd_dot[k] == 0 && r.yd_ddot[k] == 0);
    }
    tt_command_eval(&c, 1.8, &r);
    for (k = 0; k < 3; ++k) {
        CHECK_CLOSE(r.yd[k], c.value[1][k], TOL);
        CHECK(r.yd_dot[k] == 0 && r.yd_ddot[k] == 0);
    }
    tt_command_eval(&c, 1.8 - 1e-7, &r); /* continuous into the hold */
    for (k = 0; k < 3; ++k) {
        CHECK_CLOSE(r.yd[k], c.value[1][k], 1e-6);
        CHECK_CLOSE(r.yd_dot[k], 0.0, 1e-5);
    }
    tt_command_eval(&c, 1.4, &r); /* halfway: half the move, at the peak rate 15/8 d/T, no acceleration */
    CHECK_CLOSE(r.yd[0], -0.1, TOL);
    CHECK_CLOSE(r.yd_dot[0], 1.875 * (-0.4) / 0.8, TOL * 10);
    CHECK_CLOSE(r.yd_ddot[0], 0.0, TOL * 100);
    setpoints(&c, 3.5); /* steps 3 s apart cannot hold a 3.5 s transition */
    CHECK(tt_command_check(&c) == TT_ERR_PARAM);
    setpoints(&c, -1.0);
    CHECK(tt_command_check(&c) == TT_ERR_PARAM);
}

/* A trajectory whose cubics all come from one global cubic per axis: every interval must give it
 * back exactly, which checks the coefficient layout, Horner's scheme and the bisection. */
#define NK 1001
static double tk[NK], cf[(NK - 1) * 12];

static double poly(int k, double t, int der)
{
    const double a = 0.01 * (k + 1), b = -0.05, cc = 0.2 * k, d = 0.3 - 0.1 * k;
    if (der == 0) return ((a * t + b) * t + cc) * t + d;
    if (der == 1) return (3 * a * t + 2 * b) * t + cc;
    return 6 * a * t + 2 * b;
}

static void test_trajectory(void)
{
    tt_command c;
    tt_ref r;
    long i;
    int k, j;
    memset(&c, 0, sizeof c);
    for (i = 0; i < NK; ++i) tk[i] = 0.5 + 0.01 * (double)i + 0.004 * sin((double)i); /* uneven spacing */
    for (i = 0; i + 1 < NK; ++i)
        for (k = 0; k < 3; ++k) { /* Taylor coefficients of the global cubic at tk[i] */
            double *a = cf + (3 * i + k) * 4, t0 = tk[i];
            a[0] = 0.01 * (k + 1);
            a[1] = poly(k, t0, 2) / 2.0;
            a[2] = poly(k, t0, 1);
            a[3] = poly(k, t0, 0);
        }
    c.n_knots = NK;
    c.t_knot = tk;
    c.coef = cf;
    CHECK(tt_command_check(&c) == TT_OK);
    for (j = 0; j < 5000; ++j) {
        const double t = tk[0] + (tk[NK - 1] - tk[0]) * (j + 0.5) / 5000.0;
        tt_command_eval(&c, t, &r);
        for (k = 0; k < 3; ++k) {
            CHECK_CLOSE(r.yd[k], poly(k, t, 0), 1e-10 + TOL);
            CHECK_CLOSE(r.yd_dot[k], poly(k, t, 1), 1e-10 + TOL * 10);
            CHECK_CLOSE(r.yd_ddot[k], poly(k, t, 2), 1e-10 + TOL * 10);
        }
    }
    for (i = 0; i < NK; i += 97) { /* at the knots themselves */
        tt_command_eval(&c, tk[i], &r);
        CHECK_CLOSE(r.yd[1], poly(1, tk[i], 0), 1e-10 + TOL);
    }
    tt_command_eval(&c, 0.0, &r); /* held before the first knot and after the last */
    CHECK_CLOSE(r.yd[2], poly(2, tk[0], 0), 1e-10 + TOL);
    CHECK(r.yd_dot[2] == 0 && r.yd_ddot[2] == 0);
    tt_command_eval(&c, 100.0, &r);
    CHECK_CLOSE(r.yd[2], poly(2, tk[NK - 1], 0), 1e-9 + TOL);
    CHECK(r.yd_dot[2] == 0 && r.yd_ddot[2] == 0);

    { /* the cursor gives the bisection's result bit for bit: along a run, with jumps back and ahead */
        long cursor = 0, same = 0, calls = 0;
        tt_ref a;
        double t = 0.0;
        for (j = 0; j < 30000; ++j) {
            t = (j % 7000 == 6999) ? tk[(j * 37) % NK] : (j % 5000 == 4999 ? 0.3 : t + 0.0004 * (1 + j % 3));
            tt_command_eval(&c, t, &r);
            tt_command_eval_at(&c, t, &cursor, &a);
            ++calls;
            same += memcmp(&r, &a, sizeof r) == 0;
            CHECK(cursor >= 0 && cursor < NK - 1);
        }
        CHECK(same == calls);
        cursor = NK + 5; /* a cursor out of range is not trusted */
        tt_command_eval_at(&c, 1.234, &cursor, &a);
        tt_command_eval(&c, 1.234, &r);
        CHECK(memcmp(&r, &a, sizeof r) == 0 && tk[cursor] <= 1.234 && 1.234 < tk[cursor + 1]);
    }

    c.n_knots = 1;
    CHECK(tt_command_check(&c) == TT_ERR_PARAM);
    c.n_knots = NK;
    c.coef = NULL;
    CHECK(tt_command_check(&c) == TT_ERR_NULL);
    c.coef = cf;
    tk[10] = tk[9];
    CHECK(tt_command_check(&c) == TT_ERR_PARAM);
    tk[10] = 0.5 + 0.1 + 0.004 * sin(10.0);
    cf[77] = NAN;
    CHECK(tt_command_check(&c) == TT_ERR_PARAM);
}

int main(void)
{
    test_raw_steps();
    test_min_jerk();
    test_trajectory();
    TEST_MAIN_END();
}

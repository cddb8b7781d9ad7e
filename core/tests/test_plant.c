/* test_plant.c - the plant and its RK4 against physics invariants and analytic solutions. */
#include <float.h>

#include "tt_test.h"

static void quiet_plant(tt_plant_params *p, double J0, double J1, double J2)
{
    memset(p, 0, sizeof *p);
    p->J[0] = J0; p->J[1] = J1; p->J[2] = J2;
    p->K_u[0] = p->K_u[1] = p->K_u[2] = 1.0;
    p->zeta_decay = 1.0;
}

static void run(const tt_plant_params *p, double x[TT_PLANT_NX], double h, long n)
{
    const double u[3] = {0, 0, 0};
    tt_plant_exo e;
    long i;
    tt_plant_exogenous(p, 0.0, &e);
    for (i = 0; i < n; ++i) CHECK(tt_plant_rk4_step(p, (double)i * h, h, u, &e, &e, x) == TT_OK);
}

/* Torque-free rigid body: kinetic energy and |J Omega| are invariants. */
static void test_torque_free_invariants(void)
{
    tt_plant_params p;
    double x[TT_PLANT_NX] = {0, 0, 0, 2.0, 0.1, 0.1, 0};
    double E0, H0, E1, H1;
    quiet_plant(&p, 0.1, 0.2, 0.3);
    E0 = 0.5 * (0.1 * x[3] * x[3] + 0.2 * x[4] * x[4] + 0.3 * x[5] * x[5]);
    H0 = sqrt(pow(0.1 * x[3], 2) + pow(0.2 * x[4], 2) + pow(0.3 * x[5], 2));
    run(&p, x, 1e-3, 10000);
    E1 = 0.5 * (0.1 * x[3] * x[3] + 0.2 * x[4] * x[4] + 0.3 * x[5] * x[5]);
    H1 = sqrt(pow(0.1 * x[3], 2) + pow(0.2 * x[4], 2) + pow(0.3 * x[5], 2));
    CHECK_CLOSE(E1 / E0, 1.0, 1e-10);
    CHECK_CLOSE(H1 / H0, 1.0, 1e-10);
}

/* Axisymmetric body J = diag(a, a, c): Omega3 constant, (Omega1, Omega2) rotate at
 * lambda = (c - a) Omega3 / a. Global RK4 error must fall ~16x per halving of h. */
static double axisym_error(double h)
{
    const double a = 0.1, c = 0.2, T = 2.0, w1 = 0.3, w2 = 0.2, n = 1.0;
    const double lam = (c - a) * n / a;
    tt_plant_params p;
    double x[TT_PLANT_NX] = {0, 0, 0, w1, w2, n, 0};
    quiet_plant(&p, a, a, c);
    run(&p, x, h, (long)(T / h + 0.5));
    return fabs(x[3] - (w1 * cos(lam * T) - w2 * sin(lam * T)))
         + fabs(x[4] - (w1 * sin(lam * T) + w2 * cos(lam * T))) + fabs(x[5] - n);
}

static void test_rk4_order(void)
{
    const double e1 = axisym_error(0.04), e2 = axisym_error(0.02), e3 = axisym_error(0.01);
    printf("rk4 errors %.3e %.3e %.3e ratios %.2f %.2f\n", e1, e2, e3, e1 / e2, e2 / e3);
    CHECK(e1 / e2 > 14.0 && e1 / e2 < 18.0);
    CHECK(e2 / e3 > 14.0 && e2 / e3 < 18.0);
}

/* At rest, zeta_dot = -a zeta + F sin(w t) has a closed-form solution. */
static void test_zeta_analytic(void)
{
    const double a = 1.0, F = 0.5, w = 1.0, z0 = 0.3, T = 5.0;
    tt_plant_params p;
    double x[TT_PLANT_NX] = {0, 0, 0, 0, 0, 0, z0}, exact;
    quiet_plant(&p, 0.1, 0.2, 0.1);
    p.zeta_decay = a; p.zeta_gain = 1.0; p.zeta_forcing_amp = F; p.zeta_forcing_freq = w;
    run(&p, x, 1e-3, 5000);
    exact = (z0 + F * w / (a * a + w * w)) * exp(-a * T) + F * (a * sin(w * T) - w * cos(w * T)) / (a * a + w * w);
    CHECK_CLOSE(x[6], exact, 1e-12);
}

/* One derivative against hand-computed values of (3), (67), (68). */
static void test_deriv_hand(void)
{
    tt_plant_params p;
    tt_plant_exo e;
    const double x[TT_PLANT_NX] = {0, 0, 0, 0, 0, 0, 0.5}, u[3] = {1, 2, 3};
    double dx[TT_PLANT_NX];
    paper_plant(&p);
    tt_plant_exogenous(&p, 0.0, &e); /* d_tau(0) = [0, 0.5, 0], sin(0) = 0 */
    tt_plant_deriv(&p, 0.0, &e, x, u, dx);
    CHECK_CLOSE(dx[3], (0.9 * 1 + 0.15) / 0.1, 1e-12);
    CHECK_CLOSE(dx[4], (0.9 * 2 + 0.15 - 0.5) / 0.2, 1e-12);
    CHECK_CLOSE(dx[5], (0.9 * 3 + 0.15) / 0.1, 1e-12);
    CHECK_CLOSE(dx[6], -0.5, 1e-15);
    CHECK(tt_plant_params_check(&p) == TT_OK);
    p.K_u[1] = 0.0;
    CHECK(tt_plant_params_check(&p) == TT_ERR_PARAM);
    p.K_u[1] = 1.0; p.J[2] = -0.1;
    CHECK(tt_plant_params_check(&p) == TT_ERR_PARAM);
}

/* The recurrence of tt_plant_exo_seq stays on sin() over long runs, slow and fast tones. */
static void test_exo_sequence_matches_sin(void)
{
    const double halves[2] = {5e-4, 5e-2};
    int c;
    for (c = 0; c < 2; ++c) {
        tt_plant_params p;
        tt_plant_exo_seq q;
        tt_plant_exo a, b;
        double worst = 0;
        long k;
        int i;
        paper_plant(&p);
        p.dist_freq[2] = 37.0; /* w half up to 1.85 rad */
        p.dist_offset[0] = 0.3;
        tt_plant_exo_seq_init(&p, halves[c], &q, &a);
        for (k = 1; k <= 200000; ++k) {
            tt_plant_exo_seq_next(&p, &q, &a);
            tt_plant_exogenous(&p, (double)k * halves[c], &b);
            for (i = 0; i < 3; ++i) worst = fmax(worst, fabs(a.d_tau[i] - b.d_tau[i]));
            worst = fmax(worst, fabs(a.sin_lambda - b.sin_lambda));
            worst = fmax(worst, fabs(a.zeta_forcing - b.zeta_forcing));
        }
        /* sin() itself is only as exact as its argument w t + phase, whose rounding grows with t */
        printf("exo sequence, half step %g s: worst deviation from sin() %.2e\n", halves[c], worst);
        CHECK(worst < 1e-14 + 4 * DBL_EPSILON * 37.0 * 200000 * halves[c]);
    }
}

/* The torque-level plant behind tt_plant_model keeps the trig of the state each step ends at, for
 * its truth and its next step: the truth and the steps are bit for bit those of a work that keeps
 * nothing (its trig_ok cleared before every call), and a state changed between the calls (a
 * roll of -0 for +0 included: sin(-0) = -0) is not read through the kept trig. */
static void test_kept_trig_is_the_trig_of_the_state(void)
{
    const tt_plant_model *m = &tt_attitude_model;
    const double h = 1e-3, u[3] = {0.02, -0.01, 0.005};
    tt_plant_params p;
    tt_attitude_work wk, wf;
    tt_truth a, b;
    double xk[TT_PLANT_NX] = {0.1, -0.2, 0.3, 0.05, -0.04, 0.02, 0}, xf[TT_PLANT_NX];
    long i;
    int j, same = 1, ok = 1;
    quiet_plant(&p, 0.1, 0.2, 0.1); /* open loop: the paper's disturbances would tip it over */
    memcpy(xf, xk, sizeof xf);
    m->start(&p, h, &wk);
    m->start(&p, h, &wf);
    for (i = 0; i < 1000; ++i) {
        if (i == 700) xk[0] = xf[0] = 0.25;   /* a state set between the steps */
        if (i == 900) xk[1] = xf[1] = 0.0;
        if (i == 901) xk[1] = xf[1] = -0.0;   /* equal to the kept 0, not bit for bit */
        m->truth(&p, &wk, xk, &a);
        wf.trig_ok = 0;
        m->truth(&p, &wf, xf, &b);
        same &= memcmp(&a, &b, sizeof a) == 0;
        ok &= m->step(&p, &wk, i, h, u, xk) == TT_OK;
        wf.trig_ok = 0;
        ok &= m->step(&p, &wf, i, h, u, xf) == TT_OK;
        for (j = 0; j < TT_PLANT_NX; ++j) same &= memcmp(&xk[j], &xf[j], sizeof xk[j]) == 0;
    }
    printf("kept trig: 1000 steps, final roll %.3f pitch %.3f, identical %d\n", xk[0], xk[1], same);
    CHECK(ok && same);
    CHECK(wk.trig_ok && memcmp(wk.trig_at, xk, sizeof wk.trig_at) == 0);
    wk.trig_at[1] = 0.0; /* kept at a pitch of +0 ... */
    wk.trig[2] = 0.0;
    wk.trig[3] = 1.0;
    xk[1] = -0.0;        /* ... read at -0 */
    m->truth(&p, &wk, xk, &a);
    CHECK(a.specific_force[0] == 0.0 && signbit(a.specific_force[0])); /* g sin(-0) = -0: recomputed */
}

int main(void)
{
    test_kept_trig_is_the_trig_of_the_state();
    test_exo_sequence_matches_sin();
    test_torque_free_invariants();
    test_rk4_order();
    test_zeta_analytic();
    test_deriv_hand();
    TEST_MAIN_END();
}

/* test_laws.c - properties of the RASTC and SMC laws. Runs in both precisions. */
#include "tt_test.h"

#ifdef TT_SINGLE_PRECISION
#define RTOL 1e-5
#else
#define RTOL 1e-13
#endif

static void test_chi(void)
{
    tt_real e2[3] = {0, 0, 0}, c1[3], c2[3];
    const double scales[] = {1.0, 1e-10, 1e-20, 1e-30};
    int i, k;
    tt_st_chi(2, 1, e2, c1, c2);
    for (i = 0; i < 3; ++i) CHECK(c1[i] == 0 && c2[i] == 0);
    /* e2 = s (3, 4, 0)/5: |e2| = s, so chi1 = 2 sqrt(s) n + s n, chi2 = 2 n + 3 sqrt(s) n + s n */
    for (k = 0; k < 4; ++k) {
        const double s = scales[k], n[3] = {0.6, 0.8, 0.0};
        for (i = 0; i < 3; ++i) e2[i] = (tt_real)(s * n[i]);
        tt_st_chi(2, 1, e2, c1, c2);
        for (i = 0; i < 3; ++i) {
            CHECK(tt_isfinite(c1[i]) && tt_isfinite(c2[i]));
            CHECK_CLOSE(c1[i], (2 * sqrt(s) + s) * n[i], 1e-5 * sqrt(s) + 1e-300);
            CHECK_CLOSE(c2[i], (2 + 3 * sqrt(s) + s) * n[i], 1e-5);
        }
    }
}

static void test_phi_hand(void)
{
    tt_rastc_params p;
    tt_real zn[TT_RBF_INPUTS] = {0, 0, 0, 0, 0, 0, 0}, phi[TT_RBF_MAX_NODES];
    paper_rastc(&p, 1);
    tt_rbf_phi(&p, zn, phi);
    CHECK_CLOSE(phi[4], exp(-7.0), RTOL * exp(-7.0)); /* mu = -1 */
    CHECK_CLOSE(phi[5], exp(-7.0), RTOL * exp(-7.0)); /* mu = +1 */
    CHECK(phi[9] == 0); /* mu = 5: exponent -175 is below TT_PHI_LOG_MIN = -40, exactly 0 */
    zn[0] = 1; zn[6] = 2;
    tt_rbf_phi(&p, zn, phi);
    CHECK_CLOSE(phi[5], exp(-(0.0 + 5 * 1.0 + 1.0)), RTOL); /* (1-1)^2 + 5 (0-1)^2 + (2-1)^2 */
}

/* The measurements of the saturation tests: a wandering attitude that keeps a 0.05 N m limit busy. */
static void saturating_meas(int k, tt_meas *m, tt_ref *ref)
{
    const double t = 1e-3 * k;
    set_meas(m, -0.03 + 0.01 * sin(t), 0.03 * cos(3 * t), 0.02 * sin(2 * t), 0.2 * sin(7 * t), -0.1 * cos(t), 0.05);
    memset(ref, 0, sizeof *ref);
    ref->yd[0] = TT_R(0.05);
    ref->yd[2] = TT_R(-0.03);
}

/* +1 / -1 where u_i sits at its upper / lower limit, 0 elsewhere; checks |u_i| <= u_max_i. */
static int saturation_of(const tt_output *out, const tt_outer_params *o, int i)
{
    CHECK(tt_fabs(out->u[i]) <= o->u_max[i]);
    return out->u[i] >= o->u_max[i] ? 1 : (out->u[i] <= -o->u_max[i] ? -1 : 0);
}

/* Either side of the activation floor TT_PHI_LOG_MIN: exp() above it, exactly 0 at and below. */
static void test_phi_floor(void)
{
    tt_rastc_params p;
    tt_real zn[TT_RBF_INPUTS], phi[TT_RBF_MAX_NODES];
    const double args[4] = {-39.5, -39.99, -40.01, -60.0};
    int k, i;
    paper_rastc(&p, 1);
    for (k = 0; k < 4; ++k) {
        /* every input equal to z: |Z_N - mu_9|^2 = 7 (z - 5)^2 = -args[k] */
        const tt_real z = (tt_real)(5.0 - sqrt(-args[k] / 7.0));
        double arg;
        for (i = 0; i < TT_RBF_INPUTS; ++i) zn[i] = z;
        tt_rbf_phi(&p, zn, phi);
        arg = -7.0 * ((double)z - 5.0) * ((double)z - 5.0);
        if (arg > (double)TT_PHI_LOG_MIN + 1e-3) CHECK_CLOSE(phi[9], exp(arg), 1e3 * RTOL * exp(arg));
        else if (arg < (double)TT_PHI_LOG_MIN - 1e-3) CHECK(phi[9] == 0);
        CHECK(k < 2 ? phi[9] > 0 : phi[9] == 0);
    }
}

/* reset returns a state that has run to the state init gave, byte for byte. */
static void test_reset_restores_the_initial_state(void)
{
    tt_rastc_params p;
    tt_rastc_state s, fresh;
    tt_smc_params q;
    tt_smc_state qs, qfresh;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int k;
    paper_rastc(&p, 1);
    p.th1_0 = TT_R(0.3);
    p.r0 = TT_R(2.0);
    p.Theta0[2][1] = TT_R(0.125);
    paper_smc(&q);
    memset(&s, 0x5a, sizeof s);
    memset(&fresh, 0xa5, sizeof fresh);
    memset(&qs, 0x5a, sizeof qs);
    memset(&qfresh, 0xa5, sizeof qfresh);
    CHECK(tt_rastc_init(&p, &fresh) == TT_OK && tt_rastc_init(&p, &s) == TT_OK);
    CHECK(tt_smc_init(&q, &qfresh) == TT_OK && tt_smc_init(&q, &qs) == TT_OK);
    memset(&ref, 0, sizeof ref);
    ref.yd[0] = TT_R(0.05);
    for (k = 0; k < 200; ++k) {
        set_meas(&m, 0.01 * sin(0.01 * k), -0.02, 0.01, 0.3, -0.1 * cos(0.02 * k), 0.05);
        CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        CHECK(tt_smc_step(&q, &qs, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    }
    CHECK(memcmp(&s, &fresh, sizeof s) != 0 && memcmp(&qs, &qfresh, sizeof qs) != 0); /* they moved */
    tt_rastc_reset(&p, &s);
    tt_smc_reset(&q, &qs);
    CHECK(memcmp(&s, &fresh, sizeof s) == 0);
    CHECK(memcmp(&qs, &qfresh, sizeof qs) == 0);
    CHECK(s.th1_hat == TT_R(0.3) && s.r == TT_R(2.0) && s.Theta_hat[2][1] == TT_R(0.125));
}

/* The parameter checks name the member they reject. */
static void test_checks_name_the_member(void)
{
    tt_rastc_params p;
    tt_smc_params q;
    const char *field = 0;
    paper_rastc(&p, 1);
    CHECK(tt_rastc_check(&p, &field) == TT_OK && field == 0);
    p.kappa = -1;
    CHECK(tt_rastc_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "kappa") == 0);
    paper_rastc(&p, 1);
    p.outer.k1[2] = 0;
    CHECK(tt_rastc_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "outer.k1") == 0);
    paper_rastc(&p, 1);
    p.Gamma_Theta = (tt_real)INFINITY;
    CHECK(tt_rastc_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "Gamma_Theta") == 0);
    paper_rastc(&p, 1);
    p.Theta0[3][2] = (tt_real)NAN;
    CHECK(tt_rastc_check(&p, &field) == TT_ERR_PARAM && strcmp(field, "Theta0") == 0);
    paper_smc(&q);
    q.eta[1] = 0;
    CHECK(tt_smc_check(&q, &field) == TT_ERR_PARAM && strcmp(field, "eta") == 0);
    CHECK(tt_smc_check(&q, 0) == TT_ERR_PARAM); /* field may be NULL */
}

/* SMC under a torque limit: with anti-windup e0 never moves deeper into saturation; without
 * it, it does (so the check below can fail). */
static int smc_windup_moves(int anti_windup)
{
    tt_smc_params q;
    tt_smc_state s, prev;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int k, i, deeper = 0, saturated = 0;
    paper_smc(&q);
    q.outer.u_max[0] = q.outer.u_max[1] = q.outer.u_max[2] = TT_R(0.05);
    q.outer.anti_windup = anti_windup;
    CHECK(tt_smc_init(&q, &s) == TT_OK);
    for (k = 0; k < 3000; ++k) {
        saturating_meas(k, &m, &ref);
        prev = s;
        CHECK(tt_smc_step(&q, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        for (i = 0; i < 3; ++i) {
            const int sat = saturation_of(&out, &q.outer, i);
            if (!sat) continue;
            ++saturated;
            if (sat * -(s.e0[i] - prev.e0[i]) > 0) ++deeper; /* du_i/de0_i < 0 */
        }
    }
    CHECK(saturated > 1000);
    return deeper;
}

static void test_smc_anti_windup(void)
{
    CHECK(smc_windup_moves(1) == 0);
    CHECK(smc_windup_moves(0) > 100);
}

static void test_rastc_zero_error(void)
{
    tt_rastc_params p;
    tt_rastc_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int i;
    paper_rastc(&p, 1);
    CHECK(tt_rastc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    ref.yd[0] = TT_R(0.05); ref.yd[2] = TT_R(-0.03);
    set_meas(&m, 0.05, 0, -0.03, 0, 0, 0); /* e1 = 0, e0 = 0 -> x2c = 0, e2 = 0 */
    CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    for (i = 0; i < 3; ++i) {
        CHECK(out.e2[i] == 0);
        CHECK(out.u[i] == 0); /* Theta_hat(0) = 0 and every other term vanishes */
    }
}

static void test_th2_relation_and_r(void)
{
    tt_rastc_params p;
    tt_rastc_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int k;
    paper_rastc(&p, 1);
    CHECK(tt_rastc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    for (k = 0; k < 2000; ++k) {
        const double t = 1e-3 * k;
        set_meas(&m, 0.1 * sin(t), 0.05 * cos(2 * t), 0.02, 0.3 * sin(5 * t), -0.2, 0.1 * cos(t));
        CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        CHECK_CLOSE(out.th2_hat, p.kappa + 4 * p.eps1 * p.eps1 + 2 * p.eps1 * out.th1_hat, RTOL * 10);
        CHECK(out.r >= 0 && out.th1_hat >= 0);
    }
}

static void test_hardening(void)
{
    tt_rastc_params p;
    tt_rastc_state s, before;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    tt_real last[3];
    int i;
    paper_rastc(&p, 1);
    CHECK(tt_rastc_init(&p, &s) == TT_OK);
    memset(&ref, 0, sizeof ref);
    set_meas(&m, 0.02, -0.01, 0.03, 0.1, 0.2, -0.1);
    CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    for (i = 0; i < 3; ++i) last[i] = out.u[i];
    before = s;

    m.Omega[1] = (tt_real)NAN;
    CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_INPUT_NONFINITE);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
    m.Omega[1] = TT_R(0.2);
    ref.yd[0] = (tt_real)INFINITY;
    CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_INPUT_NONFINITE);
    ref.yd[0] = 0;
    CHECK(tt_rastc_step(&p, &s, &m, &ref, 0, &out) == TT_ERR_DT);
    CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(-1e-3), &out) == TT_ERR_DT);
    CHECK(tt_rastc_step(&p, &s, &m, &ref, (tt_real)NAN, &out) == TT_ERR_DT);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
    /* absurd but finite: a rate whose square (in f of (4)) overflows tt_real */
#ifdef TT_SINGLE_PRECISION
    m.Omega[0] = (tt_real)1e30;
    m.Omega[2] = (tt_real)-1e30;
#else
    m.Omega[0] = 1e200;
    m.Omega[2] = -1e200;
#endif
    CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_OUTPUT_NONFINITE);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
    m.Omega[0] = TT_R(0.1);
    m.Omega[2] = TT_R(-0.1);
    m.Z[1] = (tt_real)(3.14159265358979323846 / 2); /* gimbal lock */
    CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_SINGULAR);
    CHECK(memcmp(&before, &s, sizeof s) == 0);
    CHECK(tt_rastc_step(0, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_NULL);
}

static void test_init_rejects(void)
{
    tt_rastc_params p;
    tt_rastc_state s;
    tt_smc_params q;
    tt_smc_state qs;
    paper_rastc(&p, 1);
    p.n_nodes = 0;
    CHECK(tt_rastc_init(&p, &s) == TT_ERR_PARAM);
    paper_rastc(&p, 1);
    p.sigma = 0;
    CHECK(tt_rastc_init(&p, &s) == TT_ERR_PARAM);
    paper_rastc(&p, 1);
    p.outer.J[1] = -1;
    CHECK(tt_rastc_init(&p, &s) == TT_ERR_PARAM);
    paper_rastc(&p, 1);
    p.n_nodes = TT_RBF_MAX_NODES + 1;
    CHECK(tt_rastc_init(&p, &s) == TT_ERR_PARAM);
    memset(&q, 0, sizeof q);
    paper_outer(&q.outer);
    CHECK(tt_smc_init(&q, &qs) == TT_ERR_PARAM); /* eta = 0 */
    q.eta[0] = q.eta[1] = q.eta[2] = 10;
    CHECK(tt_smc_init(&q, &qs) == TT_OK);
}

static void test_smc_sign(void)
{
    tt_smc_params q;
    tt_smc_state qs;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    paper_smc(&q);
    CHECK(tt_smc_init(&q, &qs) == TT_OK);
    memset(&ref, 0, sizeof ref);
    set_meas(&m, 0, 0, 0, 0, 0, 0);
    CHECK(tt_smc_step(&q, &qs, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    CHECK(out.v[0] == 0 && out.u[0] == 0); /* sign(0) = 0 */
    set_meas(&m, 0, 0, 0, 0.1, -0.1, 0);
    CHECK(tt_smc_step(&q, &qs, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    CHECK(out.v[0] == 10 && out.v[1] == -10 && out.v[2] == 0);
}

/* The analytic x2c_dot (chain rule through R(Z), e0 and e1) equals a central finite
 * difference of x2c = Omega - e2 along a smooth trajectory that obeys the kinematics:
 * Z(t) = c + a sin(w t), Omega = R(Z) Z_dot, e0 = integral of (Z - y_d). */
static void traj(double t, tt_meas *m, tt_real e0[3], const tt_ref *ref)
{
    const double a[3] = {0.3, 0.4, 0.8}, w[3] = {1.3, 0.7, 2.1}, c[3] = {0.1, -0.2, 0.3};
    double Z[3], Zd[3];
    int i;
    for (i = 0; i < 3; ++i) {
        Z[i] = c[i] + a[i] * sin(w[i] * t);
        Zd[i] = a[i] * w[i] * cos(w[i] * t);
        e0[i] = (tt_real)((c[i] - (double)ref->yd[i]) * t + a[i] * (1 - cos(w[i] * t)) / w[i]);
        m->Z[i] = (tt_real)Z[i];
    }
    m->Omega[0] = (tt_real)(Zd[0] - sin(Z[1]) * Zd[2]);                                  /* (2) */
    m->Omega[1] = (tt_real)(cos(Z[0]) * Zd[1] + cos(Z[1]) * sin(Z[0]) * Zd[2]);
    m->Omega[2] = (tt_real)(-sin(Z[0]) * Zd[1] + cos(Z[1]) * cos(Z[0]) * Zd[2]);
}

static void test_x2c_dot_matches_finite_difference(void)
{
#ifdef TT_SINGLE_PRECISION
    const double h = 1e-2, tol = 2e-2;
#else
    const double h = 1e-5, tol = 1e-7;
#endif
    tt_outer_params p;
    tt_ref ref;
    int k, i;
    paper_outer(&p);
    memset(&ref, 0, sizeof ref);
    ref.yd[0] = TT_R(0.05); ref.yd[1] = TT_R(-0.02); ref.yd[2] = TT_R(0.1);
    for (k = 0; k < 20; ++k) {
        const double t = 0.37 * k;
        tt_meas m0, mm, mp;
        tt_real e00[3], e0m[3], e0p[3];
        tt_outer_terms o0, om, op;
        traj(t, &m0, e00, &ref);
        traj(t - h, &mm, e0m, &ref);
        traj(t + h, &mp, e0p, &ref);
        CHECK(tt_outer_eval(&p, e00, &m0, &ref, &o0) == TT_OK);
        CHECK(tt_outer_eval(&p, e0m, &mm, &ref, &om) == TT_OK);
        CHECK(tt_outer_eval(&p, e0p, &mp, &ref, &op) == TT_OK);
        for (i = 0; i < 3; ++i) {
            const double x2c_p = (double)(mp.Omega[i] - op.e2[i]), x2c_m = (double)(mm.Omega[i] - om.e2[i]);
            const double fd = (x2c_p - x2c_m) / (2 * h);
            CHECK_CLOSE(o0.x2c_dot[i], fd, tol * (1 + fabs(fd)));
        }
    }
}

/* With a torque limit the paper's start saturates every axis: the output respects the
 * limit, and no integral or adaptive state moves in the direction that deepens a
 * saturated axis (chi1, chi2 are positive multiples of e2, so their signs are e2's). */
static void test_saturation_anti_windup(void)
{
    tt_rastc_params p;
    tt_rastc_state s, prev;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    int k, i, j, saturated = 0;
    paper_rastc(&p, 1);
    p.outer.u_max[0] = p.outer.u_max[1] = p.outer.u_max[2] = TT_R(0.05);
    p.outer.anti_windup = 1;
    CHECK(tt_rastc_init(&p, &s) == TT_OK);
    for (k = 0; k < 3000; ++k) {
        saturating_meas(k, &m, &ref);
        prev = s;
        CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        for (i = 0; i < 3; ++i) {
            const int sat = saturation_of(&out, &p.outer, i);
            if (!sat) continue;
            ++saturated;
            /* du_i/de0_i < 0, du_i/dzint_i < 0, du_i/dTheta_{j,i} = -Phi_j < 0 */
            CHECK(!(sat * -(s.e0[i] - prev.e0[i]) > 0));
            CHECK(!(sat * -(s.zint[i] - prev.zint[i]) > 0));
            if (sat * -out.e2[i] > 0) CHECK(s.th1_hat <= prev.th1_hat);
            {
                tt_real zn[TT_RBF_INPUTS], phi[TT_RBF_MAX_NODES], dz = 0;
                for (j = 0; j < 3; ++j) {
                    zn[j] = m.Z[j] + m.Omega[j];
                    zn[3 + j] = out.e2[j];
                }
                zn[6] = prev.r;
                tt_rbf_phi(&p, zn, phi);
                for (j = 0; j < p.n_nodes; ++j) dz += (s.Theta_hat[j][i] - prev.Theta_hat[j][i]) * phi[j];
                CHECK(!(sat * -dz > 0)); /* the change of (Theta_hat^T Phi)_i */
            }
        }
    }
    CHECK(saturated > 1000);
}

/* A whole step with |e2| swept from 1e-1 down to 1e-30 and to 0: finite, and the torque
 * follows the e2/|e2|^(1/2) law of (25) to the end (u / sqrt|e2| tends to a constant). */
static void test_step_e2_sweep_to_zero(void)
{
    tt_rastc_params p;
    tt_rastc_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    double s_e2, ratio_prev = 0;
    int i;
    paper_rastc(&p, 0); /* no network: u is then purely the law of e2 at this state */
    memset(&ref, 0, sizeof ref);
    for (s_e2 = 1e-1; s_e2 >= 1e-30; s_e2 *= 1e-1) {
        double ratio;
        CHECK(tt_rastc_init(&p, &s) == TT_OK);
        s.th1_hat = 1; /* a gain on chi1 */
        set_meas(&m, 0, 0, 0, 0.6 * s_e2, -0.8 * s_e2, 0); /* e1 = 0, e0 = 0 -> x2c = 0, e2 = Omega */
        CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
        for (i = 0; i < 3; ++i) CHECK(tt_isfinite(out.u[i]) && tt_isfinite(out.v[i]));
        CHECK_CLOSE(out.e2[0], 0.6 * s_e2, 1e-6 * s_e2);
        ratio = (double)out.u[0] / sqrt(s_e2);
        if (s_e2 < 1e-12) CHECK_CLOSE(ratio, ratio_prev, 1e-4 * fabs(ratio_prev)); /* the sqrt law holds */
        ratio_prev = ratio;
    }
    CHECK(tt_rastc_init(&p, &s) == TT_OK);
    s.th1_hat = 1;
    set_meas(&m, 0, 0, 0, 0, 0, 0);
    CHECK(tt_rastc_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    for (i = 0; i < 3; ++i) CHECK(out.u[i] == 0 && out.v[i] == 0);
}

int main(void)
{
    test_step_e2_sweep_to_zero();
    test_saturation_anti_windup();
    test_x2c_dot_matches_finite_difference();
    test_chi();
    test_phi_hand();
    test_phi_floor();
    test_reset_restores_the_initial_state();
    test_checks_name_the_member();
    test_smc_anti_windup();
    test_rastc_zero_error();
    test_th2_relation_and_r();
    test_hardening();
    test_init_rejects();
    test_smc_sign();
    TEST_MAIN_END();
}

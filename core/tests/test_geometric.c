/* test_geometric.c - properties of the geometric attitude law on SO(3) (tt_geometric.h). Runs in
 * both precisions. */
#include "tt_test.h"
#include "tiltri/flight/tt_geometric.h"

static void geo_params(tt_geometric_params *p)
{
    int i;
    memset(p, 0, sizeof *p);
    paper_outer(&p->outer);
    for (i = 0; i < 3; ++i) {
        p->k_R[i] = TT_R(2.5) * p->outer.J[i] / TT_R(0.1);
        p->k_Omega[i] = TT_R(1.0) * p->outer.J[i] / TT_R(0.1);
    }
}

static void ref_at(tt_ref *ref, double a, double b, double c)
{
    memset(ref, 0, sizeof *ref);
    ref->yd[0] = (tt_real)a;
    ref->yd[1] = (tt_real)b;
    ref->yd[2] = (tt_real)c;
}

int main(void)
{
    const double tol = sizeof(tt_real) == 4 ? 2e-5 : 1e-12;
    tt_geometric_params p;
    tt_geometric_state s;
    tt_meas m;
    tt_ref ref;
    tt_output out;
    tt_real R[3][3];
    int i, j;

    geo_params(&p);
    CHECK(tt_geometric_init(&p, &s) == TT_OK);

    /* R(Z) is a rotation: R R^T = I, det R = 1, at an arbitrary attitude */
    {
        const tt_real Z[3] = {TT_R(0.3), TT_R(-0.7), TT_R(2.1)};
        tt_real det;
        tt_geometric_rotation(Z, R);
        for (i = 0; i < 3; ++i)
            for (j = 0; j < 3; ++j)
                CHECK_CLOSE(R[i][0] * R[j][0] + R[i][1] * R[j][1] + R[i][2] * R[j][2], i == j ? 1.0 : 0.0, tol);
        det = R[0][0] * (R[1][1] * R[2][2] - R[1][2] * R[2][1]) - R[0][1] * (R[1][0] * R[2][2] - R[1][2] * R[2][0])
              + R[0][2] * (R[1][0] * R[2][1] - R[1][1] * R[2][0]);
        CHECK_CLOSE(det, 1.0, tol);
    }

    /* on the reference at rest: no error, and the torque is only the gyroscopic term (0 at rest) */
    set_meas(&m, 0.2, -0.3, 1.0, 0, 0, 0);
    ref_at(&ref, 0.2, -0.3, 1.0);
    CHECK(tt_geometric_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    for (i = 0; i < 3; ++i) {
        CHECK_CLOSE(out.v[i], 0.0, tol);
        CHECK_CLOSE(out.e2[i], 0.0, tol);
        CHECK_CLOSE(out.u[i], 0.0, tol);
    }

    /* a pure roll error a: e_R = [sin a, 0, 0] (10), u = -k_R e_R at rest; beyond 90 deg the
     * error keeps its sign (the law turns the short way), unlike a linear Euler error */
    {
        const double a[3] = {0.4, 2.0, 170.0 * 3.14159265358979323846 / 180.0};
        for (j = 0; j < 3; ++j) {
            set_meas(&m, a[j], 0, 0, 0, 0, 0);
            ref_at(&ref, 0, 0, 0);
            CHECK(tt_geometric_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
            CHECK_CLOSE(out.v[0], sin(a[j]), tol);
            CHECK_CLOSE(out.v[1], 0.0, tol);
            CHECK_CLOSE(out.v[2], 0.0, tol);
            CHECK_CLOSE(out.u[0], -(double)p.k_R[0] * sin(a[j]), 10 * tol);
            CHECK(out.u[0] < 0);
            CHECK_CLOSE(out.e1[0], a[j], tol);
        }
    }

    /* the rate error and its damping: Omega = (0, 0.5, 0) on the reference, e_Omega = Omega */
    set_meas(&m, 0, 0, 0, 0, 0.5, 0);
    ref_at(&ref, 0, 0, 0);
    CHECK(tt_geometric_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    CHECK_CLOSE(out.e2[1], 0.5, tol);
    CHECK_CLOSE(out.u[1], -(double)p.k_Omega[1] * 0.5, 10 * tol);

    /* saturation: |u_i| <= u_max_i */
    p.outer.u_max[0] = p.outer.u_max[1] = p.outer.u_max[2] = TT_R(0.1);
    set_meas(&m, 1.0, -0.5, 2.0, 3, -2, 1);
    CHECK(tt_geometric_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_OK);
    for (i = 0; i < 3; ++i) CHECK(tt_fabs(out.u[i]) <= TT_R(0.1));

    /* a non-finite input is refused and the last torque held, state untouched */
    {
        tt_geometric_state s0 = s;
        tt_real last[3];
        for (i = 0; i < 3; ++i) last[i] = out.u[i];
        m.Omega[1] = (tt_real)NAN;
        CHECK(tt_geometric_step(&p, &s, &m, &ref, TT_R(1e-3), &out) == TT_ERR_INPUT_NONFINITE);
        CHECK(memcmp(&s0, &s, sizeof s) == 0);
        for (i = 0; i < 3; ++i) CHECK(out.u[i] == last[i]);
        m.Omega[1] = 0;
        CHECK(tt_geometric_step(&p, &s, &m, &ref, 0, &out) == TT_ERR_DT);
    }

    /* the check names the member */
    {
        const char *field = 0;
        geo_params(&p);
        p.k_Omega[2] = 0;
        CHECK(tt_geometric_check(&p, &field) == TT_ERR_PARAM);
        CHECK(field && strcmp(field, "k_Omega") == 0);
        p.k_Omega[2] = 1;
        p.k_R[0] = (tt_real)NAN;
        CHECK(tt_geometric_check(&p, &field) == TT_ERR_PARAM);
        CHECK(field && strcmp(field, "k_R") == 0);
    }
    TEST_MAIN_END();
}

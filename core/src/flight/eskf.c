/* eskf.c - error-state Kalman filter with a delayed horizon and output predictor (tt_eskf.h). */
#include "tiltri/flight/tt_eskf.h"

#include <string.h>

#include "tiltri/tt_check.h"
#include "quat_internal.h"

#ifdef TT_SINGLE_PRECISION
#define ek_expm1 expm1f
#else
#define ek_expm1 expm1
#endif

#define N TT_ESKF_N
#define NK 15 /* the kinematic states (dtheta, dv, dp, db_g, db_a); the sensor biases from here on */
#define NB (N - NK)
#define BUF (TT_ESKF_MAX_DELAY + 1)
#define QN TT_ESKF_QUEUE

static int positive(tt_real x) { return x > 0 && tt_isfinite(x); }
static int nonneg(tt_real x) { return x >= 0 && tt_isfinite(x); }

tt_status tt_eskf_check(const tt_eskf_params *p, const char **field)
{
    if (!p) return TT_ERR_NULL;
    if (!positive(p->gyro_noise)) return tt_reject(field, "gyro_noise");
    if (!positive(p->accel_noise)) return tt_reject(field, "accel_noise");
    if (!nonneg(p->gyro_bias_rw)) return tt_reject(field, "gyro_bias_rw");
    if (!nonneg(p->accel_bias_rw)) return tt_reject(field, "accel_bias_rw");
    if (!positive(p->gnss_pos)) return tt_reject(field, "gnss_pos");
    if (!positive(p->gnss_vel)) return tt_reject(field, "gnss_vel");
    if (!positive(p->baro)) return tt_reject(field, "baro");
    if (!positive(p->mag_yaw)) return tt_reject(field, "mag_yaw");
    if (!nonneg(p->gnss_wander_h)) return tt_reject(field, "gnss_wander_h");
    if (!nonneg(p->gnss_wander_v)) return tt_reject(field, "gnss_wander_v");
    if (!positive(p->gnss_wander_tau)) return tt_reject(field, "gnss_wander_tau");
    if (!nonneg(p->baro_bias_std)) return tt_reject(field, "baro_bias_std");
    if (!positive(p->baro_bias_tau)) return tt_reject(field, "baro_bias_tau");
    if (!positive(p->gate)) return tt_reject(field, "gate");
    if (!positive(p->init_att_std)) return tt_reject(field, "init_att_std");
    if (!positive(p->init_vel_std)) return tt_reject(field, "init_vel_std");
    if (!positive(p->init_pos_std)) return tt_reject(field, "init_pos_std");
    if (!positive(p->init_gyro_bias_std)) return tt_reject(field, "init_gyro_bias_std");
    if (!positive(p->init_accel_bias_std)) return tt_reject(field, "init_accel_bias_std");
    if (p->delay < 0 || p->delay > TT_ESKF_MAX_DELAY) return tt_reject(field, "delay");
    if (!positive(p->g)) return tt_reject(field, "g");
    if (!positive(p->tilt_align_std)) return tt_reject(field, "tilt_align_std");
    if (p->gnss_reject_k < 1) return tt_reject(field, "gnss_reject_k");
    if (!positive(p->std_max_att)) return tt_reject(field, "std_max_att");
    if (!positive(p->std_max_vel)) return tt_reject(field, "std_max_vel");
    if (!positive(p->std_max_pos)) return tt_reject(field, "std_max_pos");
    if (!positive(p->std_max_gyro_bias)) return tt_reject(field, "std_max_gyro_bias");
    if (!positive(p->std_max_accel_bias)) return tt_reject(field, "std_max_accel_bias");
    return TT_OK;
}

/* ---- nominal propagation ----------------------------------------------------------------- */

/* one IMU sample (gyro, accel, dt) on (q, v, p) with the biases bg, ba (tt_eskf.h) */
static void nominal_step(const tt_eskf_params *pr, tt_real q[4], tt_real v[3], tt_real p[3], const tt_real bg[3],
                         const tt_real ba[3], const tt_real *imu)
{
    const tt_real dt = imu[6];
    tt_real R[3][3], a[3], acc[3], th[3], dq[4], qn[4];
    int i;
    tt_q_rot(q, R);
    for (i = 0; i < 3; ++i) a[i] = imu[3 + i] - ba[i];
    for (i = 0; i < 3; ++i) acc[i] = R[i][0] * a[0] + R[i][1] * a[1] + R[i][2] * a[2];
    acc[2] += pr->g;
    for (i = 0; i < 3; ++i) {
        p[i] += v[i] * dt + TT_R(0.5) * acc[i] * dt * dt;
        v[i] += acc[i] * dt;
        th[i] = (imu[i] - bg[i]) * dt;
    }
    tt_q_exp(th, dq);
    tt_q_mul(q, dq, qn);
    tt_q_normalize(qn);
    for (i = 0; i < 4; ++i) q[i] = qn[i];
}

static void symmetrise(tt_real P[N][N])
{
    int i, j;
    for (i = 0; i < N; ++i)
        for (j = i + 1; j < N; ++j) P[i][j] = P[j][i] = TT_R(0.5) * (P[i][j] + P[j][i]);
}

static int all_finite_P(const tt_real P[N][N]) { return tt_all_finite(&P[0][0], N * N); }

/* sigma and tau of bias state NK + c (tt_eskf.h: b_p N, E, D, then b_b) */
static void bias_model(const tt_eskf_params *pr, int c, tt_real *sigma, tt_real *tau)
{
    *sigma = c < 2 ? pr->gnss_wander_h : (c == 2 ? pr->gnss_wander_v : pr->baro_bias_std);
    *tau = c < 3 ? pr->gnss_wander_tau : pr->baro_bias_tau;
}

/* the structural non-zeros of row i of F15 (tt_eskf.h), ascending; -1 ends a row */
static const signed char F_NZ[NK][8] = {
    {0, 1, 2, 9, -1}, {0, 1, 2, 10, -1}, {0, 1, 2, 11, -1},                                  /* dtheta */
    {0, 1, 2, 3, 12, 13, 14, -1}, {0, 1, 2, 4, 12, 13, 14, -1}, {0, 1, 2, 5, 12, 13, 14, -1}, /* dv */
    {3, 6, -1}, {4, 7, -1}, {5, 8, -1},                                                     /* dp */
    {9, -1}, {10, -1}, {11, -1}, {12, -1}, {13, -1}, {14, -1}};                             /* db_g, db_a */

/* the horizon's prediction with one sample; TT_ERR_OUTPUT_NONFINITE leaves s untouched */
static tt_status horizon_step(const tt_eskf_params *pr, tt_eskf_state *s, const tt_real *imu)
{
    const tt_real dt = imu[6];
    tt_real F[NK][NK], A[NK][NK], Pn[N][N], R[3][3], Ri[3][3], a[3], th[3], dq[4], m1[NB], m2[NB], s2[NB];
    tt_real q[4], v[3], p[3], bp[3], bb;
    int i, j, k, c, d, on[NB];

    tt_q_rot(s->q, R);
    for (i = 0; i < 3; ++i) {
        a[i] = imu[3 + i] - s->ba[i];
        th[i] = (imu[i] - s->bg[i]) * dt;
    }
    tt_q_exp(th, dq);
    tt_q_rot(dq, Ri);
    memset(F, 0, sizeof F);
    for (i = 0; i < NK; ++i) F[i][i] = 1;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            F[i][j] = Ri[j][i];          /* R{w dt}^T */
            F[6 + i][3 + j] = i == j ? dt : 0;
            F[3 + i][12 + j] = -R[i][j] * dt;
        }
        F[i][9 + i] = -dt;
    }
    /* F[dv, dtheta] = -R [a]x dt: column j of R [a]x is R (a x e_j) */
    for (j = 0; j < 3; ++j) {
        tt_real cr[3];
        cr[0] = j == 0 ? 0 : (j == 1 ? -a[2] : a[1]);   /* a x e_j, x component */
        cr[1] = j == 0 ? a[2] : (j == 1 ? 0 : -a[0]);
        cr[2] = j == 0 ? -a[1] : (j == 1 ? a[0] : 0);
        for (i = 0; i < 3; ++i) F[3 + i][j] = -(R[i][0] * cr[0] + R[i][1] * cr[1] + R[i][2] * cr[2]) * dt;
    }
    /* the 15 kinematic states: A = F15 P15, Pn15 = A F15^T + Q15 (dense, the 15-state filter's sums) */
    for (i = 0; i < NK; ++i)
        for (j = 0; j < NK; ++j) {
            tt_real acc = 0;
            for (k = 0; k < NK; ++k) acc += F[i][k] * s->P[k][j];
            A[i][j] = acc;
        }
    for (i = 0; i < NK; ++i)
        for (j = 0; j < NK; ++j) {
            tt_real acc = 0;
            for (k = 0; k < NK; ++k) acc += A[i][k] * F[j][k];
            Pn[i][j] = acc;
        }
    for (i = 0; i < 3; ++i) {
        Pn[i][i] += pr->gyro_noise * pr->gyro_noise * dt;
        Pn[3 + i][3 + i] += pr->accel_noise * pr->accel_noise * dt;
        Pn[9 + i][9 + i] += pr->gyro_bias_rw * pr->gyro_bias_rw * dt;
        Pn[12 + i][12 + i] += pr->accel_bias_rw * pr->accel_bias_rw * dt;
    }
    /* the sensor biases: F diagonal (phi), no coupling; a state of sigma 0 stays 0. In phi - 1 =
     * m1 and phi^2 - 1 = m2 (expm1: exact to rounding however long tau is against dt) */
    for (c = 0; c < NB; ++c) {
        tt_real sg, tau;
        bias_model(pr, c, &sg, &tau);
        on[c] = sg > 0;
        m1[c] = on[c] ? ek_expm1(-dt / tau) : 0;
        m2[c] = on[c] ? ek_expm1(-2 * dt / tau) : 0;
        s2[c] = sg * sg;
    }
    for (c = 0; c < NB; ++c) {
        const int cc = NK + c;
        if (!on[c]) {
            for (i = 0; i < N; ++i) Pn[cc][i] = Pn[i][cc] = 0;
            continue;
        }
        for (i = 0; i < NK; ++i) { /* phi_c F15 P[0:15, c] over F15's non-zeros */
            const signed char *nz = F_NZ[i];
            tt_real acc = 0;
            for (k = 0; nz[k] >= 0; ++k) acc += F[i][(int)nz[k]] * s->P[(int)nz[k]][cc];
            Pn[i][cc] = Pn[cc][i] = acc + acc * m1[c];
        }
        for (d = 0; d < NB; ++d) { /* phi_c phi_d P_cd (+ the noise: phi^2 P + sigma^2 (1 - phi^2)) */
            const tt_real x = s->P[cc][NK + d];
            Pn[cc][NK + d] = d == c ? x + m2[c] * (x - s2[c]) : x + x * (m1[c] + m1[d] + m1[c] * m1[d]);
        }
    }
    symmetrise(Pn);
    for (i = 0; i < 4; ++i) q[i] = s->q[i];
    for (i = 0; i < 3; ++i) {
        v[i] = s->v[i];
        p[i] = s->p[i];
        bp[i] = s->bp[i] + m1[i] * s->bp[i];
    }
    bb = s->bb + m1[3] * s->bb;
    nominal_step(pr, q, v, p, s->bg, s->ba, imu);
    if (!all_finite_P((const tt_real(*)[N])Pn) || !tt_all_finite(q, 4) || !tt_all_finite(v, 3)
        || !tt_all_finite(p, 3) || !tt_all_finite(bp, 3) || !tt_isfinite(bb))
        return TT_ERR_OUTPUT_NONFINITE;
    memcpy(s->P, Pn, sizeof Pn);
    for (i = 0; i < 4; ++i) s->q[i] = q[i];
    for (i = 0; i < 3; ++i) {
        s->v[i] = v[i];
        s->p[i] = p[i];
        s->bp[i] = bp[i];
    }
    s->bb = bb;
    return TT_OK;
}

/* ---- scalar update ----------------------------------------------------------------------- */

/* One scalar fusion of innovation y with row H and noise variance r2 (tt_eskf.h): gate, Joseph
 * update, injection, reset. Writes the innovation's S and test ratio; 1 when fused. The products
 * with H run over its non-zeros (at most 3 of 19), in ascending order: the dense sums' numbers,
 * since a term of H_j = 0 adds an exact zero (P is finite). */
static int fuse_scalar(const tt_eskf_params *pr, tt_eskf_state *s, const tt_real H[N], tt_real y, tt_real r2,
                       tt_real *S_out, tt_real *ratio_out)
{
    tt_real PH[N], K[N], AH[N], A[N][N], Pn[N][N], dx[N], G[3][3], T[3][N], q[4], dq[4], S, ratio;
    int i, j, k, nz[N], nn = 0;
    for (j = 0; j < N; ++j)
        if (H[j] != 0) nz[nn++] = j;
    for (i = 0; i < N; ++i) {
        tt_real acc = 0;
        for (k = 0; k < nn; ++k) acc += s->P[i][nz[k]] * H[nz[k]];
        PH[i] = acc;
    }
    S = r2;
    for (k = 0; k < nn; ++k) S += H[nz[k]] * PH[nz[k]];
    ratio = y * y / (pr->gate * pr->gate * S);
    *S_out = S;
    *ratio_out = ratio;
    if (!(S > 0) || !(ratio <= 1)) return 0;
    for (i = 0; i < N; ++i) {
        K[i] = PH[i] / S;
        dx[i] = K[i] * y;
    }
    /* A = (I - K H) P = P - K (H P); Pn = A (I - K H)^T + r2 K K^T = A - (A H^T) K^T + r2 K K^T */
    for (i = 0; i < N; ++i)
        for (j = 0; j < N; ++j) A[i][j] = s->P[i][j] - K[i] * PH[j];
    for (i = 0; i < N; ++i) {
        tt_real acc = 0;
        for (k = 0; k < nn; ++k) acc += A[i][nz[k]] * H[nz[k]];
        AH[i] = acc;
    }
    for (i = 0; i < N; ++i)
        for (j = 0; j < N; ++j) Pn[i][j] = A[i][j] - AH[i] * K[j] + r2 * K[i] * K[j];
    /* reset: P <- G P G^T, G = blockdiag(I - [dtheta/2]x, I) */
    G[0][0] = 1;
    G[0][1] = TT_R(0.5) * dx[2];
    G[0][2] = TT_R(-0.5) * dx[1];
    G[1][0] = TT_R(-0.5) * dx[2];
    G[1][1] = 1;
    G[1][2] = TT_R(0.5) * dx[0];
    G[2][0] = TT_R(0.5) * dx[1];
    G[2][1] = TT_R(-0.5) * dx[0];
    G[2][2] = 1;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < N; ++j) T[i][j] = G[i][0] * Pn[0][j] + G[i][1] * Pn[1][j] + G[i][2] * Pn[2][j];
    for (i = 0; i < 3; ++i)
        for (j = 0; j < N; ++j) Pn[i][j] = T[i][j];
    for (j = 0; j < N; ++j) {
        tt_real c[3];
        for (k = 0; k < 3; ++k) c[k] = G[k][0] * Pn[j][0] + G[k][1] * Pn[j][1] + G[k][2] * Pn[j][2];
        for (k = 0; k < 3; ++k) Pn[j][k] = c[k];
    }
    symmetrise(Pn);
    /* injection */
    tt_q_exp(dx, dq);
    tt_q_mul(s->q, dq, q);
    tt_q_normalize(q);
    if (!all_finite_P((const tt_real(*)[N])Pn) || !tt_all_finite(q, 4) || !tt_all_finite(dx, N)) return 0;
    memcpy(s->P, Pn, sizeof Pn);
    for (i = 0; i < 4; ++i) s->q[i] = q[i];
    for (i = 0; i < 3; ++i) {
        s->v[i] += dx[3 + i];
        s->p[i] += dx[6 + i];
        s->bg[i] += dx[9 + i];
        s->ba[i] += dx[12 + i];
        s->bp[i] += dx[15 + i];
    }
    s->bb += dx[18];
    return 1;
}

static void count(tt_eskf_state *s, int kind, int ok)
{
    if (ok)
        ++s->fused[kind];
    else
        ++s->rejected[kind];
}

static void fuse_gnss_now(const tt_eskf_params *pr, tt_eskf_state *s, const tt_real *z)
{
    tt_real H[N];
    int i, ok, bad = 0;
    for (i = 0; i < 6; ++i) {
        const int pos = i < 3, ax = i % 3;
        memset(H, 0, sizeof H);
        H[(pos ? 6 : 3) + ax] = 1;
        if (pos) {
            H[15 + ax] = 1;
            s->innov_pos[ax] = z[i] - (s->p[ax] + s->bp[ax]);
            ok = fuse_scalar(pr, s, H, s->innov_pos[ax], pr->gnss_pos * pr->gnss_pos, &s->var_pos[ax],
                             &s->ratio_pos[ax]);
        } else {
            s->innov_vel[ax] = z[i] - s->v[ax];
            ok = fuse_scalar(pr, s, H, s->innov_vel[ax], pr->gnss_vel * pr->gnss_vel, &s->var_vel[ax],
                             &s->ratio_vel[ax]);
        }
        count(s, pos ? 0 : 1, ok);
        bad |= !ok;
    }
    s->gnss_run = bad ? s->gnss_run + 1 : 0;
}

static void fuse_baro_now(const tt_eskf_params *pr, tt_eskf_state *s, tt_real h_up)
{
    tt_real H[N];
    memset(H, 0, sizeof H);
    H[8] = -1;
    H[18] = 1;
    s->innov_baro = h_up - (-s->p[2] + s->bb);
    count(s, 2, fuse_scalar(pr, s, H, s->innov_baro, pr->baro * pr->baro, &s->var_baro, &s->ratio_baro));
}

static void fuse_mag_now(const tt_eskf_params *pr, tt_eskf_state *s, tt_real yaw)
{
    tt_real H[N], R[3][3], n, d;
    tt_q_rot(s->q, R);
    n = R[0][0] * R[0][0] + R[1][0] * R[1][0];
    d = yaw - tt_q_atan2(R[1][0], R[0][0]);
    s->innov_mag = tt_q_atan2(tt_sin(d), tt_cos(d));
    if (n < TT_R(1e-6)) {
        s->var_mag = 0;
        s->ratio_mag = 0;
        count(s, 3, 0);
        return;
    }
    memset(H, 0, sizeof H);
    H[1] = (R[1][0] * R[0][2] - R[0][0] * R[1][2]) / n;
    H[2] = (R[0][0] * R[1][1] - R[1][0] * R[0][1]) / n;
    count(s, 3, fuse_scalar(pr, s, H, s->innov_mag, pr->mag_yaw * pr->mag_yaw, &s->var_mag, &s->ratio_mag));
}

/* ---- horizon, queues, output --------------------------------------------------------------- */

static void repropagate(const tt_eskf_params *pr, tt_eskf_state *s)
{
    int i;
    for (i = 0; i < 4; ++i) s->oq[i] = s->q[i];
    for (i = 0; i < 3; ++i) {
        s->ov[i] = s->v[i];
        s->op[i] = s->p[i];
    }
    for (i = 0; i < s->buf_n; ++i)
        nominal_step(pr, s->oq, s->ov, s->op, s->bg, s->ba, s->buf[(s->buf_head + i) % BUF]);
}

static void update_health(const tt_eskf_params *pr, tt_eskf_state *s)
{
    const tt_real m[5] = {pr->std_max_att, pr->std_max_vel, pr->std_max_pos, pr->std_max_gyro_bias,
                          pr->std_max_accel_bias};
    int i, st = s->status & TT_ESKF_NONFINITE;
    const tt_real t2 = pr->tilt_align_std * pr->tilt_align_std;
    if (!(s->P[0][0] <= t2) || !(s->P[1][1] <= t2)) st |= TT_ESKF_TILT_UNALIGNED;
    if (s->gnss_run >= pr->gnss_reject_k) st |= TT_ESKF_GNSS_REJECTED;
    for (i = 0; i < NK; ++i) { /* a bias state's std is bounded by its sigma (tt_eskf.h) */
        if (!(s->P[i][i] <= m[i / 3] * m[i / 3])) st |= TT_ESKF_COV_BOUND;
    }
    s->status = st;
}

/* serve the queues after a horizon advance (advance = 1) or at once (advance = 0); 1 if any fused */
static int serve(const tt_eskf_params *pr, tt_eskf_state *s, int advance)
{
    int k, i, any = 0;
    for (k = 0; k < 3; ++k) {
        int *wait = k == 0 ? s->g_wait : (k == 1 ? s->b_wait : s->m_wait);
        if (advance)
            for (i = 0; i < s->q_n[k]; ++i) --wait[(s->q_head[k] + i) % QN];
        while (s->q_n[k] > 0 && wait[s->q_head[k]] <= 0) {
            const int h = s->q_head[k];
            if (k == 0)
                fuse_gnss_now(pr, s, s->gq[h]);
            else if (k == 1)
                fuse_baro_now(pr, s, s->bq[h]);
            else
                fuse_mag_now(pr, s, s->mq[h]);
            s->q_head[k] = (h + 1) % QN;
            --s->q_n[k];
            any = 1;
        }
    }
    return any;
}

tt_status tt_eskf_reset(const tt_eskf_params *p, tt_eskf_state *s, const tt_real q0[4], const tt_real p0[3],
                        const tt_real v0[3])
{
    tt_real q[4] = {1, 0, 0, 0}, pp[3] = {0, 0, 0}, vv[3] = {0, 0, 0}, nq;
    tt_real sd[5];
    int i;
    if (!p || !s) return TT_ERR_NULL;
    for (i = 0; i < 4; ++i)
        if (q0) q[i] = q0[i];
    for (i = 0; i < 3; ++i) {
        if (p0) pp[i] = p0[i];
        if (v0) vv[i] = v0[i];
    }
    if (!tt_all_finite(q, 4) || !tt_all_finite(pp, 3) || !tt_all_finite(vv, 3)) return TT_ERR_INPUT_NONFINITE;
    nq = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    if (!(nq > 0)) return TT_ERR_INPUT_NONFINITE;
    memset(s, 0, sizeof *s);
    tt_q_normalize(q);
    for (i = 0; i < 4; ++i) s->q[i] = s->oq[i] = q[i];
    for (i = 0; i < 3; ++i) {
        s->p[i] = s->op[i] = pp[i];
        s->v[i] = s->ov[i] = vv[i];
    }
    sd[0] = p->init_att_std;
    sd[1] = p->init_vel_std;
    sd[2] = p->init_pos_std;
    sd[3] = p->init_gyro_bias_std;
    sd[4] = p->init_accel_bias_std;
    for (i = 0; i < NK; ++i) s->P[i][i] = sd[i / 3] * sd[i / 3];
    for (i = 0; i < NB; ++i) { /* the stationary variance sigma^2 */
        tt_real sg, tau;
        bias_model(p, i, &sg, &tau);
        s->P[NK + i][NK + i] = sg * sg;
    }
    update_health(p, s);
    return TT_OK;
}

tt_status tt_eskf_init(const tt_eskf_params *p, tt_eskf_state *s, const tt_real q0[4], const tt_real p0[3],
                       const tt_real v0[3])
{
    tt_status st;
    if (!p || !s) return TT_ERR_NULL;
    st = tt_eskf_check(p, 0);
    if (st != TT_OK) return st;
    return tt_eskf_reset(p, s, q0, p0, v0);
}

static tt_status refuse(tt_eskf_state *s)
{
    s->status |= TT_ESKF_NONFINITE;
    ++s->nonfinite;
    return TT_ERR_INPUT_NONFINITE;
}

tt_status tt_eskf_predict(const tt_eskf_params *p, tt_eskf_state *s, const tt_real gyro[3], const tt_real accel[3],
                          tt_real dt)
{
    tt_status st = TT_OK;
    tt_real *slot;
    int i, fused = 0;
    if (!p || !s || !gyro || !accel) return TT_ERR_NULL;
    if (!tt_all_finite(gyro, 3) || !tt_all_finite(accel, 3)) return refuse(s);
    if (!(dt > 0) || !tt_isfinite(dt)) return TT_ERR_DT;
    s->status &= ~TT_ESKF_NONFINITE;
    slot = s->buf[(s->buf_head + s->buf_n) % BUF];
    for (i = 0; i < 3; ++i) {
        slot[i] = gyro[i];
        slot[3 + i] = accel[i];
        s->gyro_last[i] = gyro[i];
    }
    slot[6] = dt;
    ++s->buf_n;
    while (s->buf_n > p->delay) {
        const tt_status h = horizon_step(p, s, s->buf[s->buf_head]);
        if (h != TT_OK) st = h;
        s->buf_head = (s->buf_head + 1) % BUF;
        --s->buf_n;
        fused |= serve(p, s, 1);
    }
    if (fused || p->delay == 0)
        repropagate(p, s);
    else
        nominal_step(p, s->oq, s->ov, s->op, s->bg, s->ba, slot);
    update_health(p, s);
    return st;
}

/* queue kind k's measurement (or fuse it at once); z: 6, 1 or 1 values */
static tt_status enqueue(const tt_eskf_params *p, tt_eskf_state *s, int k, const tt_real *z, int delay)
{
    int *wait = k == 0 ? s->g_wait : (k == 1 ? s->b_wait : s->m_wait);
    const int kind = k == 0 ? 0 : k + 1;
    int w, slot, i;
    s->status &= ~TT_ESKF_NONFINITE;
    if (delay < 0 || delay > p->delay) {
        ++s->dropped[kind];
        if (k == 0) ++s->dropped[1];
        return TT_ERR_PARAM;
    }
    w = s->buf_n - delay;
    if (w <= 0 && s->q_n[k] == 0) {
        if (k == 0)
            fuse_gnss_now(p, s, z);
        else if (k == 1)
            fuse_baro_now(p, s, z[0]);
        else
            fuse_mag_now(p, s, z[0]);
        repropagate(p, s);
        update_health(p, s);
        return TT_OK;
    }
    if (s->q_n[k] == QN) {
        ++s->dropped[kind];
        if (k == 0) ++s->dropped[1];
        return TT_OK;
    }
    slot = (s->q_head[k] + s->q_n[k]) % QN;
    wait[slot] = w;
    if (k == 0)
        for (i = 0; i < 6; ++i) s->gq[slot][i] = z[i];
    else if (k == 1)
        s->bq[slot] = z[0];
    else
        s->mq[slot] = z[0];
    ++s->q_n[k];
    if (w <= 0 && serve(p, s, 0)) {
        repropagate(p, s);
        update_health(p, s);
    }
    return TT_OK;
}

tt_status tt_eskf_fuse_gnss(const tt_eskf_params *p, tt_eskf_state *s, const tt_real pos[3], const tt_real vel[3],
                            int delay_samples)
{
    tt_real z[6];
    int i;
    if (!p || !s || !pos || !vel) return TT_ERR_NULL;
    if (!tt_all_finite(pos, 3) || !tt_all_finite(vel, 3)) return refuse(s);
    for (i = 0; i < 3; ++i) {
        z[i] = pos[i];
        z[3 + i] = vel[i];
    }
    return enqueue(p, s, 0, z, delay_samples);
}

tt_status tt_eskf_fuse_baro(const tt_eskf_params *p, tt_eskf_state *s, tt_real height_up, int delay_samples)
{
    if (!p || !s) return TT_ERR_NULL;
    if (!tt_isfinite(height_up)) return refuse(s);
    return enqueue(p, s, 1, &height_up, delay_samples);
}

tt_status tt_eskf_fuse_mag_yaw(const tt_eskf_params *p, tt_eskf_state *s, tt_real yaw_meas, int delay_samples)
{
    if (!p || !s) return TT_ERR_NULL;
    if (!tt_isfinite(yaw_meas)) return refuse(s);
    return enqueue(p, s, 2, &yaw_meas, delay_samples);
}

void tt_eskf_output_get(const tt_eskf_params *p, const tt_eskf_state *s, tt_eskf_output *out)
{
    const tt_real *q;
    int i;
    (void)p;
    if (!s || !out) return;
    q = s->oq;
    tt_q_euler(q, out->Z);
    for (i = 0; i < 4; ++i) out->q[i] = q[i];
    for (i = 0; i < 3; ++i) {
        out->Omega[i] = s->gyro_last[i] - s->bg[i];
        out->pos[i] = s->op[i];
        out->vel[i] = s->ov[i];
        out->gyro_bias[i] = s->bg[i];
        out->accel_bias[i] = s->ba[i];
        out->gnss_bias[i] = s->bp[i];
        out->innov_pos[i] = s->innov_pos[i];
        out->var_pos[i] = s->var_pos[i];
        out->ratio_pos[i] = s->ratio_pos[i];
        out->innov_vel[i] = s->innov_vel[i];
        out->var_vel[i] = s->var_vel[i];
        out->ratio_vel[i] = s->ratio_vel[i];
    }
    for (i = 0; i < N; ++i) out->std[i] = tt_sqrt(s->P[i][i] > 0 ? s->P[i][i] : 0);
    out->baro_bias = s->bb;
    out->innov_baro = s->innov_baro;
    out->var_baro = s->var_baro;
    out->ratio_baro = s->ratio_baro;
    out->innov_mag = s->innov_mag;
    out->var_mag = s->var_mag;
    out->ratio_mag = s->ratio_mag;
    for (i = 0; i < TT_ESKF_KINDS; ++i) {
        out->fused[i] = s->fused[i];
        out->rejected[i] = s->rejected[i];
        out->dropped[i] = s->dropped[i];
    }
    out->status = s->status;
}

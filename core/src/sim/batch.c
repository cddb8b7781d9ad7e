/* batch.c - the batch engine (tt_batch.h): TT_BATCH_LANES worlds of the torque-level plant side
 * by side, their states laid out as structure of arrays, each arithmetic pass a loop over the
 * worlds that the compiler vectorises (#pragma omp simd), the libm calls (sin, cos, exp) and the
 * rare events (a fault onset, an anchor of the exogenous sines, a stage angle beyond the
 * polynomial's range, a world that stops) in scalar passes over the worlds that need them.
 *
 * The math is the one of the one-world loop: the laws' and the plant's inline pieces
 * (rastc_internal.h, smc_internal.h, outer_internal.h, plant_internal.h), run on lane-local copies
 * of each world's values, in the order tt_sim_run (sim.c) runs them. This file is built with its
 * own flags (core/CMakeLists.txt): vectorisation, -ffp-contract=off (no FMA: each operation rounds
 * as in the one-world build), -fno-trapping-math (if-conversion may compute a branch not taken;
 * no value changes), never fast-math. */
#include "batch_internal.h" /* first: the build's macros */
#if defined(TT_BATCH_LIGHT)
#elif defined(__GNUC__) && !defined(__clang__)
#define TT_NODE_UNROLL _Pragma("GCC unroll 16")
#elif defined(__clang__)
#define TT_NODE_UNROLL _Pragma("unroll")
#endif

#include <stddef.h>
#include <stdint.h>

#if defined(__GNUC__) && !defined(__clang__)
/* rastc_pass_any: GCC cannot see that tt_rastc_back's anti-windup reads only the weights its node
 * loop wrote (j < n_nodes) once that loop is unrolled for an unknown count */
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "tiltri/sim/tt_batch.h"
#include "sim_internal.h"
#include "batch_env_internal.h"
#include "../world/plant_internal.h"
#include "../flight/rastc_internal.h"
#include "../flight/smc_internal.h"

#ifdef TT_BATCH_PROFILE /* the passes bench_batch_prof times */
enum { PROF_REF, PROF_LAW, PROF_EXP, PROF_LAW2, PROF_ROW, PROF_EXO, PROF_ANCHOR, PROF_FAULT, PROF_RK4, PROF_PLANT1, PROF_MISC, PROF_N };
#endif

#define L TT_BATCH_LANES
#define VL ((int)(32 / sizeof(tt_real))) /* lanes a small chunk is rounded up to: one vector of tt_real */
#define NX TT_PLANT_NX
#define NN TT_RBF_MAX_NODES

/* The plant's side of a chunk: every member a row of L doubles, one value per lane. */
typedef struct {
    double x[NX][L];        /* state now                                          */
    double xp[NX][L];       /* at the start of the last step                      */
    double tr[4][L];        /* sin phi, cos phi, sin theta, cos theta of x (libm) */
    double in[3][L];        /* input held over the sample                  [N m]  */
    double nx[3][L];        /* input computed at this sample               [N m]  */
    double Ku[3][L];        /* faults in force: effectiveness                     */
    double tf[3][L];        /* additive fault                              [N m]  */
    double tnext[L];        /* next fault onset, +inf: none                [s]    */
    double J[3][L], Jinv[3][L], lc[L], lz[L], za[L], zb[L], doff[3][L], damp[3][L], zfa[L];
    double cur[5][L], aux[5][L], coef[5][L], rein[5][L], sh[5][L]; /* tt_plant_exo_seq     */
    double ex[3][5][L];     /* time-only inputs at the step's start, middle, end: d_tau (3),
                             * sin_lambda, zeta_forcing                                    */
    double thmax[L];        /* theta_max                                   [rad]  */
    double delay[L];        /* compute_delay                                      */
    double far[L];          /* the vector step's stage shift beyond 2^-7 rad      */
    double bad[L];          /* non-finite or outside the envelope                 */
    /* indices over the rows logged, and the last row */
    double ise[L], ise3[3][L], iae[L], itae[L], en[L], chat[L], pe[3][L], pu[3][L];
} plant_soa;

/* The law's side of a chunk (tt_real rows). */
typedef struct {
    tt_real J[3][L], k0[3][L], k1[3][L], k2[3][L], umax[3][L], aw[L];
    tt_real eta[3][L];
    tt_real ups1[L], ups2[L], kappa[L], eps1[L], gth1[L], mu[NN][L], sigma[L], gam[L], lam[L], gamma0[L];
    tt_real e0[3][L], ul[3][L], th1[L], zint[3][L], th[NN][3][L], r[L];     /* state                */
    tt_real qe1[3][L], qe2[3][L], ge2[3][L], chi1[3][L], chi2[3][L], th2[L]; /* tt_rastc_mid          */
    tt_real phi[NN][L];                                                      /* exponents, then phi   */
    tt_real u[3][L], e1[3][L];                                               /* output                */
    tt_real yd[3][L], yd1[3][L], yd2[3][L];                                  /* reference             */
    tt_real tr[4][L];                                                        /* trig of the measured Z (float) */
    tt_real mZ[3][L], mOm[3][L];                                             /* the law's measurement  */
    double mtr[4][L]; /* the trig of mZ in double: the plant's own (perfect sensing), or libm's of an estimate */
    tt_real dt[L]; /* the sample period, S h (a row, not a scalar: the laws' check of it then
                    * vectorises as every other condition)                                       */
} law_soa;

typedef struct {
    long world[L];  /* the lane's world (a padding lane: its donor's)          */
    int live[L];    /* 1 while the lane's world runs                           */
    int sensed[L];  /* the world has a sensing stage                           */
    int st[L];      /* the law's status at this sample                         */
    int fk[L];      /* fault changes passed                                    */
    long cursor[L]; /* the command's trajectory interval                       */
} lane_book;

typedef struct {
    plant_soa P;
    law_soa Q;
    lane_book B;
    tt_meas M[L]; /* a sensed lane's measurement, as the sensing stage gave it */
    int nl;    /* lanes in use: the chunk's worlds rounded up to a multiple of VL (<= L) */
    int sens;  /* some lane has a sensing stage */
    int win;   /* some lane follows response windows */
    int lim;   /* some lane has a torque limit (u_max > 0) */
    int delay; /* some lane has a computation delay */
    int one_sim; /* every lane has the same loop settings (tt_sim_params), so the same command */
    long cursor; /* then the command's trajectory interval */
#ifdef TT_BATCH_PROFILE
    unsigned long long prof[PROF_N];
#endif
} chunk;

#define ALIGN 64

unsigned long tt_batch_work_size(void) { return (unsigned long)(sizeof(chunk) + ALIGN); }

/* what every world of the batch shares */
typedef struct {
    int law, nn, cuc, S;
    long N;
    double h;
    tt_real dt;
    const tt_batch_world *worlds;
    tt_batch_result *res;
} batch;

/* ---- one lane's values in and out of the structure of arrays ------------------------------- */

static void put_law_state(const batch *b, law_soa *Q, int l, const void *state)
{
    int i, j;
    if (b->law == TT_BATCH_SMC) {
        const tt_smc_state *s = (const tt_smc_state *)state;
        for (i = 0; i < 3; ++i) {
            Q->e0[i][l] = s->e0[i];
            Q->ul[i][l] = s->u_last[i];
        }
        return;
    }
    {
        const tt_rastc_state *s = (const tt_rastc_state *)state;
        for (i = 0; i < 3; ++i) {
            Q->e0[i][l] = s->e0[i];
            Q->zint[i][l] = s->zint[i];
            Q->ul[i][l] = s->u_last[i];
        }
        Q->th1[l] = s->th1_hat;
        Q->r[l] = s->r;
        for (j = 0; j < NN; ++j)
            for (i = 0; i < 3; ++i) Q->th[j][i][l] = s->Theta_hat[j][i];
    }
}

static void get_law_state(const batch *b, const law_soa *Q, int l, void *state)
{
    int i, j;
    if (b->law == TT_BATCH_SMC) {
        tt_smc_state *s = (tt_smc_state *)state;
        for (i = 0; i < 3; ++i) {
            s->e0[i] = Q->e0[i][l];
            s->u_last[i] = Q->ul[i][l];
        }
        return;
    }
    {
        tt_rastc_state *s = (tt_rastc_state *)state;
        for (i = 0; i < 3; ++i) {
            s->e0[i] = Q->e0[i][l];
            s->zint[i] = Q->zint[i][l];
            s->u_last[i] = Q->ul[i][l];
        }
        s->th1_hat = Q->th1[l];
        s->r = Q->r[l];
        for (j = 0; j < NN; ++j)
            for (i = 0; i < 3; ++i) s->Theta_hat[j][i] = Q->th[j][i][l];
    }
}

static void put_outer(law_soa *Q, int l, const tt_outer_params *o)
{
    int i;
    for (i = 0; i < 3; ++i) {
        Q->J[i][l] = o->J[i];
        Q->k0[i][l] = o->k0[i];
        Q->k1[i][l] = o->k1[i];
        Q->k2[i][l] = o->k2[i];
        Q->umax[i][l] = o->u_max[i];
    }
    Q->aw[l] = (tt_real)o->anti_windup;
}

/* Lane l takes world w's values at t = 0 (tt_sim_run's start, the plant's start, the law's reset). */
static void init_lane(const batch *b, chunk *c, int l, long w)
{
    const tt_batch_world *wd = &b->worlds[w];
    const tt_plant_params *p = wd->plant;
    plant_soa *P = &c->P;
    law_soa *Q = &c->Q;
    tt_plant_exo_seq seq;
    tt_plant_exo e;
    att_trig t0;
    int i, j;

    for (i = 0; i < NX; ++i) P->x[i][l] = P->xp[i][l] = wd->x0[i];
    tt_att_trig(wd->x0, &t0);
    P->tr[0][l] = t0.sphi;
    P->tr[1][l] = t0.cphi;
    P->tr[2][l] = t0.sth;
    P->tr[3][l] = t0.cth;
    for (i = 0; i < 3; ++i) {
        P->in[i][l] = P->nx[i][l] = 0.0;
        P->Ku[i][l] = p->K_u[i];
        P->tf[i][l] = p->tau_f[i];
        P->J[i][l] = p->J[i];
        P->Jinv[i][l] = 1.0 / p->J[i];
        P->doff[i][l] = p->dist_offset[i];
        P->damp[i][l] = p->dist_amp[i];
    }
    P->tnext[l] = p->n_faults > 0 ? p->fault_t[0] : (double)INFINITY;
    P->lc[l] = p->lambda_coef;
    P->lz[l] = p->lambda_zeta;
    P->za[l] = p->zeta_decay;
    P->zb[l] = p->zeta_gain;
    P->zfa[l] = p->zeta_forcing_amp;
    tt_plant_exo_seq_init(p, 0.5 * b->h, &seq, &e); /* attitude_start: the RK4 stage times */
    for (i = 0; i < 5; ++i) {
        P->cur[i][l] = seq.cur[i];
        P->aux[i][l] = seq.aux[i];
        P->coef[i][l] = seq.coef[i];
        P->rein[i][l] = seq.reinsch[i];
        P->sh[i][l] = seq.sh[i];
    }
    for (i = 0; i < 3; ++i) P->ex[0][i][l] = e.d_tau[i];
    P->ex[0][3][l] = e.sin_lambda;
    P->ex[0][4][l] = e.zeta_forcing;
    P->thmax[l] = wd->sim->theta_max;
    P->delay[l] = wd->sim->compute_delay;
    P->far[l] = P->bad[l] = 0;
    P->ise[l] = P->iae[l] = P->itae[l] = P->en[l] = P->chat[l] = 0;
    for (i = 0; i < 3; ++i) P->ise3[i][l] = P->pe[i][l] = P->pu[i][l] = 0;

    if (b->law == TT_BATCH_CONTROLLER) {
        for (i = 0; i < 3; ++i) Q->umax[i][l] = 0; /* the vector passes' limit flag; the law limits itself */
    } else if (b->law == TT_BATCH_SMC) {
        const tt_smc_params *sp = (const tt_smc_params *)wd->law;
        tt_smc_state s;
        put_outer(Q, l, &sp->outer);
        for (i = 0; i < 3; ++i) Q->eta[i][l] = sp->eta[i];
        tt_smc_reset(sp, &s);
        put_law_state(b, Q, l, &s);
    } else {
        const tt_rastc_params *rp = (const tt_rastc_params *)wd->law;
        tt_rastc_state s;
        put_outer(Q, l, &rp->outer);
        Q->ups1[l] = rp->ups1;
        Q->ups2[l] = rp->ups2;
        Q->kappa[l] = rp->kappa;
        Q->eps1[l] = rp->eps1;
        Q->gth1[l] = rp->gamma_th1;
        for (j = 0; j < NN; ++j) Q->mu[j][l] = rp->mu[j];
        Q->sigma[l] = rp->sigma;
        Q->gam[l] = rp->Gamma_Theta;
        Q->lam[l] = rp->lambda_Theta;
        Q->gamma0[l] = rp->gamma0;
        tt_rastc_reset(rp, &s);
        put_law_state(b, Q, l, &s);
    }
    for (i = 0; i < 3; ++i) Q->u[i][l] = Q->e1[i][l] = 0;
    Q->dt[l] = b->dt;
    c->B.world[l] = w;
    c->B.sensed[l] = wd->sensing != 0;
    c->B.st[l] = TT_OK;
    for (j = 0; j < wd->n_windows && c->B.live[l]; ++j) /* padding lanes share their donor's windows: never live */
        tt_batch_window_clear(&wd->window_results[j]);
    c->B.fk[l] = 0;
    c->B.cursor[l] = 0;
}

/* Lane l's world ends: its report (tt_sim_run's stop()), its indices and its law state; the lane
 * is masked. */
static void stop_lane(const batch *b, chunk *c, int l, int status, long rows, double t, const double *x, int nonfinite)
{
    const tt_batch_world *wd = &b->worlds[c->B.world[l]];
    tt_batch_result *r = &b->res[c->B.world[l]];
    const plant_soa *P = &c->P;
    int i;
    r->status = status;
    r->rows = rows;
    r->t_stop = t;
    for (i = 0; i < NX; ++i) r->x_stop[i] = x[i];
    r->nonfinite = nonfinite;
    if (rows >= 2) {
        r->ise = P->ise[l];
        for (i = 0; i < 3; ++i) r->ise_axis[i] = P->ise3[i][l];
        r->iae = P->iae[l];
        r->itae = P->itae[l];
        r->energy = P->en[l];
        r->chattering = P->chat[l] / ((double)((rows - 1) * b->S) * b->h - 0.0); /* duration t[-1] - t[0] */
    } else {
        r->ise = r->iae = r->itae = r->energy = r->chattering = NAN;
        for (i = 0; i < 3; ++i) r->ise_axis[i] = NAN;
    }
    if (wd->law_state && b->law != TT_BATCH_CONTROLLER) get_law_state(b, &c->Q, l, wd->law_state);
    for (i = 0; i < wd->n_windows; ++i) tt_batch_window_end(&wd->windows[i], &wd->window_results[i]);
    c->B.live[l] = 0;
}

static void lane_x(const plant_soa *P, int l, int prev, double x[NX])
{
    int q;
    for (q = 0; q < NX; ++q) x[q] = prev ? P->xp[q][l] : P->x[q][l];
}

/* ---- the passes of a sample ---------------------------------------------------------------- */

/* the command at t for every running lane (one evaluation for lanes that share loop settings;
 * one for the whole chunk, broadcast, when every lane does) */
static void reference_pass(const batch *b, chunk *c, double t)
{
    const int nl = c->nl;
    law_soa *Q = &c->Q;
    const tt_sim_params *last = 0;
    int l, i, from = -1;
    if (c->one_sim) {
        tt_ref ref;
        tt_command_eval_at(&b->worlds[c->B.world[0]].sim->command, t, &c->cursor, &ref);
        for (i = 0; i < 3; ++i)
            for (l = 0; l < nl; ++l) {
                Q->yd[i][l] = ref.yd[i];
                Q->yd1[i][l] = ref.yd_dot[i];
                Q->yd2[i][l] = ref.yd_ddot[i];
            }
        return;
    }
    for (l = 0; l < nl; ++l) {
        const tt_sim_params *sp = b->worlds[c->B.world[l]].sim;
        if (!c->B.live[l]) continue;
        if (sp == last) {
            for (i = 0; i < 3; ++i) {
                Q->yd[i][l] = Q->yd[i][from];
                Q->yd1[i][l] = Q->yd1[i][from];
                Q->yd2[i][l] = Q->yd2[i][from];
            }
        } else {
            tt_ref ref;
            tt_command_eval_at(&sp->command, t, &c->B.cursor[l], &ref);
            for (i = 0; i < 3; ++i) {
                Q->yd[i][l] = ref.yd[i];
                Q->yd1[i][l] = ref.yd_dot[i];
                Q->yd2[i][l] = ref.yd_ddot[i];
            }
            last = sp;
            from = l;
        }
    }
}

/* the trig of the law's measured attitude: in double the plant's own (the same libm calls on the
 * same values), in float the law's single-precision calls */
#ifdef TT_SINGLE_PRECISION
static void law_trig_pass(chunk *c)
{
    const int nl = c->nl;
    int l;
    for (l = 0; l < nl; ++l) {
        tt_real Z[3];
        tt_outer_trig tr;
        if (!c->B.live[l]) continue;
        Z[0] = c->Q.mZ[0][l];
        Z[1] = c->Q.mZ[1][l];
        Z[2] = c->Q.mZ[2][l];
        tt_outer_trig_of(Z, &tr);
        c->Q.tr[0][l] = tr.sphi;
        c->Q.tr[1][l] = tr.cphi;
        c->Q.tr[2][l] = tr.sth;
        c->Q.tr[3][l] = tr.cth;
    }
}
#define LAW_TRIG(c, q, l) ((c)->Q.tr[q][l])
#else
#define LAW_TRIG(c, q, l) ((c)->Q.mtr[q][l])
#endif

/* the law's measurement at sample k (at t) of every lane (tt_sim_run): the plant's attitude block
 * (perfect sensing), or the world's sensing stage on the plant's truth; a stage that fails stops
 * its world at k */
static void measure_pass(const batch *b, chunk *c, long k, double t)
{
    const int nl = c->nl;
    int l, i;
    for (i = 0; i < 3; ++i) {
        TT_SIMD
        for (l = 0; l < nl; ++l) {
            c->Q.mZ[i][l] = (tt_real)c->P.x[i][l];
            c->Q.mOm[i][l] = (tt_real)c->P.x[3 + i][l];
        }
    }
#ifndef TT_SINGLE_PRECISION
    for (i = 0; i < 4; ++i)
        for (l = 0; l < nl; ++l) c->Q.mtr[i][l] = c->P.tr[i][l];
#endif
    if (!c->sens) return;
    for (l = 0; l < nl; ++l) {
        const tt_batch_world *wd = &b->worlds[c->B.world[l]];
        const tt_sensing *sn = wd->sensing;
        tt_attitude_work w; /* the plant's work as the one-world step leaves it: the end state's trig kept */
        tt_truth truth;
        tt_sensing_record rec;
        double x[NX];
        tt_status st;
        if (!c->B.live[l] || !c->B.sensed[l]) continue;
        lane_x(&c->P, l, 0, x);
        w.trig_ok = 1;
        w.trig_at[0] = x[0];
        w.trig_at[1] = x[1];
        for (i = 0; i < 4; ++i) w.trig[i] = c->P.tr[i][l];
        tt_attitude_model.truth(wd->plant, &w, x, &truth);
        st = sn->step(sn->params, sn->state, &truth, &c->M[l], &rec);
        if (st != TT_OK) {
            stop_lane(b, c, l, st, k, t, x, 0);
            continue;
        }
        for (i = 0; i < 3; ++i) {
            c->Q.mZ[i][l] = c->M[l].Z[i];
            c->Q.mOm[i][l] = c->M[l].Omega[i];
        }
#ifndef TT_SINGLE_PRECISION
        { /* the law's own trig of its measured attitude (an estimate differs from the plant's) */
            tt_outer_trig tr;
            tt_outer_trig_of(c->M[l].Z, &tr);
            c->Q.mtr[0][l] = tr.sphi;
            c->Q.mtr[1][l] = tr.cphi;
            c->Q.mtr[2][l] = tr.sth;
            c->Q.mtr[3][l] = tr.cth;
        }
#endif
    }
}

/* the law's inputs of lane l: the measurement, the reference, the trig */
TT_INLINE void lane_inputs(const chunk *c, int l, tt_meas *m, tt_ref *ref, tt_outer_trig *tr)
{
    int i;
    for (i = 0; i < 3; ++i) {
        m->Z[i] = c->Q.mZ[i][l];
        m->Omega[i] = c->Q.mOm[i][l];
        ref->yd[i] = c->Q.yd[i][l];
        ref->yd_dot[i] = c->Q.yd1[i][l];
        ref->yd_ddot[i] = c->Q.yd2[i][l];
    }
    tr->sphi = (tt_real)LAW_TRIG(c, 0, l);
    tr->cphi = (tt_real)LAW_TRIG(c, 1, l);
    tr->sth = (tt_real)LAW_TRIG(c, 2, l);
    tr->cth = (tt_real)LAW_TRIG(c, 3, l);
}

/* every member of a law's output 0, as tt_sim_run sets it before each step (and no value of a
 * branch not taken left undefined for the vectoriser) */
TT_INLINE void clear_output(tt_output *o)
{
    int q;
    for (q = 0; q < 3; ++q) o->u[q] = o->e1[q] = o->e2[q] = o->v[q] = 0;
    o->th1_hat = o->th2_hat = o->r = o->theta_norm = 0;
}

/* the outer-loop params of lane l; lim = 0: a chunk whose worlds have no torque limit (u_max = 0),
 * as a constant, so that the limit and anti-windup fold away */
TT_INLINE void lane_outer_lim(const law_soa *Q, int l, tt_outer_params *o, const int lim)
{
    int i;
    for (i = 0; i < 3; ++i) {
        o->J[i] = Q->J[i][l];
        o->k0[i] = Q->k0[i][l];
        o->k1[i] = Q->k1[i][l];
        o->k2[i] = Q->k2[i][l];
        o->u_max[i] = lim ? Q->umax[i][l] : 0;
    }
    o->anti_windup = Q->aw[l] != 0;
}

TT_INLINE void lane_outer(const law_soa *Q, int l, tt_outer_params *o) { lane_outer_lim(Q, l, o, 1); }

/* one lane's SMC step (the locals are the callee's, so that the vectoriser sees scalars, not
 * per-lane copies of structs) */
TT_INLINE void smc_lane(chunk *c, int l)
{
    law_soa *Q = &c->Q;
    const tt_real dt = Q->dt[l];
    tt_smc_params p;
    tt_smc_state s;
    tt_meas m;
    tt_ref ref;
    tt_outer_trig tr;
    tt_output out;
    int i;
    tt_status st;
    for (i = 0; i < 3; ++i) {
        p.eta[i] = Q->eta[i][l];
        s.e0[i] = Q->e0[i][l];
        s.u_last[i] = Q->ul[i][l];
    }
    lane_outer(Q, l, &p.outer);
    lane_inputs(c, l, &m, &ref, &tr);
    clear_output(&out);
    st = tt_smc_step_trig(&p, &s, &m, &ref, dt, &tr, &out);
    for (i = 0; i < 3; ++i) {
        Q->e0[i][l] = s.e0[i];
        Q->ul[i][l] = s.u_last[i];
        Q->u[i][l] = out.u[i];
        Q->e1[i][l] = out.e1[i];
    }
    c->B.st[l] = st;
}

static void smc_pass(chunk *c)
{
    const int nl = c->nl;
    int l;
    TT_SIMD
    for (l = 0; l < nl; ++l) smc_lane(c, l);
}

/* one lane's tt_rastc_front, and the activations' exponents */
TT_INLINE void rastc_front_lane(chunk *c, int l, const int nn, const int cuc)
{
    law_soa *Q = &c->Q;
    const tt_real dt = Q->dt[l];
    tt_rastc_params p;
    tt_rastc_state s;
    tt_rastc_mid q;
    tt_meas m;
    tt_ref ref;
    tt_outer_trig tr;
    tt_output out;
    int i, j;
    tt_status st;
    p.ups1 = Q->ups1[l];
    p.ups2 = Q->ups2[l];
    p.kappa = Q->kappa[l];
    p.eps1 = Q->eps1[l];
    p.sigma = Q->sigma[l];
    lane_outer(Q, l, &p.outer);
    p.n_nodes = nn;
    p.cuc = cuc;
    for (i = 0; i < 3; ++i) {
        s.e0[i] = Q->e0[i][l];
        s.zint[i] = Q->zint[i][l];
    }
    s.th1_hat = Q->th1[l];
    s.r = Q->r[l];
    lane_inputs(c, l, &m, &ref, &tr);
    clear_output(&out);
    for (i = 0; i < 3; ++i) q.e1[i] = q.e2[i] = q.ge2[i] = q.chi1[i] = q.chi2[i] = 0;
    for (i = 0; i < TT_RBF_INPUTS; ++i) q.zn[i] = 0;
    q.th2 = 0;
    st = tt_rastc_front(&p, &s, &m, &ref, dt, &tr, &out, &q);
    for (i = 0; i < 3; ++i) {
        Q->qe1[i][l] = q.e1[i];
        Q->qe2[i][l] = q.e2[i];
        Q->ge2[i][l] = q.ge2[i];
        Q->chi1[i][l] = q.chi1[i];
        Q->chi2[i][l] = q.chi2[i];
        Q->u[i][l] = out.u[i];
        Q->e1[i][l] = out.e1[i];
    }
    Q->th2[l] = q.th2;
    if (cuc) {
        tt_real mean, var;
        tt_rbf_moments(q.zn, &mean, &var);
        TT_NODE_UNROLL
        for (j = 0; j < nn; ++j) {
            p.mu[j] = Q->mu[j][l];
            Q->phi[j][l] = tt_rbf_arg(&p, j, mean, var);
        }
    }
    c->B.st[l] = st;
}

/* one lane's tt_rastc_back; a lane whose front failed commits nothing (its world stops) */
TT_INLINE void rastc_back_lane(chunk *c, int l, const int nn, const int cuc, const int lim)
{
    law_soa *Q = &c->Q;
    const tt_real dt = Q->dt[l];
    tt_rastc_params p;
    tt_rastc_state s;
    tt_rastc_mid q;
    tt_meas m;
    tt_ref ref;
    tt_outer_trig tr;
    tt_output out;
    tt_real phi[NN];
    int i, j, ok;
    tt_status st;
    p.gamma_th1 = Q->gth1[l];
    p.kappa = Q->kappa[l];
    p.eps1 = Q->eps1[l];
    lane_outer_lim(Q, l, &p.outer, lim);
    p.Gamma_Theta = Q->gam[l];
    p.lambda_Theta = Q->lam[l];
    p.gamma0 = Q->gamma0[l];
    p.n_nodes = nn;
    p.cuc = cuc;
    for (i = 0; i < 3; ++i) {
        s.e0[i] = Q->e0[i][l];
        s.zint[i] = Q->zint[i][l];
        s.u_last[i] = Q->ul[i][l];
        q.e1[i] = Q->qe1[i][l];
        q.e2[i] = Q->qe2[i][l];
        q.ge2[i] = Q->ge2[i][l];
        q.chi1[i] = Q->chi1[i][l];
        q.chi2[i] = Q->chi2[i][l];
    }
    s.th1_hat = Q->th1[l];
    s.r = Q->r[l];
    q.th2 = Q->th2[l];
    TT_NODE_UNROLL
    for (j = 0; j < nn; ++j) {
        phi[j] = cuc ? Q->phi[j][l] : 0;
        for (i = 0; i < 3; ++i) s.Theta_hat[j][i] = Q->th[j][i][l];
    }
    lane_inputs(c, l, &m, &ref, &tr);
    clear_output(&out);
    for (i = 0; i < 3; ++i) out.u[i] = Q->u[i][l];
    ok = c->B.st[l] == TT_OK;
    st = tt_rastc_back(&p, &s, &m, dt, &q, phi, &out);
    for (i = 0; i < 3; ++i) {
        Q->e0[i][l] = ok ? s.e0[i] : Q->e0[i][l];
        Q->zint[i][l] = ok ? s.zint[i] : Q->zint[i][l];
        Q->ul[i][l] = ok ? s.u_last[i] : Q->ul[i][l];
        Q->u[i][l] = out.u[i];
    }
    Q->th1[l] = ok ? s.th1_hat : Q->th1[l];
    Q->r[l] = ok ? s.r : Q->r[l];
    if (cuc) {
        TT_NODE_UNROLL
        for (j = 0; j < nn; ++j)
            for (i = 0; i < 3; ++i) Q->th[j][i][l] = ok ? s.Theta_hat[j][i] : Q->th[j][i][l];
    }
    c->B.st[l] = ok ? (int)st : c->B.st[l];
}

/* RASTC with nn nodes and cuc as constants where the caller passes literals (the loops over the
 * nodes then unroll and the passes vectorise across the lanes) */
TT_INLINE void rastc_pass(chunk *c, const int nn, const int cuc, const int lim)
{
    const int nl = c->nl;
    int l, j;
    PROF(c, PROF_LAW, {
        TT_SIMD
        for (l = 0; l < nl; ++l) rastc_front_lane(c, l, nn, cuc);
    });
    if (cuc) /* the activations: exp, per node and running world (tt_rbf_phi) */
        PROF(c, PROF_EXP, {
            for (l = 0; l < nl; ++l)
                if (c->B.live[l] && c->B.st[l] == TT_OK)
                    for (j = 0; j < nn; ++j) c->Q.phi[j][l] = tt_rbf_act(c->Q.phi[j][l]);
        });
    PROF(c, PROF_LAW2, {
        TT_SIMD
        for (l = 0; l < nl; ++l) rastc_back_lane(c, l, nn, cuc, lim);
    });
}

/* the paper's network (10 nodes) as a constant: its passes vectorise; with CUC and a torque limit
 * GCC 12 does not vectorise the back pass (it cannot mix the int masks of the limit's sat[] with
 * the double masks of the weights' anti-windup), so chunks without a limit take their own */
static void rastc_pass_10_cuc_free(chunk *c) { rastc_pass(c, 10, 1, 0); }
static void rastc_pass_10_cuc(chunk *c) { rastc_pass(c, 10, 1, 1); }
static void rastc_pass_10_nocuc(chunk *c) { rastc_pass(c, 10, 0, 1); }
/* any other shape: the same passes, the back pass scalar across the lanes */
static void rastc_pass_any(const batch *b, chunk *c) { rastc_pass(c, b->nn, b->cuc, 1); }

/* TT_BATCH_CONTROLLER: each running lane's own law, called with the inputs tt_sim_run gives it */
static void controller_pass(const batch *b, chunk *c)
{
    const int nl = c->nl;
    int l, i;
    for (l = 0; l < nl; ++l) {
        const tt_controller *ct = b->worlds[c->B.world[l]].controller;
        tt_meas m;
        tt_ref ref;
        tt_output out;
        if (!c->B.live[l]) continue;
        if (c->B.sensed[l]) {
            m = c->M[l];
        } else {
            for (i = 0; i < 3; ++i) {
                m.Z[i] = c->Q.mZ[i][l];
                m.Omega[i] = m.gyro[i] = m.gyro_filtered[i] = c->Q.mOm[i][l];
                m.accel[i] = 0;
            }
        }
        for (i = 0; i < 3; ++i) {
            ref.yd[i] = c->Q.yd[i][l];
            ref.yd_dot[i] = c->Q.yd1[i][l];
            ref.yd_ddot[i] = c->Q.yd2[i][l];
        }
        clear_output(&out);
        c->B.st[l] = ct->step(ct->params, ct->state, &m, &ref, b->dt, &out);
        for (i = 0; i < 3; ++i) {
            c->Q.u[i][l] = out.u[i];
            c->Q.e1[i][l] = out.e1[i];
        }
    }
}

static void law_pass(const batch *b, chunk *c)
{
    if (b->law == TT_BATCH_CONTROLLER) {
        PROF(c, PROF_LAW, controller_pass(b, c));
        return;
    }
#ifdef TT_SINGLE_PRECISION
    law_trig_pass(c);
#endif
    if (b->law == TT_BATCH_SMC) PROF(c, PROF_LAW, smc_pass(c));
    else if (b->nn == 10 && b->cuc && !c->lim) rastc_pass_10_cuc_free(c);
    else if (b->nn == 10 && b->cuc) rastc_pass_10_cuc(c);
    else if (b->nn == 10) rastc_pass_10_nocuc(c);
    else rastc_pass_any(b, c);
}

/* row k of the log (t_k, e1, u) of lane l into its indices (k >= 1: the trapezoid from row k - 1 at
 * tp to row k at t), and the input hold of tt_sim_sample */
TT_INLINE void row_lane(plant_soa *P, const law_soa *Q, int l, const int first, double t, double tp)
{
    double e[3], u[3], pe[3], pu[3];
    int i;
    for (i = 0; i < 3; ++i) {
        e[i] = (double)Q->e1[i][l];
        u[i] = (double)Q->u[i][l];
        pe[i] = P->pe[i][l];
        pu[i] = P->pu[i][l];
    }
    if (!first) {
        tt_batch_row_terms r;
        tt_batch_row(e, pe, u, pu, t, tp, &r);
        P->ise[l] += r.ise;
        for (i = 0; i < 3; ++i) P->ise3[i][l] += r.ise3[i];
        P->iae[l] += r.iae;
        P->itae[l] += r.itae;
        P->en[l] += r.en;
        P->chat[l] += r.chat;
    }
    for (i = 0; i < 3; ++i) {
        P->pe[i][l] = e[i];
        P->pu[i][l] = u[i];
        P->nx[i][l] = u[i];
    }
}

/* row k (at t) of every running lane into its response windows (tt_batch.h) */
static void window_pass(const batch *b, chunk *c, double t)
{
    const int nl = c->nl;
    int l, i;
    for (l = 0; l < nl; ++l) {
        const tt_batch_world *wd = &b->worlds[c->B.world[l]];
        double yd[3], e1[3];
        long j;
        if (!c->B.live[l] || wd->n_windows == 0) continue;
        for (i = 0; i < 3; ++i) {
            yd[i] = (double)c->Q.yd[i][l];
            e1[i] = (double)c->Q.e1[i][l];
        }
        for (j = 0; j < wd->n_windows; ++j) tt_batch_window_row(&wd->windows[j], &wd->window_results[j], t, yd, e1);
    }
}

static void row_pass(const batch *b, chunk *c, long k)
{
    const int nl = c->nl;
    const double t = (double)(k * b->S) * b->h, tp = (double)((k - 1) * b->S) * b->h;
    int l;
    int i;
    if (k == 0) {
        TT_SIMD
        for (l = 0; l < nl; ++l) row_lane(&c->P, &c->Q, l, 1, t, tp);
    } else {
        TT_SIMD
        for (l = 0; l < nl; ++l) row_lane(&c->P, &c->Q, l, 0, t, tp);
    }
    if (c->win) window_pass(b, c, t);
    /* the input over this sample: this sample's, or with a computation delay the last one's */
    if (k == 0 || !c->delay)
        for (i = 0; i < 3; ++i)
            for (l = 0; l < nl; ++l) c->P.in[i][l] = c->P.nx[i][l];
    else
        for (l = 0; l < nl; ++l)
            if (c->P.delay[l] == 0)
                for (i = 0; i < 3; ++i) c->P.in[i][l] = c->P.nx[i][l];
}

/* the law's status and the torque's finite check of every running lane (tt_sim_run, tt_sim_sample) */
static void law_stops(const batch *b, chunk *c, long k, double t)
{
    const int nl = c->nl;
    int l, i, any = 0;
    for (l = 0; l < nl; ++l) { /* first whether any lane stops (most samples none does) */
        int bad = c->B.st[l] != TT_OK;
        for (i = 0; i < 3; ++i) bad |= !(tt_fabs(c->Q.u[i][l]) <= TT_REAL_MAX);
        any |= bad & c->B.live[l];
    }
    if (!any) return;
    for (l = 0; l < nl; ++l) {
        int st = c->B.st[l];
        double x[NX];
        if (!c->B.live[l]) continue;
        if (st == TT_OK) {
            tt_real u[3];
            for (i = 0; i < 3; ++i) u[i] = c->Q.u[i][l];
            if (!tt_all_finite(u, 3)) st = TT_ERR_OUTPUT_NONFINITE;
        }
        if (st == TT_OK) continue;
        lane_x(&c->P, l, 0, x);
        stop_lane(b, c, l, st, k, t, x, 0);
    }
}

/* ---- the plant ----------------------------------------------------------------------------- */

/* one lane's time-only inputs one grid step on, between anchors (tt_plant_exo_seq_next) */
TT_INLINE void exo_lane(plant_soa *P, int l, int slot)
{
    tt_plant_params p;
    tt_plant_exo e;
    double val[5];
    int i;
    TT_NODE_UNROLL
    for (i = 0; i < 5; ++i) {
        double cur = P->cur[i][l], aux = P->aux[i][l];
        tt_exo_recur(P->rein[i][l] != 0, P->coef[i][l], &cur, &aux);
        P->cur[i][l] = val[i] = cur;
        P->aux[i][l] = aux;
    }
    for (i = 0; i < 3; ++i) {
        p.dist_offset[i] = P->doff[i][l];
        p.dist_amp[i] = P->damp[i][l];
    }
    p.zeta_forcing_amp = P->zfa[l];
    tt_exo_from_sines(&p, val, &e);
    for (i = 0; i < 3; ++i) P->ex[slot][i][l] = e.d_tau[i];
    P->ex[slot][3][l] = e.sin_lambda;
    P->ex[slot][4][l] = e.zeta_forcing;
}

/* the time-only inputs at grid index kk of the stage times into slot (1: the step's middle, 2:
 * its end): tt_plant_exo_seq_next, anchored on libm for every lane at the same index */
static void exo_pass(const batch *b, chunk *c, long kk, int slot)
{
    const int nl = c->nl;
    plant_soa *P = &c->P;
    int l;
    if (kk % TT_EXO_ANCHOR == 0) {
        for (l = 0; l < nl; ++l) {
            tt_plant_exo_seq q;
            tt_plant_exo e;
            int i;
            q.half = 0.5 * b->h;
            q.k = kk - 1;
            for (i = 0; i < 5; ++i) {
                q.coef[i] = P->coef[i][l];
                q.reinsch[i] = P->rein[i][l] != 0;
                q.sh[i] = P->sh[i][l];
                q.cur[i] = P->cur[i][l];
                q.aux[i] = P->aux[i][l];
            }
            tt_plant_exo_seq_next(b->worlds[c->B.world[l]].plant, &q, &e);
            for (i = 0; i < 5; ++i) {
                P->cur[i][l] = q.cur[i];
                P->aux[i][l] = q.aux[i];
            }
            for (i = 0; i < 3; ++i) P->ex[slot][i][l] = e.d_tau[i];
            P->ex[slot][3][l] = e.sin_lambda;
            P->ex[slot][4][l] = e.zeta_forcing;
        }
        return;
    }
    TT_SIMD
    for (l = 0; l < nl; ++l) exo_lane(P, l, slot);
}

/* the faults in force over the step from t (tt_plant_faults), for the lanes that passed an onset */
static void fault_pass(const batch *b, chunk *c, double t)
{
    const int nl = c->nl;
    plant_soa *P = &c->P;
    int l, any = 0;
    for (l = 0; l < nl; ++l) any |= t >= P->tnext[l];
    if (!any) return;
    for (l = 0; l < nl; ++l) {
        const tt_plant_params *p = b->worlds[c->B.world[l]].plant;
        const double *K_u, *tau_f;
        int i, k = c->B.fk[l];
        if (!(t >= P->tnext[l])) continue;
        while (k < p->n_faults && t >= p->fault_t[k]) ++k;
        c->B.fk[l] = k;
        tt_plant_faults(p, t, &K_u, &tau_f);
        for (i = 0; i < 3; ++i) {
            P->Ku[i][l] = K_u[i];
            P->tf[i][l] = tau_f[i];
        }
        P->tnext[l] = k < p->n_faults ? p->fault_t[k] : (double)INFINITY;
    }
}

/* One RK4 step of lane l from x (kept as xp): the vector pass with far (the stage trig by the
 * polynomial alone, *far set where that is not the one-world step), or with far = NULL the
 * one-world step itself (a lane's retake) */
TT_INLINE void lane_rk4(plant_soa *P, int l, double h, int *far)
{
    tt_plant_params p;
    tt_plant_exo e[3];
    att_trig t0;
    double x[NX], Jinv[3], K_u[3], tau_f[3], u[3], tau[3];
    int i, q, finite = 1, outside;
    for (i = 0; i < 3; ++i) {
        p.J[i] = P->J[i][l];
        Jinv[i] = P->Jinv[i][l];
        K_u[i] = P->Ku[i][l];
        tau_f[i] = P->tf[i][l];
        u[i] = P->in[i][l];
    }
    p.lambda_coef = P->lc[l];
    p.lambda_zeta = P->lz[l];
    p.zeta_decay = P->za[l];
    p.zeta_gain = P->zb[l];
    for (q = 0; q < 3; ++q) {
        for (i = 0; i < 3; ++i) e[q].d_tau[i] = P->ex[q][i][l];
        e[q].sin_lambda = P->ex[q][3][l];
        e[q].zeta_forcing = P->ex[q][4][l];
    }
    t0.sphi = P->tr[0][l];
    t0.cphi = P->tr[1][l];
    t0.sth = P->tr[2][l];
    t0.cth = P->tr[3][l];
    for (q = 0; q < NX; ++q) x[q] = P->xp[q][l] = P->x[q][l];
    tt_att_tau(K_u, tau_f, u, tau);
    tt_att_rk4(&p, Jinv, tau, h, &e[0], &e[1], &e[2], &t0, x, far);
    for (q = 0; q < NX; ++q) {
        finite &= isfinite(x[q]) != 0;
        P->x[q][l] = x[q];
    }
    outside = P->thmax[l] > 0 && !(fabs(x[1]) < P->thmax[l]); /* the attitude envelope */
    P->bad[l] = !finite || outside;
}

/* the RK4 of lanes 0..nl-1 across the lanes (lane_rk4 with far) */
static void rk4_lanes(plant_soa *P, int nl, double h)
{
    int l;
    TT_SIMD
    for (l = 0; l < nl; ++l) {
        int far = 0;
        lane_rk4(P, l, h, &far);
        P->far[l] = far;
    }
}

/* lane l's step again by the one-world RK4 from its start (a stage angle beyond the polynomial's range) */
static void rk4_retake(plant_soa *P, int l, double h)
{
    int q;
    for (q = 0; q < NX; ++q) P->x[q][l] = P->xp[q][l];
    lane_rk4(P, l, h, 0);
}

/* plant step i (t = i h) of every lane, inside sample k */
static void plant_pass(const batch *b, chunk *c, long i, long k, long *kseq)
{
    const int nl = c->nl;
    plant_soa *P = &c->P;
    const double h = b->h, t = (double)i * h;
    int l, q;

    PROF(c, (*kseq + 1) % TT_EXO_ANCHOR == 0 || (*kseq + 2) % TT_EXO_ANCHOR == 0 ? PROF_ANCHOR : PROF_EXO,
         exo_pass(b, c, *kseq + 1, 1); exo_pass(b, c, *kseq + 2, 2));
    *kseq += 2;
    PROF(c, PROF_FAULT, fault_pass(b, c, t));

    PROF(c, PROF_RK4, rk4_lanes(P, nl, h));
#ifdef TT_BATCH_PROFILE
    {
        const unsigned long long t0_ = __rdtsc();
#endif
    for (l = 0; l < nl; ++l) {
        double x[NX];
        if (!c->B.live[l]) continue;
        if (P->far[l] != 0) rk4_retake(P, l, h); /* a stage angle beyond the polynomial's range: the one-world step */
        if (P->bad[l] != 0) {
            int nonfinite = 0, finite = 1;
            for (q = 0; q < NX; ++q)
                if (!isfinite(P->x[q][l])) {
                    nonfinite |= 1 << q;
                    finite = 0;
                }
            lane_x(P, l, 1, x); /* the last state inside, finite */
            stop_lane(b, c, l, finite ? TT_ERR_ENVELOPE : TT_ERR_PLANT_NONFINITE, k + 1, t, x,
                      finite ? 0 : nonfinite);
            continue;
        }
        { /* the end state's trig, for the next step and the law (attitude_step) */
            att_trig t1;
            lane_x(P, l, 0, x);
            tt_att_trig(x, &t1);
            P->tr[0][l] = t1.sphi;
            P->tr[1][l] = t1.cphi;
            P->tr[2][l] = t1.sth;
            P->tr[3][l] = t1.cth;
        }
    }
#ifdef TT_BATCH_PROFILE
        c->prof[PROF_PLANT1] += __rdtsc() - t0_;
    }
#endif
    for (q = 0; q < 5; ++q)
        for (l = 0; l < nl; ++l) P->ex[0][q][l] = P->ex[2][q][l]; /* the next step starts at this one's end */
}

/* ---- the gym environment's plant steps (batch_env_internal.h) ------------------------------ */

/* a group of the environment's worlds of the torque-level plant: the rows of the RK4 pass, and
 * each lane's world and step start */
typedef struct {
    plant_soa P;
    att_begin s[L];
    const tt_plant_params *p[L];
    tt_attitude_work *w[L];
    double h;
    int nl;
} env_att;

unsigned long tt_batch_env_att_size(void) { return (unsigned long)(sizeof(env_att) + ALIGN - 1) / ALIGN * ALIGN; }

void tt_batch_env_att_load(void *area, int n, const tt_plant_params *const *params, tt_attitude_work *const *work,
                           double h)
{
    env_att *g = (env_att *)area;
    plant_soa *P = &g->P;
    int l, i;
    g->nl = n;
    g->h = h;
    for (l = 0; l < n; ++l) {
        const tt_plant_params *p = params[l];
        g->p[l] = p;
        g->w[l] = work[l];
        for (i = 0; i < 3; ++i) {
            P->J[i][l] = p->J[i];
            P->Jinv[i][l] = 1.0 / p->J[i]; /* as attitude_step divides */
        }
        P->lc[l] = p->lambda_coef;
        P->lz[l] = p->lambda_zeta;
        P->za[l] = p->zeta_decay;
        P->zb[l] = p->zeta_gain;
        P->thmax[l] = 0; /* the envelope is the loop's check (tt_sim_step_check) */
    }
}

void tt_batch_env_att_step(void *area, const int *live, const long *i, const double *const *input, double *const *x,
                           tt_status *ps)
{
    env_att *g = (env_att *)area;
    plant_soa *P = &g->P;
    const int nl = g->nl;
    const double h = g->h;
    int l, q;
    for (l = 0; l < nl; ++l) { /* each lane's start at its own step index: attitude_step's */
        att_begin *s = &g->s[l];
        const tt_plant_exo *e[3];
        if (!live[l]) continue;
        tt_att_step_begin(g->p[l], g->w[l], i[l], h, x[l], s);
        e[0] = &g->w[l]->exo;
        e[1] = &s->mid;
        e[2] = &s->end;
        for (q = 0; q < 3; ++q) {
            int j;
            P->in[q][l] = input[l][q];
            P->Ku[q][l] = s->K_u[q];
            P->tf[q][l] = s->tau_f[q];
            for (j = 0; j < 3; ++j) P->ex[q][j][l] = e[q]->d_tau[j]; /* slot q: the step's start, middle, end */
            P->ex[q][3][l] = e[q]->sin_lambda;
            P->ex[q][4][l] = e[q]->zeta_forcing;
        }
        P->tr[0][l] = s->t0.sphi;
        P->tr[1][l] = s->t0.cphi;
        P->tr[2][l] = s->t0.sth;
        P->tr[3][l] = s->t0.cth;
        for (q = 0; q < NX; ++q) P->x[q][l] = x[l][q];
    }
    rk4_lanes(P, nl, h);
    for (l = 0; l < nl; ++l) {
        if (!live[l]) continue;
        if (P->far[l] != 0) rk4_retake(P, l, h);
        for (q = 0; q < NX; ++q) x[l][q] = P->x[q][l];
        ps[l] = tt_att_step_end(g->w[l], &g->s[l], x[l]);
    }
}

static int n_live(const chunk *c)
{
    const int nl = c->nl;
    int l, n = 0;
    for (l = 0; l < nl; ++l) n += c->B.live[l];
    return n;
}

/* The worlds base .. base + m - 1 (m <= L) to their ends. */
static void run_chunk(const batch *b, chunk *c, long base, int m)
{
    long donor = -1, k, kseq = 0;
    int l, i;

    for (l = 0; l < m; ++l) { /* the checks of tt_sim_run and the law's init */
        const tt_batch_world *wd = &b->worlds[base + l];
        tt_sim_plant plant;
        tt_status st;
        plant.model = &tt_attitude_model;
        plant.params = wd->plant;
        plant.work = 0;
        st = tt_sim_check(wd->sim, &plant, wd->x0, 0);
        if (st == TT_OK && b->law == TT_BATCH_SMC) st = tt_smc_check((const tt_smc_params *)wd->law, 0);
        if (st == TT_OK && b->law == TT_BATCH_RASTC) st = tt_rastc_check((const tt_rastc_params *)wd->law, 0);
        c->B.live[l] = st == TT_OK;
        if (st == TT_OK) {
            if (donor < 0) donor = base + l;
            continue;
        }
        {
            tt_batch_result *r = &b->res[base + l];
            r->status = TT_ERR_PARAM;
            r->rows = 0;
            r->t_stop = 0;
            r->nonfinite = 0;
            for (i = 0; i < NX; ++i) r->x_stop[i] = wd->x0[i];
            r->ise = r->iae = r->itae = r->energy = r->chattering = NAN;
            for (i = 0; i < 3; ++i) r->ise_axis[i] = NAN;
            for (i = 0; i < wd->n_windows; ++i) tt_batch_window_clear(&wd->window_results[i]);
        }
    }
    if (donor < 0) return;
    c->lim = c->delay = c->sens = c->win = 0;
    c->one_sim = 1;
    c->cursor = 0;
    c->nl = (m + VL - 1) / VL * VL < L ? (m + VL - 1) / VL * VL : L; /* a small batch runs on fewer lanes */
    for (l = 0; l < c->nl; ++l) { /* a lane without a world runs a copy of the first, masked */
        if (l >= m) c->B.live[l] = 0;
        init_lane(b, c, l, c->B.live[l] ? base + l : donor);
        for (i = 0; i < 3; ++i) c->lim |= c->Q.umax[i][l] > 0;
        c->delay |= c->P.delay[l] != 0;
        c->sens |= c->B.live[l] && c->B.sensed[l];
        c->win |= c->B.live[l] && b->worlds[c->B.world[l]].n_windows > 0;
        c->one_sim &= b->worlds[c->B.world[l]].sim == b->worlds[c->B.world[0]].sim;
    }

    for (k = 0; k <= b->N; ++k) {
        const double t = (double)(k * b->S) * b->h;
        measure_pass(b, c, k, t);
        if (!n_live(c)) break;
        PROF(c, PROF_REF, reference_pass(b, c, t));
        law_pass(b, c);
        PROF(c, PROF_ROW, law_stops(b, c, k, t); row_pass(b, c, k));
        if (k == b->N || !n_live(c)) break;
        for (i = 0; i < b->S; ++i) plant_pass(b, c, k * b->S + i, k, &kseq);
        if (c->delay) /* with a computation delay the input computed now acts over the next sample */
            for (l = 0; l < c->nl; ++l)
                if (c->P.delay[l] != 0)
                    for (i = 0; i < 3; ++i) c->P.in[i][l] = c->P.nx[i][l];
        if (!n_live(c)) break;
    }
    for (l = 0; l < c->nl; ++l) {
        double x[NX];
        if (!c->B.live[l]) continue;
        lane_x(&c->P, l, 0, x);
        stop_lane(b, c, l, TT_OK, b->N + 1, (double)(b->N * b->S) * b->h, x, 0);
    }
}

tt_status tt_batch_run(int law, long n_worlds, const tt_batch_world *worlds, tt_batch_result *results, void *work,
                       unsigned long work_size)
{
    batch b;
    chunk *c;
    long w;
    if (!worlds || !results || !work) return n_worlds == 0 && results && work ? TT_OK : TT_ERR_NULL;
    if ((law != TT_BATCH_SMC && law != TT_BATCH_RASTC && law != TT_BATCH_CONTROLLER) || n_worlds < 0
        || work_size < tt_batch_work_size())
        return TT_ERR_PARAM;
    for (w = 0; w < n_worlds; ++w) {
        const tt_batch_world *wd = &worlds[w];
        if (!wd->sim || !wd->plant) return TT_ERR_NULL;
        if (law == TT_BATCH_CONTROLLER ? !wd->controller || !wd->controller->step : !wd->law) return TT_ERR_NULL;
        if (wd->sensing && !wd->sensing->step) return TT_ERR_NULL;
        if (wd->n_windows < 0) return TT_ERR_PARAM;
        if (wd->n_windows > 0 && (!wd->windows || !wd->window_results)) return TT_ERR_NULL;
        if (!tt_batch_windows_ok(wd->n_windows, wd->windows)) return TT_ERR_PARAM;
    }
    if (n_worlds == 0) return TT_OK;
    b.law = law;
    b.h = worlds[0].sim->plant_dt;
    b.S = worlds[0].sim->substeps;
    b.N = worlds[0].sim->n_samples;
    b.dt = (tt_real)(b.S * b.h);
    b.nn = law == TT_BATCH_RASTC ? ((const tt_rastc_params *)worlds[0].law)->n_nodes : 0;
    b.cuc = law == TT_BATCH_RASTC ? ((const tt_rastc_params *)worlds[0].law)->cuc : 0;
    b.worlds = worlds;
    b.res = results;
    for (w = 0; w < n_worlds; ++w) {
        const tt_sim_params *sp = worlds[w].sim;
        if (!(sp->plant_dt == b.h) || sp->substeps != b.S || sp->n_samples != b.N) return TT_ERR_PARAM;
        if (law == TT_BATCH_RASTC && (((const tt_rastc_params *)worlds[w].law)->n_nodes != b.nn
                                      || ((const tt_rastc_params *)worlds[w].law)->cuc != b.cuc))
            return TT_ERR_PARAM;
    }
    if (b.nn < 0 || b.nn > NN) b.nn = 1; /* each world's check rejects it */
    c = (chunk *)(void *)((uintptr_t)((char *)work + ALIGN - 1) & ~(uintptr_t)(ALIGN - 1));
#ifdef TT_BATCH_PROFILE
    for (w = 0; w < PROF_N; ++w) c->prof[w] = 0;
#endif
    for (w = 0; w < n_worlds; w += L) run_chunk(&b, c, w, n_worlds - w < L ? (int)(n_worlds - w) : L);
    return TT_OK;
}

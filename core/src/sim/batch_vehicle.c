/* batch_vehicle.c - the batch engine of the rotor-level vehicle (tt_batch_vehicle.h):
 * TT_BATCH_VEHICLE_LANES worlds side by side, each sample's passes loops over the worlds: the law
 * and the actuation stage per world (scalar calls), the plant's RK4 across the worlds.
 *
 * The math is the one of the one-world loop, tt_sim_run and tt_sim_sample (sim.c) with
 * tt_vehicle_model (vehicle.c) and the actuation of vehicle_fcs.c, in the order they run it. This
 * file is built with the batch engine's flags (core/CMakeLists.txt): -ffp-contract=off (no FMA:
 * each operation rounds as in the one-world build), -fno-trapping-math, never fast-math. */
#define TT_BATCH_BUILD 1

#include <stddef.h>
#include <stdint.h>

#include "tiltri/sim/tt_batch_vehicle.h"
#include "tiltri/tt_check.h"
#include "sim_internal.h"

#define L TT_BATCH_VEHICLE_LANES
#define NX TT_VEHICLE_NX
#define NU TT_VEHICLE_NU

/* a chunk: one world per lane */
typedef struct {
    tt_vehicle_work w[L];   /* the plant's work of each lane                  */
    double x[L][NX];        /* plant state                                    */
    double xp[L][NX];       /* at the start of the last step                  */
    double in[L][NU];       /* input held over the sample                     */
    double nx[L][NU];       /* input computed at this sample                  */
    tt_output out[L];       /* the law's output at this sample                */
    tt_actuation act[L];    /* the world's actuation stage                    */
    /* indices over the rows logged, and the last row */
    double ise[L], ise3[L][3], iae[L], itae[L], en[L], chat[L], pe[L][3], pu[L][3];
    long world[L]; /* the lane's world                                         */
    int live[L];   /* 1 while the lane's world runs                            */
    long cursor[L]; /* the command's trajectory interval                       */
    int nl;        /* lanes in use                                              */
} chunk;

#define ALIGN 64

unsigned long tt_batch_vehicle_work_size(void) { return (unsigned long)(sizeof(chunk) + ALIGN); }

typedef struct {
    int S;
    long N;
    double h;
    const tt_batch_vehicle_world *worlds;
    tt_batch_vehicle_result *res;
} batch;

static void nan_indices(tt_batch_vehicle_result *r)
{
    int i;
    r->ise = r->iae = r->itae = r->energy = r->chattering = NAN;
    for (i = 0; i < 3; ++i) r->ise_axis[i] = NAN;
}

/* Lane l's world ends (tt_sim_run's stop()): its report and indices; the lane is masked. */
static void stop_lane(const batch *b, chunk *c, int l, int status, long rows, double t, const double *x, int nonfinite)
{
    tt_batch_vehicle_result *r = &b->res[c->world[l]];
    int i;
    r->status = status;
    r->rows = rows;
    r->t_stop = t;
    for (i = 0; i < NX; ++i) r->x_stop[i] = x[i];
    r->nonfinite = nonfinite;
    if (rows >= 2) {
        r->ise = c->ise[l];
        for (i = 0; i < 3; ++i) r->ise_axis[i] = c->ise3[l][i];
        r->iae = c->iae[l];
        r->itae = c->itae[l];
        r->energy = c->en[l];
        r->chattering = c->chat[l] / ((double)((rows - 1) * b->S) * b->h - 0.0); /* duration t[-1] - t[0] */
    } else {
        nan_indices(r);
    }
    c->live[l] = 0;
}

/* row k of lane l's log (t_k, e1, u) into its indices (tt_batch.h's sums, in its order) */
static void row_lane(chunk *c, int l, int first, double t, double tp)
{
    const double d = t - tp;
    double e[3], u[3];
    int i;
    for (i = 0; i < 3; ++i) {
        e[i] = (double)c->out[l].e1[i];
        u[i] = (double)c->out[l].u[i];
    }
    if (!first) {
        const double *pe = c->pe[l], *pu = c->pu[l];
        const double y = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        const double yp = pe[0] * pe[0] + pe[1] * pe[1] + pe[2] * pe[2];
        const double a = fabs(e[0]) + fabs(e[1]) + fabs(e[2]);
        const double ap = fabs(pe[0]) + fabs(pe[1]) + fabs(pe[2]);
        const double us = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        const double usp = pu[0] * pu[0] + pu[1] * pu[1] + pu[2] * pu[2];
        c->ise[l] += d * (y + yp) / 2.0;
        for (i = 0; i < 3; ++i) c->ise3[l][i] += d * (e[i] * e[i] + pe[i] * pe[i]) / 2.0;
        c->iae[l] += d * (a + ap) / 2.0;
        c->itae[l] += d * (t * a + tp * ap) / 2.0;
        c->en[l] += d * (us + usp) / 2.0;
        c->chat[l] += fabs(u[0] - pu[0]) + fabs(u[1] - pu[1]) + fabs(u[2] - pu[2]);
    }
    for (i = 0; i < 3; ++i) {
        c->pe[l][i] = e[i];
        c->pu[l][i] = u[i];
    }
}

/* every member of a law's output 0, as tt_sim_run sets it before each step */
static void clear_output(tt_output *o)
{
    int q;
    for (q = 0; q < 3; ++q) o->u[q] = o->e1[q] = o->e2[q] = o->v[q] = 0;
    o->th1_hat = o->th2_hat = o->r = o->theta_norm = 0;
}

/* sample k of every running lane up to the plant: the law, the actuation stage, the input hold,
 * the plant's discrete events and the row (tt_sim_run, tt_sim_sample) */
static void sample_pass(const batch *b, chunk *c, long k, double t)
{
    int l, q;
    for (l = 0; l < c->nl; ++l) {
        const tt_batch_vehicle_world *wd = &b->worlds[c->world[l]];
        const tt_controller *law = wd->law;
        tt_actuation_record arec;
        tt_meas meas;
        tt_ref ref;
        tt_status st;
        double *x = c->x[l];
        if (!c->live[l]) continue;
        for (q = 0; q < 3; ++q) { /* perfect sensing */
            meas.Z[q] = (tt_real)x[q];
            meas.Omega[q] = (tt_real)x[3 + q];
            meas.accel[q] = 0;
            meas.gyro[q] = meas.gyro_filtered[q] = (tt_real)x[3 + q];
        }
        tt_command_eval_at(&wd->sim->command, t, &c->cursor[l], &ref);
        clear_output(&c->out[l]);
        st = law->step(law->params, law->state, &meas, &ref, (tt_real)(wd->sim->substeps * wd->sim->plant_dt),
                       &c->out[l]);
        if (st == TT_OK && !tt_all_finite(c->out[l].u, 3)) st = TT_ERR_OUTPUT_NONFINITE;
        if (st == TT_OK) st = c->act[l].step(c->act[l].params, c->act[l].state, t, x, &c->out[l], c->nx[l], &arec);
        if (st != TT_OK) {
            stop_lane(b, c, l, st, k, t, x, 0);
            continue;
        }
        if (!wd->sim->compute_delay || k == 0)
            for (q = 0; q < NU; ++q) c->in[l][q] = c->nx[l][q];
        tt_vehicle_model.sample(wd->vehicle, &c->w[l], t, c->in[l], x);
        row_lane(c, l, k == 0, t, (double)((k - 1) * b->S) * b->h);
    }
}

/* plant step i (t = i h) of every running lane, inside sample k */
static void plant_pass(const batch *b, chunk *c, long i, long k)
{
    const double h = b->h;
    int l, q;
    for (l = 0; l < c->nl; ++l) {
        const tt_batch_vehicle_world *wd = &b->worlds[c->world[l]];
        double *x = c->x[l], *xp = c->xp[l];
        tt_status ps;
        int grounded, outside;
        if (!c->live[l]) continue;
        for (q = 0; q < NX; ++q) xp[q] = x[q];
        ps = tt_vehicle_model.step(wd->vehicle, &c->w[l], i, h, c->in[l], x);
        grounded = ps == TT_STOP_LANDED || ps == TT_STOP_CRASHED;
        outside = wd->sim->theta_max > 0 && !(fabs(x[1]) < wd->sim->theta_max); /* the attitude envelope */
        if (grounded && !outside) {
            stop_lane(b, c, l, ps, k + 1, (double)(i + 1) * h, x, 0);
        } else if (ps != TT_OK && !grounded) {
            int nonfinite = 0;
            for (q = 0; q < NX; ++q)
                if (!isfinite(x[q])) nonfinite |= 1 << q;
            for (q = 0; q < NX; ++q) x[q] = xp[q];
            stop_lane(b, c, l, TT_ERR_PLANT_NONFINITE, k + 1, (double)i * h, xp, nonfinite);
        } else if (outside) {
            for (q = 0; q < NX; ++q) x[q] = xp[q];
            stop_lane(b, c, l, TT_ERR_ENVELOPE, k + 1, (double)i * h, xp, 0);
        }
    }
}

static int n_live(const chunk *c)
{
    int l, n = 0;
    for (l = 0; l < c->nl; ++l) n += c->live[l];
    return n;
}

/* the checks of tt_sim_run for world wd; TT_OK or TT_ERR_PARAM */
static tt_status check_world(const tt_batch_vehicle_world *wd)
{
    tt_sim_plant plant;
    const tt_controller *law = wd->law;
    plant.model = &tt_vehicle_model;
    plant.params = wd->vehicle;
    plant.work = 0;
    if (tt_sim_check(wd->sim, &plant, wd->x0, 1) != TT_OK) return TT_ERR_PARAM;
    if (law->n_weights < 0 || (law->n_weights > 0 && !law->weights)) return TT_ERR_PARAM;
    if (wd->fcs->stack != 0 || wd->fcs->nav != 0) return TT_ERR_PARAM;
    return TT_OK;
}

/* The worlds base .. base + m - 1 (m <= L) to their ends. */
static void run_chunk(const batch *b, chunk *c, long base, int m)
{
    long k;
    int l, i, q;

    c->nl = m;
    for (l = 0; l < m; ++l) {
        const tt_batch_vehicle_world *wd = &b->worlds[base + l];
        tt_batch_vehicle_result *r = &b->res[base + l];
        c->world[l] = base + l;
        c->live[l] = check_world(wd) == TT_OK;
        if (!c->live[l]) {
            r->status = TT_ERR_PARAM;
            r->rows = 0;
            r->t_stop = 0;
            r->nonfinite = 0;
            for (q = 0; q < NX; ++q) r->x_stop[q] = wd->x0[q];
            nan_indices(r);
            continue;
        }
        for (q = 0; q < NX; ++q) c->x[l][q] = c->xp[l][q] = wd->x0[q];
        for (q = 0; q < NU; ++q) c->in[l][q] = c->nx[l][q] = 0.0;
        c->cursor[l] = 0;
        c->ise[l] = c->iae[l] = c->itae[l] = c->en[l] = c->chat[l] = 0;
        for (i = 0; i < 3; ++i) c->ise3[l][i] = c->pe[l][i] = c->pu[l][i] = 0;
        tt_vehicle_model.start(wd->vehicle, wd->sim->plant_dt, &c->w[l]);
        tt_actuation_vehicle(&c->act[l], wd->fcs, wd->fcs_state);
    }

    for (k = 0; k <= b->N; ++k) {
        const double t = (double)(k * b->S) * b->h;
        sample_pass(b, c, k, t);
        if (k == b->N || !n_live(c)) break;
        for (i = 0; i < b->S; ++i) plant_pass(b, c, k * b->S + i, k);
        for (l = 0; l < c->nl; ++l) /* with a computation delay the input computed now acts over the next sample */
            if (c->live[l] && b->worlds[c->world[l]].sim->compute_delay)
                for (q = 0; q < NU; ++q) c->in[l][q] = c->nx[l][q];
        if (!n_live(c)) break;
    }
    for (l = 0; l < c->nl; ++l)
        if (c->live[l]) stop_lane(b, c, l, TT_OK, b->N + 1, (double)(b->N * b->S) * b->h, c->x[l], 0);
}

tt_status tt_batch_vehicle_run(long n_worlds, const tt_batch_vehicle_world *worlds, tt_batch_vehicle_result *results,
                               void *work, unsigned long work_size)
{
    batch b;
    chunk *c;
    long w;
    if (!worlds || !results || !work) return n_worlds == 0 && results && work ? TT_OK : TT_ERR_NULL;
    if (n_worlds < 0 || work_size < tt_batch_vehicle_work_size()) return TT_ERR_PARAM;
    for (w = 0; w < n_worlds; ++w) {
        const tt_batch_vehicle_world *wd = &worlds[w];
        if (!wd->sim || !wd->vehicle || !wd->fcs || !wd->fcs_state || !wd->law || !wd->law->step) return TT_ERR_NULL;
    }
    if (n_worlds == 0) return TT_OK;
    b.h = worlds[0].sim->plant_dt;
    b.S = worlds[0].sim->substeps;
    b.N = worlds[0].sim->n_samples;
    b.worlds = worlds;
    b.res = results;
    for (w = 0; w < n_worlds; ++w) {
        const tt_sim_params *sp = worlds[w].sim;
        if (!(sp->plant_dt == b.h) || sp->substeps != b.S || sp->n_samples != b.N) return TT_ERR_PARAM;
    }
    c = (chunk *)(void *)((uintptr_t)((char *)work + ALIGN - 1) & ~(uintptr_t)(ALIGN - 1));
    for (w = 0; w < n_worlds; w += L) run_chunk(&b, c, w, n_worlds - w < L ? (int)(n_worlds - w) : L);
    return TT_OK;
}

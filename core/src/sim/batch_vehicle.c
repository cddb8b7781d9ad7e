/* batch_vehicle.c - the batch engine of the rotor-level vehicle (tt_batch_vehicle.h):
 * TT_BATCH_VEHICLE_LANES worlds side by side, each sample's passes loops over the worlds: the
 * flight software (sensing, outer loops, navigation, the law, the actuation stage) per world
 * (scalar calls), the plant's RK4 across the worlds.
 *
 * The math is the one of the one-world loop, tt_sim_run and tt_sim_sample (sim.c) with
 * tt_vehicle_model (vehicle.c) and the actuation of vehicle_fcs.c, in the order they run it. This
 * file is built with the batch engine's flags (core/CMakeLists.txt): -ffp-contract=off (no FMA:
 * each operation rounds as in the one-world build), -fno-trapping-math, never fast-math. */
#include "batch_internal.h" /* first: the build's macros */
#if defined(TT_BATCH_LIGHT)
#elif defined(__GNUC__) && !defined(__clang__)
#define TT_UNROLL_NX _Pragma("GCC unroll 32")
#elif defined(__clang__)
#define TT_UNROLL_NX _Pragma("unroll")
#endif
#define TT_OCV_SELECT 1

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "tiltri/sim/tt_batch_vehicle.h"
#include "tiltri/tt_check.h"
#include "sim_internal.h"
#include "batch_env_internal.h"
#include "../world/vehicle_internal.h"

#ifdef TT_BATCH_PROFILE /* the passes bench_batch_vehicle_prof times */
enum { PROF_LAW, PROF_BEGIN, PROF_RK4, PROF_END, PROF_N };
static const char *const prof_names[PROF_N] = {"law_actuation_row", "step_begin", "rk4", "step_end_and_stops"};
#endif

#define L TT_BATCH_VEHICLE_LANES
#define NX TT_VEHICLE_NX
#define NU TT_VEHICLE_NU

/* The plant's side of a chunk for the RK4 pass across lanes: every member a row of L values, one
 * per lane; the world's constants that the derivative reads (set at the start), and what each
 * step's start holds (veh_begin) with its start and end states. */
typedef struct {
    double kf[L], km[L], J[3][L], lc[L], lz[L], za[L], zb[L], g[L], rho[L], cda[3][L], kh[L], Jr[L];
    double pos[3][3][L], spin[3][L], cap[L], res[L], iaux[L], etam[L], cells[L];
    double a0[3][3][L], b[3][3][L], m0[3][3][L], m1[3][3][L], Jinv[3][L], imass[L], iup[L], idown[L], iservo[L];
    double wind[3][L];                       /* wind_now over the step         [m/s]  */
    double eta[3][L];                        /* effectiveness in force                */
    double aservo[3][L], wc[3][L], target[3][L], rate[3][L]; /* veh_aim */
    double ex[3][5][L];                      /* e0, mid, end: d_tau (3), sin_lambda, zeta_forcing */
    double t0[12][L];                        /* veh_trig of the start state           */
    double F[3][L], M[3][L];                 /* its rotor wrench                      */
    double X[NX][L];                         /* start state (after the fault changes) */
    double Y[NX][L];                         /* end state                             */
    double far[L];                           /* 1: a stage angle beyond the polynomial's range */
} veh_soa;

/* a chunk: one world per lane */
typedef struct {
    tt_vehicle_work w[L];   /* the plant's work of each lane                  */
    double x[L][NX];        /* plant state                                    */
    double xp[L][NX];       /* at the start of the last step                  */
    double in[L][NU];       /* input held over the sample                     */
    double nx[L][NU];       /* input computed at this sample                  */
    tt_output out[L];       /* the law's output at this sample                */
    veh_begin vb[L];        /* what the current step's start holds            */
    veh_soa V;              /* the RK4 pass's rows                            */
    /* indices over the rows logged, and the last row */
    double ise[L], ise3[L][3], iae[L], itae[L], en[L], chat[L], pe[L][3], pu[L][3];
    long world[L]; /* the lane's world                                         */
    int live[L];   /* 1 while the lane's world runs                            */
    long cursor[L]; /* the command's trajectory interval                       */
    int nl;        /* lanes in use                                              */
    int mode;      /* the RK4 pass across lanes: 1 + drag + 2 rotor_inertia + 4 battery for worlds with 3
                    * rotors and no ideal actuators (lane_mode), the chunk's most common; 0: none */
    int vec[L];    /* 1: the lane's world is of the chunk's mode (the others step alone)      */
    int servo[3];  /* the mode's rotors with a servo (tt_vehicle_work.servo)                   */
#ifdef TT_BATCH_PROFILE
    unsigned long long prof[PROF_N];
#endif
} chunk;

#define ALIGN 64

unsigned long tt_batch_vehicle_work_size(void) { return (unsigned long)(sizeof(chunk) + ALIGN); }

static chunk *chunk_of(void *work) { return (chunk *)(void *)((uintptr_t)((char *)work + ALIGN - 1) & ~(uintptr_t)(ALIGN - 1)); }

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
    {
        const tt_batch_vehicle_world *wd = &b->worlds[c->world[l]];
        long j;
        for (j = 0; j < wd->n_windows; ++j) tt_batch_window_end(&wd->windows[j], &wd->window_results[j]);
    }
    c->live[l] = 0;
}

/* row k of lane l's log (t_k, e1, u) into its indices (tt_batch.h's sums, in its order) */
static void row_lane(chunk *c, int l, int first, double t, double tp)
{
    double e[3], u[3];
    int i;
    for (i = 0; i < 3; ++i) {
        e[i] = (double)c->out[l].e1[i];
        u[i] = (double)c->out[l].u[i];
    }
    if (!first) {
        tt_batch_row_terms r;
        tt_batch_row(e, c->pe[l], u, c->pu[l], t, tp, &r);
        c->ise[l] += r.ise;
        for (i = 0; i < 3; ++i) c->ise3[l][i] += r.ise3[i];
        c->iae[l] += r.iae;
        c->itae[l] += r.itae;
        c->en[l] += r.en;
        c->chat[l] += r.chat;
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

/* the actuation of attitude flight (vehicle_fcs.c, stack = 0, nav = 0) without its record: the
 * thrust command from the attitude and the true down position and velocity, the law's torque,
 * allocated to the vehicle's input [w_cmd, tilt_cmd] */
static tt_status actuate(const tt_vehicle_fcs_params *p, tt_vehicle_fcs_state *s, const double *x,
                         const tt_output *out, double *input)
{
    const tt_real Z[3] = {(tt_real)x[0], (tt_real)x[1], (tt_real)x[2]};
    tt_real demand[4];
    tt_alloc_output a;
    tt_status st;
    int i;
    st = tt_thrust_cmd(&p->thrust, Z, (tt_real)x[9], (tt_real)x[12], &demand[0]); /* down position, velocity */
    for (i = 0; i < 3; ++i) demand[1 + i] = out->u[i];
    if (st == TT_OK) st = tt_alloc_step(&p->alloc, &s->alloc, demand, &a);
    if (st != TT_OK) return st;
    for (i = 0; i < 3; ++i) {
        input[i] = (double)a.w_cmd[i];
        input[3 + i] = (double)a.tilt_cmd[i];
    }
    return TT_OK;
}

/* lane l's flight software at sample k as tt_sim_run runs it for any flight control and sensing:
 * the sensing stage (or perfect sensing, with the specific force for the outer loops), the
 * command, the outer loops and the navigation filter (the actuation's guide), the law and the
 * actuation stage; the input computed into c->nx[l] and *ref the law's reference. TT_OK or the
 * status that ends the world. */
static tt_status flight_lane(const tt_batch_vehicle_world *wd, chunk *c, int l, double t, tt_ref *ref)
{
    const tt_controller *law = wd->law;
    const double *x = c->x[l];
    tt_actuation act;
    tt_actuation_record arec; /* not logged: what the actuation and the sensing write goes nowhere */
    tt_sensing_record srec;
    tt_sim_plant plant;
    tt_meas meas;
    tt_status st;
    tt_actuation_vehicle(&act, wd->fcs, wd->fcs_state);
    plant.model = &tt_vehicle_model;
    plant.params = wd->vehicle;
    plant.work = &c->w[l];
    st = tt_sim_measure(&plant, wd->sensing, act.guide != 0, x, &meas, &srec);
    if (st != TT_OK) return st;
    tt_command_eval_at(&wd->sim->command, t, &c->cursor[l], ref);
    if (act.guide) { /* the outer loops set the law's reference */
        st = act.guide(act.params, act.state, t, x, &meas, ref);
        if (st != TT_OK) return st;
    }
    clear_output(&c->out[l]);
    st = law->step(law->params, law->state, &meas, ref, (tt_real)(wd->sim->substeps * wd->sim->plant_dt),
                   &c->out[l]);
    if (st == TT_OK && !tt_all_finite(c->out[l].u, 3)) st = TT_ERR_OUTPUT_NONFINITE;
    if (st != TT_OK) return st;
    /* attitude flight: its actuation without the record (the same operations) */
    return wd->fcs->stack ? act.step(act.params, act.state, t, x, &c->out[l], c->nx[l], &arec)
                          : actuate(wd->fcs, wd->fcs_state, x, &c->out[l], c->nx[l]);
}

/* sample k of every running lane up to the plant: the flight software, the input hold, the
 * plant's discrete events and the row (tt_sim_run, tt_sim_sample) */
static void sample_pass(const batch *b, chunk *c, long k, double t)
{
    int l, q;
    for (l = 0; l < c->nl; ++l) {
        const tt_batch_vehicle_world *wd = &b->worlds[c->world[l]];
        tt_ref ref;
        tt_status st;
        double *x = c->x[l];
        if (!c->live[l]) continue;
        st = flight_lane(wd, c, l, t, &ref);
        if (st != TT_OK) {
            stop_lane(b, c, l, st, k, t, x, 0);
            continue;
        }
        if (!wd->sim->compute_delay || k == 0)
            for (q = 0; q < NU; ++q) c->in[l][q] = c->nx[l][q];
        tt_vehicle_model.sample(wd->vehicle, &c->w[l], t, c->in[l], x);
        row_lane(c, l, k == 0, t, (double)((k - 1) * b->S) * b->h);
        if (wd->n_windows > 0) { /* the row into the world's response windows */
            double yd[3], e1[3];
            long j;
            for (q = 0; q < 3; ++q) {
                yd[q] = (double)ref.yd[q];
                e1[q] = (double)c->out[l].e1[q];
            }
            for (j = 0; j < wd->n_windows; ++j) tt_batch_window_row(&wd->windows[j], &wd->window_results[j], t, yd, e1);
        }
    }
}

/* ---- the plant ----------------------------------------------------------------------------- */

/* lane l's constants into the rows (the world's params p and its started work w) */
static void put_consts(veh_soa *V, int l, const tt_vehicle_params *p, const tt_vehicle_work *w)
{
    int i, q;
    V->kf[l] = p->k_f;
    V->km[l] = p->k_m;
    for (i = 0; i < 3; ++i) {
        V->J[i][l] = p->att.J[i];
        V->cda[i][l] = p->cda[i];
        V->spin[i][l] = p->spin[i];
        V->Jinv[i][l] = w->Jinv[i];
        for (q = 0; q < 3; ++q) {
            V->pos[i][q][l] = p->pos[i][q];
            V->a0[i][q][l] = w->a0[i][q];
            V->b[i][q][l] = w->b[i][q];
            V->m0[i][q][l] = w->m0[i][q];
            V->m1[i][q][l] = w->m1[i][q];
        }
    }
    V->lc[l] = p->att.lambda_coef;
    V->lz[l] = p->att.lambda_zeta;
    V->za[l] = p->att.zeta_decay;
    V->zb[l] = p->att.zeta_gain;
    V->g[l] = p->g;
    V->rho[l] = p->rho;
    V->kh[l] = p->k_h;
    V->Jr[l] = p->J_r;
    V->cap[l] = p->capacity;
    V->res[l] = p->resistance;
    V->iaux[l] = p->i_aux;
    V->etam[l] = p->eta_m;
    V->cells[l] = (double)p->cells;
    V->imass[l] = w->inv_mass;
    V->iup[l] = w->inv_tau_up;
    V->idown[l] = w->inv_tau_down;
    V->iservo[l] = w->inv_tau_servo;
}

/* lane l's step start (c->vb[l], its state x) into the rows */
static void put_begin(veh_soa *V, int l, const veh_begin *s, const double *x, const double *wind)
{
    int i, q;
    for (i = 0; i < 3; ++i) {
        V->wind[i][l] = wind[i];
        V->eta[i][l] = s->eta[i];
        V->aservo[i][l] = s->a.servo[i];
        V->wc[i][l] = s->a.wc[i];
        V->target[i][l] = s->a.target[i];
        V->rate[i][l] = s->a.rate[i];
        V->F[i][l] = s->F[i];
        V->M[i][l] = s->M[i];
        V->ex[0][i][l] = s->e0.d_tau[i];
        V->ex[1][i][l] = s->mid.d_tau[i];
        V->ex[2][i][l] = s->end.d_tau[i];
        V->t0[6 + i][l] = s->t0.sa[i];
        V->t0[9 + i][l] = s->t0.ca[i];
    }
    V->ex[0][3][l] = s->e0.sin_lambda;
    V->ex[1][3][l] = s->mid.sin_lambda;
    V->ex[2][3][l] = s->end.sin_lambda;
    V->ex[0][4][l] = s->e0.zeta_forcing;
    V->ex[1][4][l] = s->mid.zeta_forcing;
    V->ex[2][4][l] = s->end.zeta_forcing;
    V->t0[0][l] = s->t0.att.sphi;
    V->t0[1][l] = s->t0.att.cphi;
    V->t0[2][l] = s->t0.att.sth;
    V->t0[3][l] = s->t0.att.cth;
    V->t0[4][l] = s->t0.spsi;
    V->t0[5][l] = s->t0.cpsi;
    for (q = 0; q < NX; ++q) V->X[q][l] = x[q];
}

/* One RK4 step of lane l from the rows: the step of veh_rk4 on lane-local copies of the values it
 * reads (n_rotors 3 and the flags constants of the pass), the stage trig by the polynomial alone,
 * *far set where that is not the one-world step. */
TT_INLINE void lane_rk4(veh_soa *V, int l, double h, double *far, const int drag, const int ri, const int bat,
                        const int *servo)
{
    tt_vehicle_params p;
    tt_vehicle_work w;
    veh_begin s;
    double eta[3], x[NX];
    int i, q;
    p.n_rotors = 3;
    p.drag = drag;
    p.rotor_inertia = ri;
    p.battery = bat;
    p.k_f = V->kf[l];
    p.k_m = V->km[l];
    for (i = 0; i < 3; ++i) {
        p.att.J[i] = V->J[i][l];
        p.cda[i] = V->cda[i][l];
        p.spin[i] = V->spin[i][l];
        w.Jinv[i] = V->Jinv[i][l];
        w.servo[i] = servo[i];
        w.wind_now[i] = V->wind[i][l];
        for (q = 0; q < 3; ++q) {
            p.pos[i][q] = V->pos[i][q][l];
            w.a0[i][q] = V->a0[i][q][l];
            w.b[i][q] = V->b[i][q][l];
            w.m0[i][q] = V->m0[i][q][l];
            w.m1[i][q] = V->m1[i][q][l];
        }
        eta[i] = V->eta[i][l];
        s.a.motor[i] = 1; /* every rotor of the mode's worlds follows its command */
        s.a.servo[i] = V->aservo[i][l];
        s.a.wc[i] = V->wc[i][l];
        s.a.target[i] = V->target[i][l];
        s.a.rate[i] = V->rate[i][l];
        s.F[i] = V->F[i][l];
        s.M[i] = V->M[i][l];
        s.e0.d_tau[i] = V->ex[0][i][l];
        s.mid.d_tau[i] = V->ex[1][i][l];
        s.end.d_tau[i] = V->ex[2][i][l];
        s.t0.sa[i] = V->t0[6 + i][l];
        s.t0.ca[i] = V->t0[9 + i][l];
    }
    s.e0.sin_lambda = V->ex[0][3][l];
    s.mid.sin_lambda = V->ex[1][3][l];
    s.end.sin_lambda = V->ex[2][3][l];
    s.e0.zeta_forcing = V->ex[0][4][l];
    s.mid.zeta_forcing = V->ex[1][4][l];
    s.end.zeta_forcing = V->ex[2][4][l];
    s.t0.att.sphi = V->t0[0][l];
    s.t0.att.cphi = V->t0[1][l];
    s.t0.att.sth = V->t0[2][l];
    s.t0.att.cth = V->t0[3][l];
    s.t0.spsi = V->t0[4][l];
    s.t0.cpsi = V->t0[5][l];
    s.eta = eta;
    s.a.eta = eta;
    p.att.lambda_coef = V->lc[l];
    p.att.lambda_zeta = V->lz[l];
    p.att.zeta_decay = V->za[l];
    p.att.zeta_gain = V->zb[l];
    p.g = V->g[l];
    p.rho = V->rho[l];
    p.k_h = V->kh[l];
    p.J_r = V->Jr[l];
    p.capacity = V->cap[l];
    p.resistance = V->res[l];
    p.i_aux = V->iaux[l];
    p.eta_m = V->etam[l];
    p.cells = (int)V->cells[l];
    w.inv_mass = V->imass[l];
    w.inv_tau_up = V->iup[l];
    w.inv_tau_down = V->idown[l];
    w.inv_tau_servo = V->iservo[l];
    TT_UNROLL_NX
    for (q = 0; q < NX; ++q) x[q] = V->X[q][l];
    veh_rk4(&p, &w, &s, h, x, far);
    TT_UNROLL_NX
    for (q = 0; q < NX; ++q) V->Y[q][l] = x[q];
}

/* the RK4 pass of a chunk's lanes in mode m (chunk.mode), one loop the compiler vectorises */
#define RK4_PASS(name, drag, ri, bat)                            \
    static void name(veh_soa *V, int nl, double h, const int *servo) \
    {                                                            \
        int l;                                                   \
        TT_SIMD                                                  \
        for (l = 0; l < nl; ++l) {                               \
            double far = 0.0;                                    \
            lane_rk4(V, l, h, &far, drag, ri, bat, servo);       \
            V->far[l] = far;                                     \
        }                                                        \
    }
/* the two modes of the shipped scenarios as constants (vehicle_paper: no world term; vehicle_real:
 * every one), their terms folded away or in; any other mix with its flags read at run time, the
 * same operations (each of the 8 as a constant cost 50 s of compilation a build for little) */
RK4_PASS(rk4_pass_none, 0, 0, 0)
RK4_PASS(rk4_pass_all, 1, 1, 1)

static void rk4_pass_mixed(veh_soa *V, int nl, double h, const int *servo, int drag, int ri, int bat)
{
    int l;
    TT_SIMD
    for (l = 0; l < nl; ++l) {
        double far = 0.0;
        lane_rk4(V, l, h, &far, drag, ri, bat, servo);
        V->far[l] = far;
    }
}

/* the RK4 pass of lanes 0..nl-1 in mode (chunk.mode, not 0) */
static void rk4_lanes(veh_soa *V, int nl, int mode, const int *servo, double h)
{
    const int m = (mode - 1) & 7;
    if (m == 0)
        rk4_pass_none(V, nl, h, servo);
    else if (m == 7)
        rk4_pass_all(V, nl, h, servo);
    else
        rk4_pass_mixed(V, nl, h, servo, m & 1, (m >> 1) & 1, (m >> 2) & 1);
}

static void rk4_pass(chunk *c, double h) { rk4_lanes(&c->V, c->nl, c->mode, c->servo, h); }

/* lane l's mode: 1 + drag + 2 rotor_inertia + 4 battery + 8 (the rotors with a servo, 3 bits) with 3
 * rotors and no ideal actuators, else 0 */
static int lane_mode(const tt_vehicle_params *p, const tt_vehicle_work *w)
{
    return p->n_rotors != 3 || p->ideal ? 0
                                        : 1 + p->drag + 2 * p->rotor_inertia + 4 * p->battery
                                              + 8 * (w->servo[0] + 2 * w->servo[1] + 4 * w->servo[2]);
}

/* the most common of the modes lm[0..n-1] (-1: a lane that does not run), not 0 where one is; the
 * servos of that mode into servo */
static int common_mode(int n, const int *lm, int servo[3])
{
    int count[65], l, m, best = 0;
    for (m = 0; m < 65; ++m) count[m] = 0;
    for (l = 0; l < n; ++l)
        if (lm[l] >= 0) ++count[lm[l]];
    for (m = 1; m < 65; ++m)
        if (count[m] > count[best] || (best == 0 && count[m] > 0)) best = m;
    for (m = 0; m < 3; ++m) servo[m] = best ? ((best - 1) >> (3 + m)) & 1 : 0;
    return best;
}

/* the chunk's mode (chunk.mode): the most common of its running lanes', and which lanes run in it */
static void chunk_mode(const batch *b, chunk *c)
{
    int lm[L], l;
    for (l = 0; l < L; ++l) /* every lane set: GCC cannot see that only the first nl are read */
        lm[l] = l < c->nl && c->live[l] ? lane_mode(b->worlds[c->world[l]].vehicle, &c->w[l]) : -1;
    c->mode = common_mode(c->nl, lm, c->servo);
    for (l = 0; l < c->nl; ++l) c->vec[l] = c->mode && lm[l] == c->mode;
}

/* plant step i (t = i h) of every running lane, inside sample k: the step's start per lane, the
 * RK4 across the lanes (or per lane), the end per lane with the loop's stops (tt_sim_sample) */
static void plant_pass(const batch *b, chunk *c, long i, long k)
{
    const double h = b->h;
    int l, q;
    PROF(c, PROF_BEGIN, {
        for (l = 0; l < c->nl; ++l) {
            const tt_vehicle_params *p = b->worlds[c->world[l]].vehicle;
            double *x = c->x[l];
            if (!c->live[l]) continue;
            for (q = 0; q < NX; ++q) c->xp[l][q] = x[q];
            veh_step_begin(p, &c->w[l], i, h, c->in[l], x, &c->vb[l]);
            if (c->vec[l]) put_begin(&c->V, l, &c->vb[l], x, c->w[l].wind_now);
        }
    });
    PROF(c, PROF_RK4, {
        if (c->mode) rk4_pass(c, h);
        for (l = 0; l < c->nl; ++l)
            if (c->live[l] && !c->vec[l]) veh_rk4(b->worlds[c->world[l]].vehicle, &c->w[l], &c->vb[l], h, c->x[l], 0);
    });
#ifdef TT_BATCH_PROFILE
    {
        const unsigned long long t0_ = __rdtsc();
#endif
    for (l = 0; l < c->nl; ++l) {
        const tt_batch_vehicle_world *wd = &b->worlds[c->world[l]];
        double *x = c->x[l];
        tt_sim_report rep;
        if (!c->live[l]) continue;
        if (c->vec[l]) {
            if (c->V.far[l] != 0) { /* a stage angle beyond the polynomial's range: the one-world step */
                for (q = 0; q < NX; ++q) x[q] = c->V.X[q][l];
                veh_rk4(wd->vehicle, &c->w[l], &c->vb[l], h, x, 0);
            } else {
                for (q = 0; q < NX; ++q) x[q] = c->V.Y[q][l];
            }
        }
        /* the loop's stops after the step (the ground, a non-finite state, the envelope) */
        if (tt_sim_step_check(wd->sim, NX, k, i, veh_step_end(wd->vehicle, &c->w[l], &c->vb[l], x), x, c->xp[l], &rep)
            != TT_OK)
            stop_lane(b, c, l, rep.status, rep.rows, rep.t_stop, rep.x_stop, rep.nonfinite);
    }
#ifdef TT_BATCH_PROFILE
        c->prof[PROF_END] += __rdtsc() - t0_;
    }
#endif
}

/* ---- the gym environment's plant steps (batch_env_internal.h) ------------------------------ */

/* a group of the environment's worlds of the vehicle: the rows of the RK4 pass (the lanes of the
 * group's mode packed in the first rows), and each lane's world and step start */
typedef struct {
    veh_soa V;
    veh_begin vb[L];
    const tt_vehicle_params *p[L];
    tt_vehicle_work *w[L];
    int row[L];   /* the lane's row in V, -1: it steps alone (not of the mode) */
    double h;
    int nl, nv;   /* lanes, and rows (lanes of the mode)                        */
    int mode, servo[3];
} env_veh;

unsigned long tt_batch_env_veh_size(void) { return (unsigned long)(sizeof(env_veh) + ALIGN - 1) / ALIGN * ALIGN; }

void tt_batch_env_veh_load(void *area, int n, const tt_vehicle_params *const *params, tt_vehicle_work *const *work,
                           double h)
{
    env_veh *g = (env_veh *)area;
    int lm[L], l;
    g->nl = n;
    g->h = h;
    for (l = 0; l < L; ++l) {
        lm[l] = l < n ? lane_mode(params[l], work[l]) : -1;
        if (l >= n) continue;
        g->p[l] = params[l];
        g->w[l] = work[l];
    }
    g->mode = common_mode(n, lm, g->servo);
    g->nv = 0;
    for (l = 0; l < n; ++l) {
        g->row[l] = -1;
        if (!g->mode || lm[l] != g->mode) continue;
        g->row[l] = g->nv;
        put_consts(&g->V, g->nv, params[l], work[l]);
        ++g->nv;
    }
}

void tt_batch_env_veh_step(void *area, const int *live, const long *i, const double *const *input, double *const *x,
                           tt_status *ps)
{
    env_veh *g = (env_veh *)area;
    const double h = g->h;
    int l, r, q;
    for (l = 0; l < g->nl; ++l) { /* each lane's start at its own step index: vehicle_step's */
        if (!live[l]) continue;
        veh_step_begin(g->p[l], g->w[l], i[l], h, input[l], x[l], &g->vb[l]);
        if (g->row[l] >= 0) put_begin(&g->V, g->row[l], &g->vb[l], x[l], g->w[l]->wind_now);
    }
    if (g->nv) rk4_lanes(&g->V, g->nv, g->mode, g->servo, h); /* a stopped lane's row: its last start, masked */
    for (l = 0; l < g->nl; ++l) {
        double *xl = x[l];
        if (!live[l]) continue;
        r = g->row[l];
        if (r < 0) {
            veh_rk4(g->p[l], g->w[l], &g->vb[l], h, xl, 0);
        } else if (g->V.far[r] != 0) { /* a stage angle beyond the polynomial's range: the one-world step */
            for (q = 0; q < NX; ++q) xl[q] = g->V.X[q][r];
            veh_rk4(g->p[l], g->w[l], &g->vb[l], h, xl, 0);
        } else {
            for (q = 0; q < NX; ++q) xl[q] = g->V.Y[q][r];
        }
        ps[l] = veh_step_end(g->p[l], g->w[l], &g->vb[l], xl);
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
    return TT_OK;
}

/* The worlds base .. base + m - 1 (m <= L) to their ends. */
static void run_chunk(const batch *b, chunk *c, long base, int m)
{
    long k;
    int l, i, q;

    c->nl = m;
    memset(&c->V, 0, sizeof c->V); /* rows of a lane that never runs hold finite values */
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
            for (k = 0; k < wd->n_windows; ++k) tt_batch_window_clear(&wd->window_results[k]);
            continue;
        }
        for (k = 0; k < wd->n_windows; ++k) tt_batch_window_clear(&wd->window_results[k]);
        for (q = 0; q < NX; ++q) c->x[l][q] = c->xp[l][q] = wd->x0[q];
        for (q = 0; q < NU; ++q) c->in[l][q] = c->nx[l][q] = 0.0;
        c->cursor[l] = 0;
        c->ise[l] = c->iae[l] = c->itae[l] = c->en[l] = c->chat[l] = 0;
        for (i = 0; i < 3; ++i) c->ise3[l][i] = c->pe[l][i] = c->pu[l][i] = 0;
        tt_vehicle_model.start(wd->vehicle, wd->sim->plant_dt, &c->w[l]);
        put_consts(&c->V, l, wd->vehicle, &c->w[l]);
    }
    for (l = 0; l < m; ++l) /* a lane that never runs computes on a running lane's constants, masked */
        if (c->live[l]) {
            for (q = 0; q < m; ++q)
                if (!c->live[q]) put_consts(&c->V, q, b->worlds[c->world[l]].vehicle, &c->w[l]);
            break;
        }
    chunk_mode(b, c);

    for (k = 0; k <= b->N; ++k) {
        const double t = (double)(k * b->S) * b->h;
        PROF(c, PROF_LAW, sample_pass(b, c, k, t));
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
        if (!wd->sim || !wd->vehicle || !wd->fcs || !wd->fcs_state || !wd->law || !wd->law->step
            || (wd->sensing && !wd->sensing->step))
            return TT_ERR_NULL;
        if (wd->n_windows < 0) return TT_ERR_PARAM;
        if (wd->n_windows > 0 && (!wd->windows || !wd->window_results)) return TT_ERR_NULL;
        if (!tt_batch_windows_ok(wd->n_windows, wd->windows)) return TT_ERR_PARAM;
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
    c = chunk_of(work);
#ifdef TT_BATCH_PROFILE
    for (w = 0; w < PROF_N; ++w) c->prof[w] = 0;
#endif
    for (w = 0; w < n_worlds; w += L) run_chunk(&b, c, w, n_worlds - w < L ? (int)(n_worlds - w) : L);
    return TT_OK;
}

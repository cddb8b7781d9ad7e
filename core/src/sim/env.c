/* env.c - the loop stepped by an outside agent, a batch of worlds per call (tt_env.h). */
#include "tiltri/sim/tt_env.h"
#include <stdint.h>

#include "sim_internal.h"
#include "batch_env_internal.h"

int tt_env_action_size(const tt_env_params *p)
{
    return p->action == TT_ENV_INPUT ? p->plant.model->nu : 3;
}

int tt_env_obs_size(const tt_env_params *p) { return TT_ENV_OBS_ATT + p->plant.model->nx - TT_PLANT_NX; }

static void observe(const tt_env_params *p, const tt_env_state *s, double *obs)
{
    const double t = (double)(s->k * p->sim->substeps) * p->sim->plant_dt;
    const int nx = p->plant.model->nx;
    tt_ref ref;
    int q;
    tt_command_eval(&p->sim->command, t, &ref);
    for (q = 0; q < 3; ++q) {
        obs[q] = s->x[q] - (double)ref.yd[q];
        obs[3 + q] = s->x[3 + q];
        obs[6 + q] = (double)ref.yd[q];
        obs[9 + q] = (double)ref.yd_dot[q];
        obs[12 + q] = (double)ref.yd_ddot[q];
    }
    for (q = TT_PLANT_NX; q < nx; ++q) obs[TT_ENV_OBS_ATT + q - TT_PLANT_NX] = s->x[q];
}

tt_status tt_env_reset(const tt_env_params *p, tt_env_state *s, const double *x0, double *obs)
{
    const tt_plant_model *pm;
    int q;
    if (!p || !s || !x0 || !obs || !p->sim || !p->plant.model || !p->plant.params || !p->plant.work
        || (p->act && !p->act->step))
        return TT_ERR_NULL;
    pm = p->plant.model;
    if ((p->action != TT_ENV_TORQUE && p->action != TT_ENV_INPUT) || (p->action == TT_ENV_INPUT && p->act)
        || (p->act && p->act->guide)) /* the agent is the attitude law; a flight stack's outer loops are not stepped */
        return TT_ERR_PARAM;
    if (tt_sim_check(p->sim, &p->plant, x0, p->act != 0 || p->action == TT_ENV_INPUT) != TT_OK) return TT_ERR_PARAM;
    pm->start(p->plant.params, p->sim->plant_dt, p->plant.work);
    for (q = 0; q < TT_SIM_NX_MAX; ++q) s->x[q] = q < pm->nx ? x0[q] : 0.0;
    for (q = 0; q < TT_SIM_NU_MAX; ++q) s->input[q] = s->next[q] = 0.0;
    s->k = 0;
    s->status = TT_OK;
    observe(p, s, obs);
    return TT_OK;
}

/* an action as the law's output: the torque (TT_ENV_TORQUE), else 0 (TT_ENV_INPUT: the action is
 * the plant input) */
static void action_out(const tt_env_params *pw, const double *a, tt_output *out)
{
    int q;
    for (q = 0; q < 3; ++q) {
        out->u[q] = pw->action == TT_ENV_INPUT ? 0 : (tt_real)a[q];
        out->e1[q] = out->e2[q] = out->v[q] = 0;
    }
    out->th1_hat = out->th2_hat = out->r = out->theta_norm = 0;
}

/* the world may be stepped: it runs and has not reached its end */
static int steps(const tt_env_params *pw, const tt_env_state *sw)
{
    return sw->status == TT_OK && sw->k < pw->sim->n_samples;
}

/* one sample of a world by the one-world code (tt_sim_sample), its status */
static tt_status step_world(const tt_env_params *pw, tt_env_state *sw, const double *a)
{
    tt_actuation_record arec;
    tt_sim_report rep;
    tt_output out;
    tt_status st;
    action_out(pw, a, &out);
    st = tt_sim_sample(pw->sim, &pw->plant, pw->act, sw->k, 0, &out, pw->action == TT_ENV_INPUT ? a : 0, sw->x,
                       sw->input, sw->next, &arec, 0, &rep);
    if (st == TT_OK)
        ++sw->k;
    else
        sw->status = st;
    return st;
}

tt_status tt_env_step(long n_worlds, const tt_env_params *p, tt_env_state *s, const double *action,
                      long action_stride, double *obs, long obs_stride, int *status)
{
    long w;
    if (!p || !s || !action || !obs || !status) return TT_ERR_NULL;
    if (n_worlds < 0 || action_stride < 0 || obs_stride < 0) return TT_ERR_PARAM;
    for (w = 0; w < n_worlds; ++w) {
        const tt_env_params *pw = p + w;
        tt_env_state *sw = s + w;
        status[w] = steps(pw, sw) ? step_world(pw, sw, action + w * action_stride) : TT_ERR_PARAM;
        observe(pw, sw, obs + w * obs_stride);
    }
    return TT_OK;
}

/* ---- the worlds' plants across the batch engines' lanes ------------------------------------ */

#define GROUP_MAX (TT_ENV_ATT_LANES > TT_ENV_VEH_LANES ? TT_ENV_ATT_LANES : TT_ENV_VEH_LANES)
#define ALIGN 64

/* the worlds gathered for one group of lanes, of one plant, sharing plant_dt and substeps */
typedef struct {
    long world[GROUP_MAX];
    int live[GROUP_MAX];
    long i[GROUP_MAX];
    const double *input[GROUP_MAX];
    double *x[GROUP_MAX];
    const tt_plant_params *pa[GROUP_MAX];   /* the torque-level plant's params and work */
    tt_attitude_work *wa[GROUP_MAX];
    const tt_vehicle_params *pv[GROUP_MAX]; /* the vehicle's */
    tt_vehicle_work *wv[GROUP_MAX];
    double xp[GROUP_MAX][TT_SIM_NX_MAX];
    tt_status ps[GROUP_MAX];
    int n, cap, veh, nx;
    double h;
    int S;
} group;

typedef struct {
    group g[2]; /* the torque-level plant's, the vehicle's */
} env_book;

static unsigned long round_up(unsigned long n) { return (n + ALIGN - 1) / ALIGN * ALIGN; }

unsigned long tt_env_work_size(void)
{
    return ALIGN + round_up(sizeof(env_book)) + round_up(tt_batch_env_att_size()) + round_up(tt_batch_env_veh_size());
}

typedef struct {
    const tt_env_params *p;
    tt_env_state *s;
    const double *action;
    long action_stride;
    double *obs;
    long obs_stride;
    int *status;
} env_call;

/* one sample of the group's worlds: per world the sample up to its plant steps, then per
 * substep the plants across the lanes (each world at its own step index) with the loop's stops
 * per world, the computation delay's hold, the next sample, the observation */
static void run_group(const env_call *e, group *g, void *lanes)
{
    tt_sim_report rep;
    int l, m = 0, j;
    for (l = 0; l < g->n; ++l) { /* the sample part; the worlds that go on, packed */
        const long w = g->world[l];
        const tt_env_params *pw = e->p + w;
        tt_env_state *sw = e->s + w;
        const double *a = e->action + w * e->action_stride;
        tt_actuation_record arec;
        tt_output out;
        tt_status st;
        action_out(pw, a, &out);
        st = tt_sim_sample_input(pw->sim, &pw->plant, pw->act, sw->k, &out, pw->action == TT_ENV_INPUT ? a : 0, sw->x,
                                 sw->input, sw->next, &arec, 0, &rep);
        if (st != TT_OK) {
            sw->status = st;
            e->status[w] = st;
            observe(pw, sw, e->obs + w * e->obs_stride);
            continue;
        }
        g->world[m] = w;
        g->live[m] = 1;
        g->input[m] = sw->input;
        g->x[m] = sw->x;
        if (g->veh) {
            g->pv[m] = (const tt_vehicle_params *)pw->plant.params;
            g->wv[m] = (tt_vehicle_work *)pw->plant.work;
        } else {
            g->pa[m] = (const tt_plant_params *)pw->plant.params;
            g->wa[m] = (tt_attitude_work *)pw->plant.work;
        }
        ++m;
    }
    g->n = m;
    if (m == 0) return;
    if (g->veh)
        tt_batch_env_veh_load(lanes, m, g->pv, g->wv, g->h);
    else
        tt_batch_env_att_load(lanes, m, g->pa, g->wa, g->h);
    for (j = 0; j < g->S; ++j) {
        int any = 0;
        for (l = 0; l < m; ++l) {
            const tt_env_state *sw = e->s + g->world[l];
            int q;
            if (!g->live[l]) continue;
            g->i[l] = sw->k * g->S + j; /* the world's own clock */
            for (q = 0; q < g->nx; ++q) g->xp[l][q] = sw->x[q];
            any = 1;
        }
        if (!any) break;
        if (g->veh)
            tt_batch_env_veh_step(lanes, g->live, g->i, g->input, g->x, g->ps);
        else
            tt_batch_env_att_step(lanes, g->live, g->i, g->input, g->x, g->ps);
        for (l = 0; l < m; ++l) {
            const long w = g->world[l];
            const tt_env_params *pw = e->p + w;
            tt_env_state *sw = e->s + w;
            tt_status st;
            if (!g->live[l]) continue;
            st = tt_sim_step_check(pw->sim, pw->plant.model->nx, sw->k, g->i[l], g->ps[l], sw->x, g->xp[l], &rep);
            if (st != TT_OK) {
                sw->status = st;
                g->live[l] = 0;
            }
        }
    }
    for (l = 0; l < m; ++l) {
        const long w = g->world[l];
        const tt_env_params *pw = e->p + w;
        tt_env_state *sw = e->s + w;
        if (g->live[l]) {
            tt_sim_sample_hold(pw->sim, pw->plant.model->nu, sw->input, sw->next);
            ++sw->k;
        }
        e->status[w] = sw->status;
        observe(pw, sw, e->obs + w * e->obs_stride);
    }
}

tt_status tt_env_step_lanes(long n_worlds, const tt_env_params *p, tt_env_state *s, const double *action,
                            long action_stride, double *obs, long obs_stride, int *status, void *work,
                            unsigned long work_size)
{
    env_call e;
    env_book *book;
    char *base;
    void *lanes[2];
    long w;
    int c;
    if (!p || !s || !action || !obs || !status || !work) return TT_ERR_NULL;
    if (n_worlds < 0 || action_stride < 0 || obs_stride < 0 || work_size < tt_env_work_size()) return TT_ERR_PARAM;
    base = (char *)(void *)(((uintptr_t)work + ALIGN - 1) & ~(uintptr_t)(ALIGN - 1));
    book = (env_book *)(void *)base;
    lanes[0] = base + round_up(sizeof(env_book));
    lanes[1] = (char *)lanes[0] + round_up(tt_batch_env_att_size());
    e.p = p;
    e.s = s;
    e.action = action;
    e.action_stride = action_stride;
    e.obs = obs;
    e.obs_stride = obs_stride;
    e.status = status;
    for (c = 0; c < 2; ++c) {
        book->g[c].n = 0;
        book->g[c].veh = c;
        book->g[c].cap = c ? TT_ENV_VEH_LANES : TT_ENV_ATT_LANES;
        book->g[c].nx = c ? tt_vehicle_model.nx : tt_attitude_model.nx;
    }
    for (w = 0; w < n_worlds; ++w) {
        const tt_env_params *pw = p + w;
        tt_env_state *sw = s + w;
        const tt_plant_model *pm = pw->plant.model;
        group *g;
        if (!steps(pw, sw)) { /* stopped or at its end: not stepped until it is reset */
            status[w] = TT_ERR_PARAM;
            observe(pw, sw, obs + w * obs_stride);
            continue;
        }
        g = pm == &tt_attitude_model ? &book->g[0] : pm == &tt_vehicle_model ? &book->g[1] : 0;
        if (g && g->n > 0 && !(g->h == pw->sim->plant_dt && g->S == pw->sim->substeps))
            g = 0; /* not the group's plant step: the one-world code */
        if (!g) {
            status[w] = step_world(pw, sw, action + w * action_stride);
            observe(pw, sw, obs + w * obs_stride);
            continue;
        }
        if (g->n == 0) {
            g->h = pw->sim->plant_dt;
            g->S = pw->sim->substeps;
        }
        g->world[g->n++] = w;
        if (g->n == g->cap) {
            run_group(&e, g, lanes[g->veh]);
            g->n = 0;
        }
    }
    for (c = 0; c < 2; ++c)
        if (book->g[c].n > 0) run_group(&e, &book->g[c], lanes[c]);
    return TT_OK;
}

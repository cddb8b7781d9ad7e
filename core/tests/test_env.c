/* test_env.c - the loop stepped from outside: a world driven by the torques a law commanded in
 * tt_sim_run follows that run exactly; worlds in one batch are independent; bad steps report;
 * tt_env_step_lanes (the plants across the batch engines' lanes) is tt_env_step bit for bit. */
#include <stdint.h>
#include <stdlib.h>

#include "tt_test.h"
#include "vehicle_params.h"

#define N 2001 /* 2 s at 1 kHz */

static double Zlog[N * 3], Olog[N * 3], ulog[N * 3];

static void test_replay_is_the_run(void)
{
    tt_sim_params sp;
    tt_plant_params pp;
    tt_smc_params p;
    tt_smc_state s;
    tt_controller c;
    tt_attitude_work work, wenv[2];
    tt_sim_plant plant;
    tt_log log;
    tt_sim_report rep;
    tt_env_params ep[2];
    tt_env_state es[2];
    double x0[TT_PLANT_NX] = {-2 * DEG, 2 * DEG, 0, 0, 0, 0, 0}, obs[2][TT_ENV_OBS_ATT], act[2][3];
    int status[2], w, q, exact = 1;
    long k;
    paper_sim(&sp, 2.0);
    paper_plant(&pp);
    paper_smc(&p);
    CHECK(tt_smc_init(&p, &s) == TT_OK);
    tt_controller_smc(&c, &p, &s);
    memset(&log, 0, sizeof log);
    log.Z = Zlog;
    log.Omega = Olog;
    log.u = ulog;
    plant.model = &tt_attitude_model;
    plant.params = &pp;
    plant.work = &work;
    CHECK(tt_sim_run(&sp, &plant, x0, 0, &c, 0, &log, &rep) == TT_OK && rep.rows == N);
    for (w = 0; w < 2; ++w) {
        ep[w].sim = &sp;
        ep[w].plant.model = &tt_attitude_model;
        ep[w].plant.params = &pp;
        ep[w].plant.work = &wenv[w];
        ep[w].act = 0;
        ep[w].action = TT_ENV_TORQUE;
        CHECK(tt_env_obs_size(&ep[w]) == TT_ENV_OBS_ATT && tt_env_action_size(&ep[w]) == 3);
        CHECK(tt_env_reset(&ep[w], &es[w], x0, obs[w]) == TT_OK);
    }
    CHECK_CLOSE(obs[0][0], -2 * DEG - 3 * DEG, 1e-8); /* e = Z - y_d at t = 0 (y_d in tt_real) */
    CHECK_CLOSE(obs[0][6], 3 * DEG, 1e-8);
    for (k = 0; k < N - 1; ++k) {
        for (q = 0; q < 3; ++q) {
            act[0][q] = ulog[3 * k + q];
            act[1][q] = ulog[3 * k + q]; /* world 1, its own work area, the same flight */
        }
        CHECK(tt_env_step(2, ep, es, &act[0][0], 3, &obs[0][0], TT_ENV_OBS_ATT, status) == TT_OK);
        CHECK(status[0] == TT_OK && status[1] == TT_OK && es[0].k == k + 1);
        for (q = 0; q < 3; ++q)
            if (es[0].x[q] != Zlog[3 * (k + 1) + q] || es[0].x[3 + q] != Olog[3 * (k + 1) + q]
                || obs[0][3 + q] != Olog[3 * (k + 1) + q])
                exact = 0;
    }
    CHECK(exact);
    CHECK(memcmp(es[1].x, es[0].x, sizeof es[0].x) == 0 && memcmp(obs[1], obs[0], sizeof obs[0]) == 0);
    /* at its end a world is not stepped until it is reset */
    CHECK(tt_env_step(1, ep, es, &act[0][0], 3, &obs[0][0], TT_ENV_OBS_ATT, status) == TT_OK);
    CHECK(status[0] == TT_ERR_PARAM && es[0].k == N - 1);
    CHECK(tt_env_reset(&ep[0], &es[0], x0, obs[0]) == TT_OK && es[0].k == 0);
    /* a non-finite action stops the world, which keeps its state */
    act[0][1] = NAN;
    CHECK(tt_env_step(1, ep, es, &act[0][0], 3, &obs[0][0], TT_ENV_OBS_ATT, status) == TT_OK);
    CHECK(status[0] == TT_ERR_OUTPUT_NONFINITE && es[0].status == TT_ERR_OUTPUT_NONFINITE && es[0].x[0] == x0[0]);
    /* arguments */
    CHECK(tt_env_step(1, ep, es, 0, 3, &obs[0][0], TT_ENV_OBS_ATT, status) == TT_ERR_NULL);
    CHECK(tt_env_step(-1, ep, es, &act[0][0], 3, &obs[0][0], TT_ENV_OBS_ATT, status) == TT_ERR_PARAM);
    ep[0].action = TT_ENV_INPUT + 1;
    CHECK(tt_env_reset(&ep[0], &es[0], x0, obs[0]) == TT_ERR_PARAM);
}

static void test_huge_torque_diverges(void)
{
    tt_sim_params sp;
    tt_plant_params pp;
    tt_attitude_work work;
    tt_env_params ep;
    tt_env_state es;
    double x0[TT_PLANT_NX] = {0}, obs[TT_ENV_OBS_ATT], act[3] = {1e30, 1e30, 1e30};
    int status = TT_OK;
    long k;
    paper_sim(&sp, 2.0);
    paper_plant(&pp);
    ep.sim = &sp;
    ep.plant.model = &tt_attitude_model;
    ep.plant.params = &pp;
    ep.plant.work = &work;
    ep.act = 0;
    ep.action = TT_ENV_TORQUE;
    CHECK(tt_env_reset(&ep, &es, x0, obs) == TT_OK);
    for (k = 0; k < 100 && status == TT_OK; ++k) tt_env_step(1, &ep, &es, act, 3, obs, TT_ENV_OBS_ATT, &status);
    CHECK(status == TT_ERR_PLANT_NONFINITE);
    for (k = 0; k < TT_PLANT_NX; ++k) CHECK(isfinite(es.x[k]));
}

/* ---- tt_env_step_lanes against tt_env_step ------------------------------------------------- */

#define NW 110   /* worlds at most (more than one group of either plant's lanes) */
#define NS 300   /* samples of each comparison */
#define NWORK 4096 /* doubles of a plant work area (tt_vehicle_work fits) */

enum { PLANT_TORQUE, PLANT_VEHICLE, PLANT_MIXED };

/* one world's settings, shared by its two twins (0: tt_env_step, 1: tt_env_step_lanes) */
static tt_sim_params e_sim[NW];
static tt_plant_params e_plant[NW];
static tt_vehicle_params e_veh[NW];
static tt_vehicle_fcs_params e_fcs[NW];
static double e_x0[NW][TT_SIM_NX_MAX];
static int e_kind[NW]; /* PLANT_TORQUE or PLANT_VEHICLE */
static double e_scale[NW];
/* each twin's own */
static tt_vehicle_fcs_state e_fcs_state[2][NW];
static tt_actuation e_act[2][NW];
static double e_work[2][NW][NWORK];
static tt_env_params e_p[2][NW];
static tt_env_state e_s[2][NW];
static double e_obs[2][NW][64];
static int e_status[2][NW];
static double e_action[NW][8];
static unsigned char lanes_work[1 << 20];

static uint64_t rng_state = 88172645463325252ull;
static double urand(void) /* uniform in [-1, 1) (xorshift64) */
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) * 0x1p-52 - 1.0;
}

/* world w's settings: the plant (torque-level: faults and exogenous phases moved by w; vehicle:
 * vehicle_real with every world term or some off, rotor and servo faults), the action kind, a
 * computation delay, an envelope, an initial state with a roll or yaw rate fast enough that RK4
 * stages shift beyond the polynomial's range, a world with another plant step */
static void e_make(int w, int kind)
{
    tt_sim_params *sp = &e_sim[w];
    const double f = (double)w;
    int i;
    e_kind[w] = kind;
    paper_sim(sp, 0.15 + 0.05 * fmod(f, 5.0)); /* 150..350 samples an episode: some reach their end */
    sp->substeps = 2;
    sp->plant_dt = 5e-4;
    sp->n_samples = (long)(0.15 / 1e-3 + 0.5) + 50 * (w % 5);
    sp->command.t_step[0] = 0.1;
    if (w % 3 == 1) sp->compute_delay = 1;
    if (w % 5 == 2) sp->theta_max = 4 * DEG; /* the pitch command of 3 deg and the random torques leave it */
    if (w % 23 == 22) { /* another plant step than its group's: the one-world code */
        sp->substeps = 1;
        sp->plant_dt = 1e-3;
    }
    for (i = 0; i < TT_SIM_NX_MAX; ++i) e_x0[w][i] = 0;
    e_x0[w][0] = (-2.0 + 0.3 * fmod(f, 7.0)) * DEG;
    e_x0[w][1] = (2.0 - 0.2 * fmod(f, 5.0)) * DEG;
    if (kind == PLANT_TORQUE) {
        tt_plant_params *p = &e_plant[w];
        paper_plant(p);
        p->dist_phase[0] = 0.7 * f;
        p->J[1] = 0.2 * (0.9 + 0.02 * fmod(f, 10.0));
        if (w % 4 != 0) { /* actuator faults at the world's own times */
            p->n_faults = 2;
            p->fault_t[0] = 0.02 + 0.003 * fmod(f, 11.0);
            p->fault_t[1] = 0.09;
            for (i = 0; i < 3; ++i) {
                p->fault_K_u[0][i] = 0.6 + 0.1 * i;
                p->fault_K_u[1][i] = 0.5;
                p->fault_tau_f[0][i] = 0.05 * i;
                p->fault_tau_f[1][i] = -0.1;
            }
        }
        if (w % 13 == 7) e_x0[w][3] = 20.0; /* 20 rad/s of roll rate: a stage shift of h 20 = 0.01 rad, beyond 2^-7 */
        e_scale[w] = w % 11 == 5 ? 40.0 : 1.0; /* a world whose torques tip it over */
    } else {
        tt_vehicle_params *v = &e_veh[w];
        const double w0 = sqrt(2.5 * 9.80665 / (3 * 2.0e-5));
        vehicle_real(v, w % 6 != 5, 1 + (uint64_t)w); /* every world term, or none: another RK4 mode */
        if (w % 6 == 4) v->battery = 0;
        v->att.dist_phase[0] = 0.7 * f;
        v->soc0 = 1.0 - 0.01 * fmod(f, 30.0);
        if (w % 12 == 11) { /* a gust */
            v->wind.n_gusts = 1;
            v->wind.gust_start[0] = 0.05;
            v->wind.gust_duration[0] = 0.1;
            v->wind.gust_peak[0][0] = 4.0;
        }
        vehicle_faults(v, w, 0.03, 0.05, 0.04, 0.1); /* none, a rotor, a servo, both kinds */
        for (i = 0; i < 3; ++i) e_x0[w][13 + i] = w0;
        e_x0[w][19] = v->soc0;
        if (w % 13 == 7) e_x0[w][5] = 20.0; /* 20 rad/s of yaw rate: stage shifts beyond 2^-7 rad */
        if (w % 9 == 2) { /* falls onto the ground at 5 m/s: crashed */
            v->ground = 1;
            v->ground_height = 0.02;
            e_x0[w][12] = 5.0;
        }
        vehicle_fcs(&e_fcs[w], v);
        e_scale[w] = w % 11 == 5 ? 3.0 : 0.3;
    }
}

/* twin t's world w from its start (its own work area, actuation state) */
static void e_reset(int t, int w)
{
    tt_env_params *p = &e_p[t][w];
    p->sim = &e_sim[w];
    p->act = 0;
    if (e_kind[w] == PLANT_TORQUE) {
        p->plant.model = &tt_attitude_model;
        p->plant.params = &e_plant[w];
        p->action = w % 4 == 3 ? TT_ENV_INPUT : TT_ENV_TORQUE;
    } else {
        p->plant.model = &tt_vehicle_model;
        p->plant.params = &e_veh[w];
        p->action = w % 2 ? TT_ENV_INPUT : TT_ENV_TORQUE;
        if (p->action == TT_ENV_TORQUE) {
            memset(&e_fcs_state[t][w], 0, sizeof e_fcs_state[t][w]);
            CHECK(tt_vehicle_fcs_init(&e_fcs[w], &e_fcs_state[t][w], 0) == TT_OK);
            tt_actuation_vehicle(&e_act[t][w], &e_fcs[w], &e_fcs_state[t][w]);
            p->act = &e_act[t][w];
        }
    }
    p->plant.work = e_work[t][w];
    CHECK(tt_env_reset(p, &e_s[t][w], e_x0[w], e_obs[t][w]) == TT_OK);
}

/* the actions of sample k: random within each world's scale, a NaN now and then */
static void e_actions(int n, int k)
{
    int w, q;
    for (w = 0; w < n; ++w) {
        const tt_env_params *p = &e_p[0][w];
        const int na = tt_env_action_size(p);
        for (q = 0; q < na; ++q) {
            double a = e_scale[w] * urand();
            if (p->action == TT_ENV_INPUT && e_kind[w] == PLANT_VEHICLE)
                a = q < 3 ? 639.0 + 60.0 * a : 0.3 * urand(); /* rotor speeds about hover, tilts */
            e_action[w][q] = a;
        }
        if ((k * 7 + w * 3) % 251 == 5) e_action[w][1] = NAN; /* the world stops, the others run on */
    }
}

/* the two twins hold the same world, bit for bit: state (k, status, x, input, next), the last
 * observation and status, the plant's work, the actuation state */
static int e_same(int n)
{
    int w, ok = 1;
    for (w = 0; w < n; ++w) {
        const tt_env_state *a = &e_s[0][w], *b = &e_s[1][w];
        const int no = tt_env_obs_size(&e_p[0][w]);
        const size_t ws = e_p[0][w].plant.model->work_size;
        int same = a->k == b->k && a->status == b->status && memcmp(a->x, b->x, sizeof a->x) == 0
                   && memcmp(a->input, b->input, sizeof a->input) == 0 && memcmp(a->next, b->next, sizeof a->next) == 0
                   && memcmp(e_obs[0][w], e_obs[1][w], (size_t)no * sizeof(double)) == 0
                   && e_status[0][w] == e_status[1][w] && memcmp(e_work[0][w], e_work[1][w], ws) == 0;
        if (e_p[0][w].act) { /* the actuation's state: the allocator's last output (not its padding) */
            const tt_alloc_output *la = &e_fcs_state[0][w].alloc.last, *lb = &e_fcs_state[1][w].alloc.last;
            same &= memcmp(la->w_cmd, lb->w_cmd, sizeof la->w_cmd) == 0
                    && memcmp(la->tilt_cmd, lb->tilt_cmd, sizeof la->tilt_cmd) == 0
                    && memcmp(la->wrench, lb->wrench, sizeof la->wrench) == 0 && la->saturated == lb->saturated
                    && e_fcs_state[0][w].started == e_fcs_state[1][w].started;
        }
        if (!same && ok) {
            size_t i, first = ws;
            for (i = 0; i < ws && first == ws; ++i)
                if (((const unsigned char *)e_work[0][w])[i] != ((const unsigned char *)e_work[1][w])[i]) first = i;
            fprintf(stderr,
                    "  world %d differs: k %ld/%ld status %d/%d x %d input %d next %d obs %d work %d (byte %zu of %zu)\n",
                    w, a->k, b->k, a->status, b->status, memcmp(a->x, b->x, sizeof a->x) != 0,
                    memcmp(a->input, b->input, sizeof a->input) != 0, memcmp(a->next, b->next, sizeof a->next) != 0,
                    memcmp(e_obs[0][w], e_obs[1][w], (size_t)no * sizeof(double)) != 0, first < ws, first, ws);
        }
        ok &= same;
    }
    return ok;
}

/* n worlds of kind stepped NS samples both ways, each world reset at its own samples (its own
 * clock), a stopped world left unstepped a while before its reset */
static void test_lanes_match(int kind, int n)
{
    static const char *const names[3] = {"torque-level", "vehicle", "mixed"};
    long stops[8] = {0}, ends = 0, skipped = 0, stepped = 0, moved = 0;
    int w, k, t, ok = 1;
    memset(e_work, 0, sizeof e_work);
    memset(e_fcs_state, 0, sizeof e_fcs_state);
    for (w = 0; w < n; ++w) {
        e_make(w, kind == PLANT_MIXED ? (w % 3 == 2 ? PLANT_VEHICLE : PLANT_TORQUE) : kind);
        for (t = 0; t < 2; ++t) e_reset(t, w);
    }
    ok &= e_same(n);
    for (k = 0; k < NS; ++k) {
        for (w = 0; w < n; ++w) { /* resets: at the world's own first sample, and a stopped one later */
            const int stopped = e_s[0][w].status != TT_OK || e_s[0][w].k >= e_sim[w].n_samples;
            if (k == 1 + (w * 13) % 40 || (stopped && (k + w) % 4 == 0))
                for (t = 0; t < 2; ++t) e_reset(t, w);
        }
        e_actions(n, k);
        CHECK(tt_env_step(n, e_p[0], e_s[0], &e_action[0][0], 8, &e_obs[0][0][0], 64, e_status[0]) == TT_OK);
        CHECK(tt_env_step_lanes(n, e_p[1], e_s[1], &e_action[0][0], 8, &e_obs[1][0][0], 64, e_status[1], lanes_work,
                                sizeof lanes_work)
              == TT_OK);
        for (w = 0; w < n; ++w) {
            const int st = e_status[0][w];
            if (st == TT_OK) {
                ++stepped;
                if (e_s[0][w].k >= e_sim[w].n_samples) ++ends;
            } else if (e_s[0][w].status == TT_OK) {
                ++skipped; /* at its end */
            } else if (st == TT_ERR_PARAM) {
                ++skipped;
            } else {
                ++stops[st == TT_ERR_OUTPUT_NONFINITE ? 0 : st == TT_ERR_PLANT_NONFINITE ? 1 : st == TT_ERR_ENVELOPE ? 2
                        : st == TT_STOP_CRASHED ? 3 : st == TT_STOP_LANDED ? 4 : 5];
            }
        }
        if (!e_same(n)) {
            fprintf(stderr, "  %s, %d worlds: differs at sample %d\n", names[kind], n, k);
            ok = 0;
            break;
        }
    }
    for (w = 0; w < n; ++w) moved += e_s[0][w].x[0] != e_x0[w][0];
    printf("  %s, %d worlds, %d samples: %ld world-samples stepped, %ld episode ends, %ld not stepped; stops: "
           "%ld NaN action, %ld non-finite plant, %ld envelope, %ld crashed, %ld other; identical: %s\n",
           names[kind], n, NS, stepped, ends, skipped, stops[0], stops[1], stops[2], stops[3], stops[4] + stops[5],
           ok ? "yes" : "NO");
    CHECK(ok);
    CHECK(moved > 0 && stepped > (long)n * NS / 2); /* the worlds ran */
    if (n >= 64) { /* every path was taken */
        CHECK(stops[0] > 0 && stops[2] > 0 && ends > 0 && skipped > 0);
        if (kind != PLANT_TORQUE) CHECK(stops[3] > 0);
        if (kind != PLANT_VEHICLE) CHECK(stops[1] > 0);
    }
}

static void test_lanes_arguments(void)
{
    tt_env_params ep;
    tt_env_state es;
    double obs[TT_ENV_OBS_ATT], act[3] = {0.1, 0.0, -0.1}, obs2[TT_ENV_OBS_ATT];
    const unsigned long need = tt_env_work_size();
    int status = -1, status2 = -1;
    tt_env_state es2;
    e_make(0, PLANT_TORQUE);
    e_reset(0, 0);
    ep = e_p[0][0];
    es = e_s[0][0];
    CHECK(need > 0 && need <= sizeof lanes_work);
    CHECK(tt_env_step_lanes(1, &ep, &es, act, 3, obs, TT_ENV_OBS_ATT, &status, 0, need) == TT_ERR_NULL);
    CHECK(tt_env_step_lanes(1, &ep, &es, act, 3, obs, TT_ENV_OBS_ATT, &status, lanes_work, need - 1) == TT_ERR_PARAM);
    CHECK(tt_env_step_lanes(-1, &ep, &es, act, 3, obs, TT_ENV_OBS_ATT, &status, lanes_work, need) == TT_ERR_PARAM);
    CHECK(tt_env_step_lanes(1, &ep, &es, 0, 3, obs, TT_ENV_OBS_ATT, &status, lanes_work, need) == TT_ERR_NULL);
    CHECK(status == -1 && es.k == 0); /* nothing stepped */
    CHECK(tt_env_step_lanes(0, &ep, &es, act, 3, obs, TT_ENV_OBS_ATT, &status, lanes_work, need) == TT_OK);
    /* an unaligned work area of exactly the size */
    es2 = es;
    memcpy(e_work[1][0], e_work[0][0], sizeof e_work[0][0]);
    CHECK(tt_env_step_lanes(1, &ep, &es, act, 3, obs, TT_ENV_OBS_ATT, &status, lanes_work + 8, need) == TT_OK);
    ep.plant.work = e_work[1][0];
    CHECK(tt_env_step(1, &ep, &es2, act, 3, obs2, TT_ENV_OBS_ATT, &status2) == TT_OK);
    CHECK(status == TT_OK && status2 == TT_OK && es.k == 1 && memcmp(es.x, es2.x, sizeof es.x) == 0
          && memcmp(obs, obs2, sizeof obs) == 0);
}

int main(void)
{
    test_replay_is_the_run();
    test_huge_torque_diverges();
    test_lanes_arguments();
    test_lanes_match(PLANT_TORQUE, 1);
    test_lanes_match(PLANT_TORQUE, 7);
    test_lanes_match(PLANT_TORQUE, 107);
    test_lanes_match(PLANT_VEHICLE, 1);
    test_lanes_match(PLANT_VEHICLE, 7);
    test_lanes_match(PLANT_VEHICLE, 70);
    test_lanes_match(PLANT_MIXED, 110);
    TEST_MAIN_END();
}

/* test_env.c - the loop stepped from outside: a world driven by the torques a law commanded in
 * tt_sim_run follows that run exactly; worlds in one batch are independent; bad steps report. */
#include "tt_test.h"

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

int main(void)
{
    test_replay_is_the_run();
    test_huge_torque_diverges();
    TEST_MAIN_END();
}

/* sim.c - the digital closed loop (the one simulation loop of the project). */
#include "tiltri/tt_sim.h"

static tt_status rastc_adapter(const void *p, void *s, const tt_meas *m, const tt_ref *ref, tt_real dt,
                               tt_output *out)
{
    return tt_rastc_step((const tt_rastc_params *)p, (tt_rastc_state *)s, m, ref, dt, out);
}

static tt_status smc_adapter(const void *p, void *s, const tt_meas *m, const tt_ref *ref, tt_real dt,
                             tt_output *out)
{
    return tt_smc_step((const tt_smc_params *)p, (tt_smc_state *)s, m, ref, dt, out);
}

void tt_controller_rastc(tt_controller *c, const tt_rastc_params *p, tt_rastc_state *s)
{
    c->step = rastc_adapter;
    c->params = p;
    c->state = s;
    c->weights = &s->Theta_hat[0][0];
    c->n_weights = 3 * p->n_nodes;
}

void tt_controller_smc(tt_controller *c, const tt_smc_params *p, tt_smc_state *s)
{
    c->step = smc_adapter;
    c->params = p;
    c->state = s;
    c->weights = 0;
    c->n_weights = 0;
}

static void put3(double *dst, long at, const tt_real src[3])
{
    if (dst) {
        dst[at] = (double)src[0];
        dst[at + 1] = (double)src[1];
        dst[at + 2] = (double)src[2];
    }
}

static void put3d(double *dst, long at, const double src[3])
{
    if (dst) {
        dst[at] = src[0];
        dst[at + 1] = src[1];
        dst[at + 2] = src[2];
    }
}

static void put1(double *dst, long at, double v)
{
    if (dst) dst[at] = v;
}

static void stop(tt_sim_report *rep, int status, long rows, double t, const double x[TT_PLANT_NX])
{
    int i;
    rep->status = status;
    rep->rows = rows;
    rep->t_stop = t;
    rep->nonfinite = 0;
    for (i = 0; i < TT_PLANT_NX; ++i) rep->x_stop[i] = x[i];
}

tt_status tt_sim_run(const tt_sim_params *sp, const tt_plant_params *pp, const double x0[TT_PLANT_NX],
                     const tt_controller *c, const tt_log *log, tt_sim_report *rep)
{
    double x[TT_PLANT_NX], ctrl_dt;
    tt_plant_exo exo, exo_mid, exo_end;
    tt_plant_exo_seq seq;
    tt_meas meas;
    tt_ref ref;
    tt_output out;
    long k, i;
    int j, q;

    if (!sp || !pp || !x0 || !c || !c->step || !log || !rep) return TT_ERR_NULL;
    for (q = 0; q < TT_PLANT_NX; ++q) x[q] = x0[q];
    stop(rep, TT_ERR_PARAM, 0, 0.0, x);
    if (!(sp->plant_dt > 0) || !isfinite(sp->plant_dt) || sp->substeps < 1 || sp->n_samples < 0
        || c->n_weights < 0 || (c->n_weights > 0 && !c->weights))
        return TT_ERR_PARAM;
    if (tt_plant_params_check(pp) != TT_OK || tt_command_check(&sp->command) != TT_OK) return TT_ERR_PARAM;
    for (q = 0; q < TT_PLANT_NX; ++q)
        if (!isfinite(x[q])) return TT_ERR_PARAM;

    ctrl_dt = sp->substeps * sp->plant_dt;
    tt_plant_exo_seq_init(pp, 0.5 * sp->plant_dt, &seq, &exo); /* the RK4 stage times */
    for (k = 0; k <= sp->n_samples; ++k) {
        const long i0 = k * sp->substeps;
        const double t = (double)i0 * sp->plant_dt;
        tt_status st;

        for (q = 0; q < 3; ++q) {
            meas.Z[q] = (tt_real)x[q];
            meas.Omega[q] = (tt_real)x[3 + q];
        }
        tt_command_eval(&sp->command, t, &ref);
        /* the row logs the controller state before this sample's update */
        if (log->weights)
            for (j = 0; j < c->n_weights; ++j)
                log->weights[k * (log->stride ? log->stride : c->n_weights) + j] = (double)c->weights[j];
        st = c->step(c->params, c->state, &meas, &ref, (tt_real)ctrl_dt, &out);
        /* the loop, not each law, guarantees that no non-finite torque reaches the plant:
         * a controller from outside the core may return TT_OK with NaN in u */
        if (st == TT_OK && !tt_all_finite(out.u, 3)) st = TT_ERR_OUTPUT_NONFINITE;
        if (st != TT_OK) {
            stop(rep, st, k, t, x);
            return st;
        }

        {
            const long r1 = k * (log->stride ? log->stride : 1), r3 = k * (log->stride ? log->stride : 3);
            put1(log->t, r1, t);
            put3d(log->Z, r3, x);
            put3d(log->Omega, r3, x + 3);
            put1(log->zeta, r1, x[6]);
            put3(log->y_d, r3, ref.yd);
            put3(log->u, r3, out.u);
            put3(log->e1, r3, out.e1);
            put3(log->e2, r3, out.e2);
            put3(log->v, r3, out.v);
            put1(log->th1_hat, r1, out.th1_hat);
            put1(log->th2_hat, r1, out.th2_hat);
            put1(log->r, r1, out.r);
            put1(log->theta_norm, r1, out.theta_norm);
        }

        if (k == sp->n_samples) break;
        {
            const double u[3] = {(double)out.u[0], (double)out.u[1], (double)out.u[2]};
            for (i = i0; i < i0 + sp->substeps; ++i) {
                double x_prev[TT_PLANT_NX];
                for (q = 0; q < TT_PLANT_NX; ++q) x_prev[q] = x[q];
                tt_plant_exo_seq_next(pp, &seq, &exo_mid);
                tt_plant_exo_seq_next(pp, &seq, &exo_end);
                if (tt_plant_rk4_step_exo(pp, (double)i * sp->plant_dt, sp->plant_dt, u, &exo, &exo_mid, &exo_end, x)
                    != TT_OK) {
                    stop(rep, TT_ERR_PLANT_NONFINITE, k + 1, (double)i * sp->plant_dt, x_prev);
                    for (q = 0; q < TT_PLANT_NX; ++q)
                        if (!isfinite(x[q])) rep->nonfinite |= 1 << q;
                    return TT_ERR_PLANT_NONFINITE;
                }
                exo = exo_end;
            }
        }
    }
    stop(rep, TT_OK, sp->n_samples + 1, (double)(sp->n_samples * sp->substeps) * sp->plant_dt, x);
    return TT_OK;
}

/* sim.c - the digital closed loop (the one simulation loop of the project). */
#include "tiltri/sim/tt_sim.h"
#include "sim_internal.h"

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

static void put4d(double *dst, long at, const double src[4])
{
    if (dst) {
        dst[at] = src[0];
        dst[at + 1] = src[1];
        dst[at + 2] = src[2];
        dst[at + 3] = src[3];
    }
}

static void putn(double *dst, long at, const double *src, int n)
{
    int i;
    if (dst)
        for (i = 0; i < n; ++i) dst[at + i] = src[i];
}

void tt_actuation_record_idle(tt_actuation_record *rec)
{
    int i;
    for (i = 0; i < 4; ++i) rec->wrench_cmd[i] = rec->alloc_error[i] = 0.0;
    for (i = 0; i < 3; ++i) {
        rec->position_sp[i] = 0.0;
        rec->eta_hat[i] = 1.0;
        rec->nav_position[i] = rec->nav_velocity[i] = rec->nav_attitude[i] = 0.0;
    }
    rec->saturated = rec->fault_flags = rec->lost = rec->nav_status = 0;
    rec->hover_thrust = rec->nav_gnss_ratio = 0.0;
    for (i = 0; i < 9; ++i) rec->nav_std[i] = 0.0;
    for (i = 0; i < 8; ++i) rec->nav_innov[i] = rec->nav_ratio[i] = 0.0;
    for (i = 0; i < 4; ++i) rec->nav_bias[i] = rec->nav_bias_std[i] = 0.0;
}

static void stop(tt_sim_report *rep, int status, long rows, double t, const double *x, int nx)
{
    int i;
    rep->status = status;
    rep->rows = rows;
    rep->t_stop = t;
    rep->nonfinite = 0;
    for (i = 0; i < TT_SIM_NX_MAX; ++i) rep->x_stop[i] = i < nx ? x[i] : 0.0;
}

static void log_row(const tt_log *log, long k, double t, const double *x, const tt_ref *ref, const tt_output *out,
                    const tt_plant_record *pr, const tt_actuation_record *ar, const tt_sensing_record *sr)
{
    const long r1 = k * (log->stride ? log->stride : 1), r3 = k * (log->stride ? log->stride : 3),
               r4 = k * (log->stride ? log->stride : 4), r9 = k * (log->stride ? log->stride : 9),
               r8 = k * (log->stride ? log->stride : 8);
    put1(log->t, r1, t);
    put3d(log->Z, r3, x);
    put3d(log->Omega, r3, x + 3);
    put1(log->zeta, r1, x[6]);
    put3(log->y_d, r3, ref->yd);
    put3(log->u, r3, out->u);
    put3(log->e1, r3, out->e1);
    put3(log->e2, r3, out->e2);
    put3(log->v, r3, out->v);
    put1(log->th1_hat, r1, (double)out->th1_hat);
    put1(log->th2_hat, r1, (double)out->th2_hat);
    put1(log->r, r1, (double)out->r);
    put1(log->theta_norm, r1, (double)out->theta_norm);
    put3d(log->position, r3, pr->position);
    put3d(log->velocity, r3, pr->velocity);
    put3d(log->rotor_speed, r3, pr->rotor_speed);
    put3d(log->tilt, r3, pr->tilt);
    put3d(log->thrust, r3, pr->thrust);
    put4d(log->wrench, r4, pr->wrench);
    put3d(log->wind, r3, pr->wind);
    put1(log->airspeed, r1, pr->airspeed);
    put1(log->battery_voltage, r1, pr->battery_voltage);
    put1(log->battery_current, r1, pr->battery_current);
    put1(log->battery_soc, r1, pr->battery_soc);
    put3d(log->motor_current, r3, pr->motor_current);
    put4d(log->wrench_cmd, r4, ar->wrench_cmd);
    put4d(log->alloc_error, r4, ar->alloc_error);
    put1(log->saturated, r1, (double)ar->saturated);
    put3d(log->position_sp, r3, ar->position_sp);
    put3d(log->eta_hat, r3, ar->eta_hat);
    put1(log->fault_flags, r1, (double)ar->fault_flags);
    put1(log->lost, r1, (double)ar->lost);
    put1(log->hover_thrust, r1, ar->hover_thrust);
    put3d(log->nav_position, r3, ar->nav_position);
    put3d(log->nav_velocity, r3, ar->nav_velocity);
    put3d(log->nav_attitude, r3, ar->nav_attitude);
    putn(log->nav_std, r9, ar->nav_std, 9);
    put4d(log->nav_bias, r4, ar->nav_bias);
    put4d(log->nav_bias_std, r4, ar->nav_bias_std);
    put1(log->nav_gnss_ratio, r1, ar->nav_gnss_ratio);
    putn(log->nav_innov, r8, ar->nav_innov, 8);
    putn(log->nav_ratio, r8, ar->nav_ratio, 8);
    put1(log->nav_status, r1, (double)ar->nav_status);
    put3d(log->gyro, r3, sr->gyro);
    put3d(log->attitude_estimate, r3, sr->attitude_estimate);
}

/* the bodies of tt_sim_sample's parts, inline in tt_sim_sample and behind the callable parts */
static inline tt_status sample_input(const tt_sim_params *sp, const tt_sim_plant *plant, const tt_actuation *act,
                                     long k, const tt_output *out, const double *direct, double *x, double *input,
                                     double *next, tt_actuation_record *arec, const tt_sim_row *row,
                                     tt_sim_report *rep)
{
    const tt_plant_model *pm = plant->model;
    const double t = (double)(k * sp->substeps) * sp->plant_dt;
    const int nx = pm->nx;
    tt_status st = TT_OK;
    int q;

    if (direct) { /* the plant input itself, from outside the flight software */
        for (q = 0; q < pm->nu; ++q) {
            if (!isfinite(direct[q])) st = TT_ERR_OUTPUT_NONFINITE;
            next[q] = direct[q];
        }
    } else {
        /* the loop, not each law, guarantees that no non-finite torque reaches the plant:
         * a controller from outside the core may return TT_OK with NaN in u */
        if (!tt_all_finite(out->u, 3)) st = TT_ERR_OUTPUT_NONFINITE;
        if (st == TT_OK && act) st = act->step(act->params, act->state, t, x, out, next, arec);
    }
    if (st != TT_OK) {
        stop(rep, st, k, t, x, nx);
        return st;
    }
    if (!act && !direct)
        for (q = 0; q < 3; ++q) next[q] = (double)out->u[q];
    /* the plant input over this sample: this sample's, or with a computation delay the last one's */
    if (!sp->compute_delay || k == 0)
        for (q = 0; q < pm->nu; ++q) input[q] = next[q];
    if (pm->sample) pm->sample(plant->params, plant->work, t, input, x);
    if (row) {
        tt_plant_record prec;
        if (pm->record) {
            pm->record(plant->params, plant->work, x, input, &prec);
        } else {
            for (q = 0; q < 3; ++q)
                prec.position[q] = prec.velocity[q] = prec.rotor_speed[q] = prec.tilt[q] = prec.thrust[q] =
                    prec.wind[q] = prec.motor_current[q] = 0.0;
            for (q = 0; q < 4; ++q) prec.wrench[q] = 0.0;
            prec.airspeed = prec.battery_voltage = prec.battery_current = prec.battery_soc = 0.0;
        }
        log_row(row->log, k, t, x, row->ref, out, &prec, arec, row->srec);
    }
    return TT_OK;
}

static inline tt_status step_check(const tt_sim_params *sp, int nx, long k, long i, tt_status ps, double *x,
                                   const double *x_prev, tt_sim_report *rep)
{
    const int grounded = ps == TT_STOP_LANDED || ps == TT_STOP_CRASHED;
    const int outside = sp->theta_max > 0 && !(fabs(x[1]) < sp->theta_max); /* the attitude envelope */
    int q;
    if (grounded && !outside) {
        /* the ground ends the run at the contact state (one that also left the attitude
         * envelope in this step stops at the envelope, below) */
        stop(rep, ps, k + 1, (double)(i + 1) * sp->plant_dt, x, nx);
        return ps;
    }
    if (ps != TT_OK && !grounded) {
        stop(rep, TT_ERR_PLANT_NONFINITE, k + 1, (double)i * sp->plant_dt, x_prev, nx);
        for (q = 0; q < nx; ++q)
            if (!isfinite(x[q])) rep->nonfinite |= 1 << q;
        for (q = 0; q < nx; ++q) x[q] = x_prev[q]; /* the last finite state stays */
        return TT_ERR_PLANT_NONFINITE;
    }
    if (outside) {
        /* a physical bound, before the Euler kinematics' singularity overflows the state: the
         * run ends with the last state inside the envelope, at the start of the step that left it */
        stop(rep, TT_ERR_ENVELOPE, k + 1, (double)i * sp->plant_dt, x_prev, nx);
        for (q = 0; q < nx; ++q) x[q] = x_prev[q];
        return TT_ERR_ENVELOPE;
    }
    return TT_OK;
}

static inline void sample_hold(const tt_sim_params *sp, int nu, double *input, const double *next)
{
    int q;
    if (sp->compute_delay)
        for (q = 0; q < nu; ++q) input[q] = next[q]; /* acts over the next sample */
}

tt_status tt_sim_sample_input(const tt_sim_params *sp, const tt_sim_plant *plant, const tt_actuation *act, long k,
                              const tt_output *out, const double *direct, double *x, double *input, double *next,
                              tt_actuation_record *arec, const tt_sim_row *row, tt_sim_report *rep)
{
    return sample_input(sp, plant, act, k, out, direct, x, input, next, arec, row, rep);
}

tt_status tt_sim_step_check(const tt_sim_params *sp, int nx, long k, long i, tt_status ps, double *x,
                            const double *x_prev, tt_sim_report *rep)
{
    return step_check(sp, nx, k, i, ps, x, x_prev, rep);
}

void tt_sim_sample_hold(const tt_sim_params *sp, int nu, double *input, const double *next)
{
    sample_hold(sp, nu, input, next);
}

tt_status tt_sim_sample(const tt_sim_params *sp, const tt_sim_plant *plant, const tt_actuation *act, long k,
                        int last, const tt_output *out, const double *direct, double *x, double *input, double *next,
                        tt_actuation_record *arec, const tt_sim_row *row, tt_sim_report *rep)
{
    const tt_plant_model *pm = plant->model;
    const long i0 = k * sp->substeps;
    const int nx = pm->nx;
    tt_status st = sample_input(sp, plant, act, k, out, direct, x, input, next, arec, row, rep);
    long i;
    int q;
    if (st != TT_OK || last) return st;
    for (i = i0; i < i0 + sp->substeps; ++i) {
        double x_prev[TT_SIM_NX_MAX];
        for (q = 0; q < nx; ++q) x_prev[q] = x[q];
        st = step_check(sp, nx, k, i, pm->step(plant->params, plant->work, i, sp->plant_dt, input, x), x, x_prev, rep);
        if (st != TT_OK) return st;
    }
    sample_hold(sp, pm->nu, input, next);
    return TT_OK;
}

/* The plant model's sizes and functions fit the loop (with no actuation stage the input is the
 * torque, 3 values). */
static int model_fits(const tt_plant_model *pm, int with_act)
{
    return pm->nx >= TT_PLANT_NX && pm->nx <= TT_SIM_NX_MAX && pm->nu >= 1 && pm->nu <= TT_SIM_NU_MAX && pm->step
           && pm->check && pm->start && (with_act || pm->nu == 3);
}

tt_status tt_sim_check(const tt_sim_params *sp, const tt_sim_plant *plant, const double *x0, int with_act)
{
    const tt_plant_model *pm = plant->model;
    int q;
    if (!model_fits(pm, with_act)) return TT_ERR_PARAM;
    if (!(sp->plant_dt > 0) || !isfinite(sp->plant_dt) || sp->substeps < 1 || sp->n_samples < 0
        || (sp->compute_delay != 0 && sp->compute_delay != 1))
        return TT_ERR_PARAM;
    if (pm->check(plant->params, 0) != TT_OK || tt_command_check(&sp->command) != TT_OK) return TT_ERR_PARAM;
    for (q = 0; q < pm->nx; ++q)
        if (!isfinite(x0[q])) return TT_ERR_PARAM;
    return TT_OK;
}

tt_status tt_sim_measure(const tt_sim_plant *plant, const tt_sensing *sens, int guide, const double *x, tt_meas *m,
                         tt_sensing_record *srec)
{
    const tt_plant_model *pm = plant->model;
    int q;
    if (sens) {
        tt_truth truth;
        pm->truth(plant->params, plant->work, x, &truth);
        return sens->step(sens->params, sens->state, &truth, m, srec);
    }
    for (q = 0; q < 3; ++q) {
        m->Z[q] = (tt_real)x[q];
        m->Omega[q] = (tt_real)x[3 + q];
        m->accel[q] = 0;
        m->gyro[q] = m->gyro_filtered[q] = (tt_real)x[3 + q];
        srec->gyro[q] = x[3 + q];
        srec->attitude_estimate[q] = x[q];
    }
    if (guide && pm->truth) { /* the flight stack reads the specific force */
        tt_truth truth;
        pm->truth(plant->params, plant->work, x, &truth);
        for (q = 0; q < 3; ++q) m->accel[q] = (tt_real)truth.specific_force[q];
    }
    return TT_OK;
}

/* Every member of a controller's output set to 0. */
static void clear_output(tt_output *o)
{
    int q;
    for (q = 0; q < 3; ++q) o->u[q] = o->e1[q] = o->e2[q] = o->v[q] = 0;
    o->th1_hat = o->th2_hat = o->r = o->theta_norm = 0;
}

tt_status tt_sim_run(const tt_sim_params *sp, const tt_sim_plant *plant, const double *x0, const tt_sensing *sens,
                     const tt_controller *c, const tt_actuation *act, const tt_log *log, tt_sim_report *rep)
{
    double x[TT_SIM_NX_MAX], input[TT_SIM_NU_MAX], next[TT_SIM_NU_MAX], ctrl_dt;
    const tt_plant_model *pm;
    tt_actuation_record arec;
    tt_sensing_record srec;
    tt_sim_row row;
    tt_meas meas;
    tt_ref ref;
    tt_output out;
    long k, cursor = 0; /* the command's trajectory interval, kept from sample to sample */
    int j, q, nx;

    if (!sp || !plant || !plant->model || !plant->params || !plant->work || !x0 || !c || !c->step || !log || !rep
        || (act && !act->step) || (sens && (!sens->step || !plant->model->truth)))
        return TT_ERR_NULL;
    pm = plant->model;
    nx = pm->nx;
    for (q = 0; q < TT_SIM_NX_MAX; ++q) x[q] = 0.0;
    for (q = 0; q < TT_SIM_NU_MAX; ++q) input[q] = next[q] = 0.0;
    stop(rep, TT_ERR_PARAM, 0, 0.0, x, 0);
    if (!model_fits(pm, act != 0)) return TT_ERR_PARAM; /* before nx bounds the copy below */
    for (q = 0; q < nx; ++q) x[q] = x0[q];
    stop(rep, TT_ERR_PARAM, 0, 0.0, x, nx);
    if (tt_sim_check(sp, plant, x0, act != 0) != TT_OK || c->n_weights < 0 || (c->n_weights > 0 && !c->weights))
        return TT_ERR_PARAM;

    ctrl_dt = sp->substeps * sp->plant_dt;
    pm->start(plant->params, sp->plant_dt, plant->work);
    tt_actuation_record_idle(&arec);
    row.log = log;
    row.ref = &ref;
    row.srec = &srec;
    for (k = 0; k <= sp->n_samples; ++k) {
        const double t = (double)(k * sp->substeps) * sp->plant_dt;
        tt_status st;

        st = tt_sim_measure(plant, sens, act && act->guide, x, &meas, &srec);
        if (st != TT_OK) {
            stop(rep, st, k, t, x, nx);
            return st;
        }
        tt_command_eval_at(&sp->command, t, &cursor, &ref);
        if (act && act->guide) { /* the outer loops set the law's reference */
            const tt_real z0[3] = {meas.Z[0], meas.Z[1], meas.Z[2]};
            st = act->guide(act->params, act->state, t, x, &meas, &ref); /* may replace meas.Z, meas.Omega */
            if (st != TT_OK) {
                stop(rep, st, k, t, x, nx);
                return st;
            }
            for (q = 0; q < 3; ++q) /* the navigation filter's attitude replaced the estimate: what the law receives */
                if (meas.Z[q] != z0[q]) srec.attitude_estimate[q] = (double)meas.Z[q];
        }
        /* the row logs the controller state before this sample's update */
        if (log->weights)
            for (j = 0; j < c->n_weights; ++j)
                log->weights[k * (log->stride ? log->stride : c->n_weights) + j] = (double)c->weights[j];
        /* a law from outside the core may fill u only: the telemetry it leaves reads 0, never
         * what the last sample left */
        clear_output(&out);
        st = c->step(c->params, c->state, &meas, &ref, (tt_real)ctrl_dt, &out);
        if (st != TT_OK) {
            stop(rep, st, k, t, x, nx);
            return st;
        }
        st = tt_sim_sample(sp, plant, act, k, k == sp->n_samples, &out, 0, x, input, next, &arec, &row, rep);
        if (st != TT_OK) return st;
    }
    stop(rep, TT_OK, sp->n_samples + 1, (double)(sp->n_samples * sp->substeps) * sp->plant_dt, x, nx);
    return TT_OK;
}

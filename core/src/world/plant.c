/* plant.c - attitude dynamics with actuator faults, disturbance and coupled
 * unmodeled dynamics, eqs (1)-(5), (66)-(68); classic RK4. */
#include "tiltri/world/tt_plant.h"
#include "plant_internal.h"

static int finite_n(const double *x, int n)
{
    int i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}

tt_status tt_plant_params_check(const tt_plant_params *p)
{
    const double *arrays[7];
    int i, a;
    if (!p) return TT_ERR_NULL;
    arrays[0] = p->J; arrays[1] = p->K_u; arrays[2] = p->tau_f; arrays[3] = p->dist_amp;
    arrays[4] = p->dist_freq; arrays[5] = p->dist_phase; arrays[6] = p->dist_offset;
    for (a = 0; a < 7; ++a)
        if (!finite_n(arrays[a], 3)) return TT_ERR_PARAM;
    if (!isfinite(p->lambda_coef + p->lambda_freq + p->lambda_zeta + p->zeta_decay + p->zeta_gain
                  + p->zeta_forcing_amp + p->zeta_forcing_freq))
        return TT_ERR_PARAM;
    for (i = 0; i < 3; ++i) {
        if (!(p->J[i] > 0)) return TT_ERR_PARAM;
        if (!(p->K_u[i] > 0) || !(p->K_u[i] <= 1)) return TT_ERR_PARAM;
    }
    if (!(p->zeta_decay > 0)) return TT_ERR_PARAM;
    if (p->n_faults < 0 || p->n_faults > TT_FAULT_MAX_EVENTS) return TT_ERR_PARAM;
    for (a = 0; a < p->n_faults; ++a) {
        if (!isfinite(p->fault_t[a]) || (a > 0 && !(p->fault_t[a] > p->fault_t[a - 1]))) return TT_ERR_PARAM;
        if (!finite_n(p->fault_tau_f[a], 3)) return TT_ERR_PARAM;
        for (i = 0; i < 3; ++i)
            if (!(p->fault_K_u[a][i] > 0) || !(p->fault_K_u[a][i] <= 1)) return TT_ERR_PARAM;
    }
    return TT_OK;
}

void tt_plant_faults(const tt_plant_params *p, double t, const double **K_u, const double **tau_f)
{
    int k = 0;
    while (k < p->n_faults && t >= p->fault_t[k]) ++k;
    *K_u = k ? p->fault_K_u[k - 1] : p->K_u;
    *tau_f = k ? p->fault_tau_f[k - 1] : p->tau_f;
}

static void exo_args(const tt_plant_params *p, double t, double arg[5])
{
    int i;
    for (i = 0; i < 3; ++i) arg[i] = p->dist_freq[i] * t + p->dist_phase[i];
    arg[3] = p->lambda_freq * t;
    arg[4] = p->zeta_forcing_freq * t;
}

void tt_plant_exogenous(const tt_plant_params *p, double t, tt_plant_exo *e)
{
    double arg[5], val[5];
    int i;
    exo_args(p, t, arg);
    for (i = 0; i < 5; ++i) val[i] = sin(arg[i]);
    tt_exo_from_sines(p, val, e);
}

static void exo_freqs(const tt_plant_params *p, double w[5])
{
    w[0] = p->dist_freq[0];
    w[1] = p->dist_freq[1];
    w[2] = p->dist_freq[2];
    w[3] = p->lambda_freq;
    w[4] = p->zeta_forcing_freq;
}

static void exo_seq_anchor(const tt_plant_params *p, tt_plant_exo_seq *q)
{
    double a[5], w[5];
    int i;
    exo_args(p, (double)q->k * q->half, a);
    exo_freqs(p, w);
    for (i = 0; i < 5; ++i) {
        const double th = w[i] * q->half;
        q->cur[i] = sin(a[i]);
        /* Reinsch: d_k = sin(a) - sin(a - th) = 2 cos(a - th/2) sin(th/2), without cancellation */
        q->aux[i] = q->reinsch[i] ? 2.0 * cos(a[i] - 0.5 * th) * q->sh[i] : sin(a[i] - th); /* sh = sin(th/2) */
    }
}

void tt_plant_exo_seq_init(const tt_plant_params *p, double half, tt_plant_exo_seq *q, tt_plant_exo *e)
{
    double w[5];
    int i;
    exo_freqs(p, w);
    q->half = half;
    q->k = 0;
    for (i = 0; i < 5; ++i) {
        const double th = w[i] * half, sh = sin(0.5 * th);
        q->sh[i] = sh;
        q->reinsch[i] = cos(th) >= 0;
        q->coef[i] = q->reinsch[i] ? 4.0 * sh * sh : 2.0 * cos(th);
    }
    exo_seq_anchor(p, q);
    tt_exo_from_sines(p, q->cur, e);
}

void tt_plant_exo_seq_next(const tt_plant_params *p, tt_plant_exo_seq *q, tt_plant_exo *e)
{
    int i;
    ++q->k;
    if (q->k % TT_EXO_ANCHOR == 0) {
        exo_seq_anchor(p, q);
    } else {
        for (i = 0; i < 5; ++i) tt_exo_recur(q->reinsch[i], q->coef[i], &q->cur[i], &q->aux[i]);
    }
    tt_exo_from_sines(p, q->cur, e);
}

/* The actuator side of (3), fixed over a step: tau = K_u u + tau_f. */
static void applied_torque(const tt_plant_params *p, double t, const double u[3], double tau[3])
{
    const double *K_u, *tau_f;
    tt_plant_faults(p, t, &K_u, &tau_f);
    tt_att_tau(K_u, tau_f, u, tau);
}

void tt_plant_deriv(const tt_plant_params *p, double t_fault, const tt_plant_exo *e,
                    const double x[TT_PLANT_NX], const double u[3], double dx[TT_PLANT_NX])
{
    const double Jinv[3] = {1.0 / p->J[0], 1.0 / p->J[1], 1.0 / p->J[2]};
    double tau[3];
    att_trig tr;
    applied_torque(p, t_fault, u, tau);
    tt_att_trig(x, &tr);
    tt_att_deriv(p, Jinv, e, x, &tr, tau, dx);
}

/* the RK4 step with t0 the trig of the start state x */
static tt_status rk4_step_trig(const tt_plant_params *p, double t, double h, const double u[3],
                               const tt_plant_exo *e0, const tt_plant_exo *em, const tt_plant_exo *e1,
                               const att_trig *t0_in, double x[TT_PLANT_NX])
{
    const double Jinv[3] = {1.0 / p->J[0], 1.0 / p->J[1], 1.0 / p->J[2]};
    double tau[3];
    applied_torque(p, t, u, tau); /* faults in force at the start of the step hold over it */
    tt_att_rk4(p, Jinv, tau, h, e0, em, e1, t0_in, x, 0);
    return finite_n(x, TT_PLANT_NX) ? TT_OK : TT_ERR_PLANT_NONFINITE;
}

tt_status tt_plant_rk4_step_exo(const tt_plant_params *p, double t, double h, const double u[3],
                                const tt_plant_exo *e0, const tt_plant_exo *em, const tt_plant_exo *e1,
                                double x[TT_PLANT_NX])
{
    att_trig t0;
    tt_att_trig(x, &t0);
    return rk4_step_trig(p, t, h, u, e0, em, e1, &t0, x);
}

tt_status tt_plant_rk4_step(const tt_plant_params *p, double t, double h, const double u[3],
                            const tt_plant_exo *e0, tt_plant_exo *e1, double x[TT_PLANT_NX])
{
    tt_plant_exo em, e_start = *e0;
    tt_plant_exogenous(p, t + 0.5 * h, &em);
    tt_plant_exogenous(p, t + h, e1);
    return tt_plant_rk4_step_exo(p, t, h, u, &e_start, &em, e1, x);
}

/* ---- the plant interface (tt_plant_model.h) ------------------------------------------------ */

static tt_status attitude_check(const void *params, const char **field)
{
    const tt_status st = tt_plant_params_check((const tt_plant_params *)params);
    if (st == TT_ERR_PARAM && field) *field = "plant";
    return st;
}

static void attitude_start(const void *params, double h, void *work)
{
    tt_attitude_work *w = (tt_attitude_work *)work;
    tt_plant_exo_seq_init((const tt_plant_params *)params, 0.5 * h, &w->seq, &w->exo); /* the RK4 stage times */
    w->trig_ok = 0;
}

static tt_status attitude_step(const void *params, void *work, long i, double h, const double *input, double *x)
{
    const tt_plant_params *p = (const tt_plant_params *)params;
    tt_attitude_work *w = (tt_attitude_work *)work;
    const double Jinv[3] = {1.0 / p->J[0], 1.0 / p->J[1], 1.0 / p->J[2]};
    double tau[3];
    att_begin s;
    tt_att_step_begin(p, w, i, h, x, &s);
    tt_att_tau(s.K_u, s.tau_f, input, tau);
    tt_att_rk4(p, Jinv, tau, h, &w->exo, &s.mid, &s.end, &s.t0, x, 0);
    return tt_att_step_end(w, &s, x);
}

/* The torque-level plant has no translation: its accelerometer reads the hover value -g R^T e3. */
static void attitude_truth(const void *params, const void *work, const double *x, tt_truth *tr)
{
    const double g = 9.80665;
    double sphi, cphi, sth, cth;
    att_trig t;
    int i;
    (void)params;
    if (!tt_att_kept_trig((const tt_attitude_work *)work, x, &t)) tt_att_trig(x, &t);
    sphi = t.sphi;
    cphi = t.cphi;
    sth = t.sth;
    cth = t.cth;
    for (i = 0; i < 3; ++i) {
        tr->Z[i] = x[i];
        tr->Omega[i] = x[3 + i];
    }
    tr->specific_force[0] = g * sth;          /* -g (R^T e3), R^T e3 = (-sin theta, ...) */
    tr->specific_force[1] = -g * sphi * cth;
    tr->specific_force[2] = -g * cphi * cth;
}

const tt_plant_model tt_attitude_model = {
    "attitude", TT_PLANT_NX, 3, sizeof(tt_attitude_work), attitude_check, attitude_start, 0, 0, attitude_step,
    attitude_truth,
};

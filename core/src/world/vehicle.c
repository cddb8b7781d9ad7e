/* vehicle.c - the rotor-level tilt tri-rotor behind the plant interface (tt_vehicle.h). */
#include "tiltri/world/tt_vehicle.h"

#include "vehicle_internal.h"
#include "tiltri/tt_check.h"


tt_status tt_vehicle_check(const tt_vehicle_params *p, const char **field)
{
    int i, k;
    if (!p) return TT_ERR_NULL;
    if (tt_plant_params_check(&p->att) != TT_OK) return tt_reject(field, "att");
    for (i = 0; i < 3; ++i)
        if (p->att.K_u[i] != 1.0 || p->att.tau_f[i] != 0.0) return tt_reject(field, "att.K_u");
    if (p->att.n_faults != 0) return tt_reject(field, "att.n_faults");
    if (!(p->mass > 0) || !isfinite(p->mass)) return tt_reject(field, "mass");
    if (!isfinite(p->g)) return tt_reject(field, "g");
    if (p->n_rotors < 1 || p->n_rotors > NR) return tt_reject(field, "n_rotors");
    for (i = 0; i < p->n_rotors; ++i) {
        const double n2 = dot3(p->axis0[i], p->axis0[i]), h2 = dot3(p->hinge[i], p->hinge[i]);
        if (!finite_n(p->pos[i], 3)) return tt_reject(field, "pos");
        if (!finite_n(p->axis0[i], 3) || !(fabs(n2 - 1.0) < 1e-9)) return tt_reject(field, "axis0");
        if (!finite_n(p->hinge[i], 3) || !(h2 == 0.0 || fabs(h2 - 1.0) < 1e-9)
            || !(fabs(dot3(p->hinge[i], p->axis0[i])) < 1e-9))
            return tt_reject(field, "hinge");
        if (p->spin[i] != 1.0 && p->spin[i] != -1.0) return tt_reject(field, "spin");
        if (!(p->tilt_min[i] <= p->tilt_max[i]) || !isfinite(p->tilt_min[i]) || !isfinite(p->tilt_max[i]))
            return tt_reject(field, "tilt_min");
        if (!(p->rate_max[i] > 0) || !isfinite(p->rate_max[i])) return tt_reject(field, "rate_max");
    }
    if (!(p->k_f > 0) || !isfinite(p->k_f)) return tt_reject(field, "k_f");
    if (!(p->k_m >= 0) || !isfinite(p->k_m)) return tt_reject(field, "k_m");
    if (!(p->w_min >= 0) || !(p->w_min < p->w_max) || !isfinite(p->w_max)) return tt_reject(field, "w_min");
    if (!(p->tau_up > 0) || !(p->tau_down > 0) || !isfinite(p->tau_up + p->tau_down)) return tt_reject(field, "tau_up");
    if (!(p->tau_servo > 0) || !isfinite(p->tau_servo)) return tt_reject(field, "tau_servo");
    if (p->ideal != 0 && p->ideal != 1) return tt_reject(field, "ideal");
    if (p->drag != 0 && p->drag != 1) return tt_reject(field, "drag");
    if (p->rotor_inertia != 0 && p->rotor_inertia != 1) return tt_reject(field, "rotor_inertia");
    if (p->drag && (!(p->rho > 0) || !isfinite(p->rho))) return tt_reject(field, "rho");
    if (!(p->k_h >= 0) || !isfinite(p->k_h)) return tt_reject(field, "k_h");
    if (!finite_n(p->cda, 3) || !(p->cda[0] >= 0 && p->cda[1] >= 0 && p->cda[2] >= 0)) return tt_reject(field, "cda");
    if (!(p->J_r >= 0) || !isfinite(p->J_r)) return tt_reject(field, "J_r");
    if (p->drag && tt_wind_check(&p->wind, 0) != TT_OK) return tt_reject(field, "wind");
    if (p->battery != 0 && p->battery != 1) return tt_reject(field, "battery");
    if (p->battery) {
        if (p->cells < 1 || p->cells > 14) return tt_reject(field, "cells");
        if (!(p->capacity > 0) || !isfinite(p->capacity)) return tt_reject(field, "capacity");
        if (!(p->resistance >= 0) || !isfinite(p->resistance)) return tt_reject(field, "resistance");
        if (!(p->soc0 > 0 && p->soc0 <= 1)) return tt_reject(field, "soc0");
        if (!(p->i_aux >= 0) || !isfinite(p->i_aux)) return tt_reject(field, "i_aux");
        if (!(p->kv > 0) || !isfinite(p->kv)) return tt_reject(field, "kv");
        if (!(p->eta_m > 0 && p->eta_m <= 1)) return tt_reject(field, "eta_m");
    }
    if (p->ground != 0 && p->ground != 1) return tt_reject(field, "ground");
    if (p->ground && (!(p->ground_height > 0) || !isfinite(p->ground_height))) return tt_reject(field, "ground_height");
    if (p->ground && (!(p->land_speed > 0) || !isfinite(p->land_speed))) return tt_reject(field, "land_speed");
    if (p->ground && !(p->land_tilt > 0 && p->land_tilt <= 1.5707963267948966)) return tt_reject(field, "land_tilt");
    if (p->n_faults < 0 || p->n_faults > TT_VEHICLE_MAX_FAULTS) return tt_reject(field, "n_faults");
    for (k = 0; k < p->n_faults; ++k) {
        if (!isfinite(p->fault_t[k]) || (k > 0 && !(p->fault_t[k] > p->fault_t[k - 1]))) return tt_reject(field, "fault_t");
        for (i = 0; i < NR; ++i) {
            const int mode = p->fault_servo[k][i];
            const double v = p->fault_servo_value[k][i];
            if (!(p->fault_eta[k][i] >= 0 && p->fault_eta[k][i] <= 1)) return tt_reject(field, "fault_eta");
            if (mode < TT_SERVO_HEALTHY || mode > TT_SERVO_RATE || !isfinite(v) || (mode == TT_SERVO_RATE && !(v > 0)))
                return tt_reject(field, "fault_servo");
        }
    }
    return TT_OK;
}

/* the rotor axis a_i at tilt alpha (s = sin alpha, c = cos alpha): a0 cos(alpha) + (h x a0) sin(alpha) */
static void rotor_axis(const tt_vehicle_params *p, int i, double s, double c, double a[3])
{
    int q;
    if (!has_servo(p, i)) {
        for (q = 0; q < 3; ++q) a[q] = p->axis0[i][q];
        return;
    }
    {
        double b[3];
        cross3(p->hinge[i], p->axis0[i], b);
        for (q = 0; q < 3; ++q) a[q] = c * p->axis0[i][q] + s * b[q];
    }
}


/* F, M of the rotors at speeds w with the tilts given by their sines and cosines */
static void wrench_trig(const tt_vehicle_params *p, const double w[3], const double sa[3], const double ca[3],
                        const double *eta, double F[3], double M[3])
{
    int i, q;
    for (q = 0; q < 3; ++q) F[q] = M[q] = 0.0;
    for (i = 0; i < p->n_rotors; ++i) {
        const double e = eta ? eta[i] : 1.0, ww = e * w[i] * fabs(w[i]);
        const double T = p->k_f * ww, Q = p->spin[i] * p->k_m * ww; /* thrust [N], reaction torque [N m] */
        double a[3], ra[3];
        rotor_axis(p, i, sa[i], ca[i], a);
        cross3(p->pos[i], a, ra);
        for (q = 0; q < 3; ++q) {
            F[q] += T * a[q];
            M[q] += T * ra[q] - Q * a[q];
        }
    }
}

void tt_vehicle_wrench(const tt_vehicle_params *p, const double w[3], const double alpha[3], const double *eta,
                       double F[3], double M[3])
{
    double sa[NR], ca[NR];
    int i;
    for (i = 0; i < NR; ++i) {
        sa[i] = sin(alpha[i]);
        ca[i] = cos(alpha[i]);
    }
    wrench_trig(p, w, sa, ca, eta, F, M);
}


static tt_status vehicle_check(const void *params, const char **field)
{
    return tt_vehicle_check((const tt_vehicle_params *)params, field);
}

static void vehicle_start(const void *params, double h, void *work)
{
    const tt_vehicle_params *p = (const tt_vehicle_params *)params;
    tt_vehicle_work *w = (tt_vehicle_work *)work;
    int i;
    tt_plant_exo_seq_init(&p->att, 0.5 * h, &w->att.seq, &w->att.exo);
    w->fault_k = 0;
    w->end_valid = 0;
    for (i = 0; i < NR; ++i) w->stuck[i] = 0.0;
    geometry(p, w);
    for (i = 0; i < 3; ++i) w->Jinv[i] = 1.0 / p->att.J[i];
    w->inv_mass = 1.0 / p->mass;
    w->inv_tau_up = 1.0 / p->tau_up;
    w->inv_tau_down = 1.0 / p->tau_down;
    w->inv_tau_servo = 1.0 / p->tau_servo;
    for (i = 0; i < 3; ++i) w->wind_now[i] = 0.0;
    if (p->drag) {
        tt_wind_reset(&p->wind, h, &w->wind);
        tt_wind_now(&p->wind, &w->wind, w->wind_now);
    }
}

static void vehicle_sample(const void *params, void *work, double t, const double *input, double *x)
{
    const tt_vehicle_params *p = (const tt_vehicle_params *)params;
    tt_vehicle_work *w = (tt_vehicle_work *)work;
    int i;
    (void)t;
    if (!p->ideal) return;
    for (i = 0; i < p->n_rotors; ++i) { /* ideal actuators: exactly the command */
        double value;
        const int mode = servo_mode(p, w->fault_k, i, &value);
        x[IW + i] = input[i];
        if (!has_servo(p, i) || mode == TT_SERVO_STUCK || mode == TT_SERVO_STUCK_AT) continue;
        x[IA + i] = input[3 + i] + (mode == TT_SERVO_BIAS ? value : 0.0);
    }
}

/* F, M of the rotors at state x under effectiveness eta: kept by the last step when it ended there */
static void rotor_wrench(const tt_vehicle_params *p, const tt_vehicle_work *w, const double *x, const double *eta,
                         double F[3], double M[3])
{
    double sa[NR], ca[NR];
    int i;
    if (end_holds(w, x)) {
        for (i = 0; i < 3; ++i) {
            F[i] = w->end_F[i];
            M[i] = w->end_M[i];
        }
        return;
    }
    for (i = 0; i < NR; ++i) {
        if (w->servo[i]) {
            sa[i] = sin(x[IA + i]);
            ca[i] = cos(x[IA + i]);
        } else {
            sa[i] = 0.0;
            ca[i] = 1.0;
        }
    }
    wrench_fast(p, w, x + IW, sa, ca, eta, F, M);
}

static void vehicle_record(const void *params, const void *work, const double *x, const double *input,
                           tt_plant_record *rec)
{
    const tt_vehicle_params *p = (const tt_vehicle_params *)params;
    const tt_vehicle_work *w = (const tt_vehicle_work *)work;
    const double *eta = fault_eta(p, w->fault_k);
    double F[3], M[3];
    int i;
    (void)input;
    rotor_wrench(p, w, x, eta, F, M);
    for (i = 0; i < 3; ++i) {
        rec->position[i] = x[IP + i];
        rec->velocity[i] = x[IV + i];
        rec->rotor_speed[i] = i < p->n_rotors ? x[IW + i] : 0.0;
        rec->tilt[i] = i < p->n_rotors ? x[IA + i] : 0.0;
        rec->thrust[i] = i < p->n_rotors ? eta[i] * p->k_f * x[IW + i] * fabs(x[IW + i]) : 0.0;
        rec->wrench[1 + i] = M[i];
    }
    rec->wrench[0] = -F[2];
    {
        double va[3];
        for (i = 0; i < 3; ++i) {
            rec->wind[i] = w->wind_now[i];
            va[i] = x[IV + i] - w->wind_now[i];
        }
        rec->airspeed = sqrt(dot3(va, va));
    }
    rec->battery_voltage = rec->battery_current = 0.0;
    rec->battery_soc = x[IS];
    for (i = 0; i < 3; ++i) rec->motor_current[i] = 0.0;
    if (p->battery) {
        veh_power b;
        battery_power(p, x, eta, &b);
        rec->battery_voltage = b.V;
        rec->battery_current = b.I;
        for (i = 0; i < 3; ++i) rec->motor_current[i] = b.Im[i];
    }
}

static tt_status vehicle_step(const void *params, void *work, long i, double h, const double *input, double *x)
{
    const tt_vehicle_params *p = (const tt_vehicle_params *)params;
    tt_vehicle_work *w = (tt_vehicle_work *)work;
    veh_begin s;
    veh_step_begin(p, w, i, h, input, x, &s);
    veh_rk4(p, w, &s, h, x, 0);
    return veh_step_end(p, w, &s, x);
}

void tt_vehicle_deriv(const tt_vehicle_params *p, const tt_vehicle_work *w, const tt_plant_exo *e,
                      const double x[TT_VEHICLE_NX], const double u[TT_VEHICLE_NU], double dx[TT_VEHICLE_NX])
{
    double F[3], M[3];
    veh_trig tr;
    veh_aim a;
    trig_libm(w, x, &tr);
    wrench_fast(p, w, x + IW, tr.sa, tr.ca, fault_eta(p, w->fault_k), F, M);
    aim(p, w, u, fault_eta(p, w->fault_k), top_speed(p, x, fault_eta(p, w->fault_k)), &a);
    vehicle_f(p, w, e, x, &tr, F, M, &a, dx);
}

/* The accelerometer reads the rotors' force over the mass (gravity is not sensed). */
static void vehicle_truth(const void *params, const void *work, const double *x, tt_truth *tr)
{
    const tt_vehicle_params *p = (const tt_vehicle_params *)params;
    const tt_vehicle_work *w = (const tt_vehicle_work *)work;
    double F[3], M[3];
    int i;
    rotor_wrench(p, w, x, fault_eta(p, w->fault_k), F, M);
    if (p->drag) {
        double Fd[3], Md[3];
        veh_trig t;
        if (end_holds(w, x)) /* the last step ended here: its trig of x */
            end_load(w, &t);
        else
            trig_libm(w, x, &t);
        drag_wrench(p, w, x, &t, Fd, Md);
        for (i = 0; i < 3; ++i) F[i] += Fd[i];
    }
    for (i = 0; i < 3; ++i) {
        tr->Z[i] = x[i];
        tr->Omega[i] = x[3 + i];
        tr->specific_force[i] = F[i] / p->mass;
    }
}

const tt_plant_model tt_vehicle_model = {
    "vehicle", TT_VEHICLE_NX, TT_VEHICLE_NU, sizeof(tt_vehicle_work), vehicle_check, vehicle_start, vehicle_sample,
    vehicle_record, vehicle_step, vehicle_truth,
};

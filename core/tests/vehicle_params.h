/* vehicle_params.h - the rotor-level vehicle of scenarios/vehicle_real.toml as C structs (the
 * tricopter_tail airframe, vehicle_paper's attitude block, vehicle_real's world), and its flight
 * control in attitude flight, shared by the core's tests and the vehicle's batch benchmark. */
#ifndef TT_VEHICLE_PARAMS_H
#define TT_VEHICLE_PARAMS_H

#include <stdint.h>
#include <string.h>

#include "paper_params.h"

/* the tricopter_tail airframe (scenarios/airframes/tricopter_tail.toml) with the paper's attitude
 * block (vehicle_paper.toml) and, with terms, the world of vehicle_real.toml */
static inline void vehicle_real(tt_vehicle_params *p, int terms, uint64_t seed)
{
    static const double pos[3][3] = {{0.25, -0.433, 0}, {0.25, 0.433, 0}, {-0.5, 0, 0}};
    int i, q;
    memset(p, 0, sizeof *p);
    paper_plant(&p->att);
    for (i = 0; i < 3; ++i) {
        p->att.K_u[i] = 1.0;
        p->att.tau_f[i] = 0.0;
    }
    p->mass = 2.5;
    p->g = 9.80665;
    p->n_rotors = 3;
    for (i = 0; i < 3; ++i) {
        for (q = 0; q < 3; ++q) p->pos[i][q] = pos[i][q];
        p->axis0[i][2] = -1.0;
        p->spin[i] = i == 1 ? -1.0 : 1.0;
        p->rate_max[i] = 300.0 * DEG;
    }
    p->hinge[2][0] = 1.0;
    p->tilt_min[2] = -45 * DEG;
    p->tilt_max[2] = 45 * DEG;
    p->k_f = 2.0e-5;
    p->k_m = 1.2e-6;
    p->w_min = 100;
    p->w_max = 1000;
    p->tau_up = 0.0125;
    p->tau_down = 0.025;
    p->tau_servo = 0.02;
    p->rho = 1.225;
    p->k_h = 5.2e-4;
    p->cda[0] = p->cda[1] = 0.04;
    p->cda[2] = 0.1;
    p->J_r = 1.0e-4;
    p->kv = 415.0;
    p->eta_m = 0.8;
    p->cells = 6;
    p->capacity = 10.0;
    p->resistance = 0.025;
    p->soc0 = 1.0;
    p->i_aux = 0.5;
    p->ground_height = 10.0;
    p->land_speed = 1.0;
    p->land_tilt = 10 * DEG;
    p->wind.altitude = 10.0;
    p->wind.speed = 5.0;
    p->wind.seed = seed;
    for (i = 0; i < TT_WIND_MAX_GUSTS; ++i) p->wind.gust_duration[i] = 1.0;
    if (terms) {
        p->drag = p->rotor_inertia = p->battery = p->ground = 1;
        p->wind.mean[1] = 5.0;
        p->wind.w20 = 15.4;
    }
}

/* The faults of varied world w (w % 4): none; the tail rotor at effectiveness 0.6 from t_rotor
 * (+ 1 ms w); the tail servo stuck (w % 8 == 2) or slowed to 1 rad/s from t_servo; the front-right
 * rotor at 0.8 with the tail servo biased 2 deg from t_one, then stuck (at 5 deg when w % 8 == 3)
 * from t_two. */
static inline void vehicle_faults(tt_vehicle_params *v, int w, double t_rotor, double t_servo, double t_one,
                                  double t_two)
{
    int i;
    switch (w % 4) {
    case 1:
        v->n_faults = 1;
        v->fault_t[0] = t_rotor + 0.001 * (double)w;
        v->fault_eta[0][0] = v->fault_eta[0][1] = 1.0;
        v->fault_eta[0][2] = 0.6;
        break;
    case 2:
        v->n_faults = 1;
        v->fault_t[0] = t_servo;
        for (i = 0; i < 3; ++i) v->fault_eta[0][i] = 1.0;
        v->fault_servo[0][2] = w % 8 == 2 ? TT_SERVO_STUCK : TT_SERVO_RATE;
        v->fault_servo_value[0][2] = w % 8 == 2 ? 0.0 : 1.0;
        break;
    case 3:
        v->n_faults = 2;
        v->fault_t[0] = t_one;
        v->fault_t[1] = t_two;
        for (i = 0; i < 3; ++i) v->fault_eta[0][i] = v->fault_eta[1][i] = 1.0;
        v->fault_eta[0][1] = 0.8;
        v->fault_eta[1][1] = 0.8;
        v->fault_servo[0][2] = TT_SERVO_BIAS;
        v->fault_servo_value[0][2] = 2 * DEG;
        v->fault_servo[1][2] = w % 8 == 3 ? TT_SERVO_STUCK_AT : TT_SERVO_STUCK;
        v->fault_servo_value[1][2] = w % 8 == 3 ? 5 * DEG : 0.0;
        break;
    default:
        break;
    }
}

static inline void vehicle_fcs(tt_vehicle_fcs_params *f, const tt_vehicle_params *v)
{
    int i, q;
    memset(f, 0, sizeof *f);
    f->thrust.mass = 2.5;
    f->thrust.g = (tt_real)9.80665;
    f->thrust.kp = 4;
    f->thrust.kd = 4;
    f->thrust.z_ref = 0;
    f->thrust.cos_min = (tt_real)0.2;
    f->alloc.n_rotors = v->n_rotors;
    for (i = 0; i < 3; ++i) {
        for (q = 0; q < 3; ++q) {
            f->alloc.pos[i][q] = (tt_real)v->pos[i][q];
            f->alloc.axis0[i][q] = (tt_real)v->axis0[i][q];
            f->alloc.hinge[i][q] = (tt_real)v->hinge[i][q];
        }
        f->alloc.spin[i] = (int)v->spin[i];
        f->alloc.tilt_min[i] = (tt_real)v->tilt_min[i];
        f->alloc.tilt_max[i] = (tt_real)v->tilt_max[i];
        f->alloc.eta[i] = 1;
    }
    f->alloc.k_f = (tt_real)v->k_f;
    f->alloc.k_m = (tt_real)v->k_m;
    f->alloc.w_min = (tt_real)v->w_min;
    f->alloc.w_max = (tt_real)v->w_max;
    f->alloc.ideal = v->ideal;
    f->alloc.thrust_lo = -(tt_real)INFINITY;
    f->alloc.thrust_hi = (tt_real)INFINITY;
}

#endif /* TT_VEHICLE_PARAMS_H */

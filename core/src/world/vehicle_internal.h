/* vehicle_internal.h - the rotor-level vehicle's step (tt_vehicle.h) as inline pieces, shared by
 * vehicle.c (one world) and the vehicle's batch engine (core/src/sim/batch_vehicle.c, many worlds
 * side by side) so that both run the very same operations. Not part of the public API. */
#ifndef TILTRI_VEHICLE_INTERNAL_H
#define TILTRI_VEHICLE_INTERNAL_H

#include <math.h>

#include "tiltri/world/tt_vehicle.h"
#include "plant_internal.h" /* TT_INLINE, the attitude block */

#ifndef TT_UNROLL_NX /* the batch engine unrolls the loops over the state, so that its lane loop vectorises */
#define TT_UNROLL_NX
#endif

#define NR TT_VEHICLE_MAX_ROTORS
#define IP 7  /* position block  */
#define IV 10 /* velocity block  */
#define IW 13 /* rotor speeds    */
#define IA 16 /* tilt angles     */
#define IS 19 /* state of charge */

TT_INLINE int finite_n(const double *x, int n)
{
    int i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}

TT_INLINE double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

TT_INLINE void cross3(const double a[3], const double b[3], double c[3])
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

TT_INLINE int has_servo(const tt_vehicle_params *p, int i) { return dot3(p->hinge[i], p->hinge[i]) > 0; }

/* sin and cos of every angle of the state: roll and pitch (att), yaw, and the tilts */
typedef struct {
    att_trig att;
    double spsi, cpsi;
    double sa[NR], ca[NR];
} veh_trig;

/* sin and cos of one angle from a local copy, so that the compiler pairs them into one sincos
 * (stores through tr might otherwise alias x) */
TT_INLINE void sin_cos(double a, double *s, double *c)
{
    const double sa = sin(a), ca = cos(a);
    *s = sa;
    *c = ca;
}

TT_INLINE void trig_libm(const tt_vehicle_work *w, const double *x, veh_trig *tr)
{
    int i;
    tt_att_trig(x, &tr->att);
    sin_cos(x[2], &tr->spsi, &tr->cpsi);
    for (i = 0; i < NR; ++i) { /* a rotor without servo never reads its tilt's trig */
        if (w->servo[i]) {
            sin_cos(x[IA + i], &tr->sa[i], &tr->ca[i]);
        } else {
            tr->sa[i] = 0.0;
            tr->ca[i] = 1.0;
        }
    }
}

/* the angles and rotor speeds of x, as the end state of a step is kept (tt_vehicle_work) */
TT_INLINE void end_key(const double *x, double key[9])
{
    int q;
    for (q = 0; q < 3; ++q) {
        key[q] = x[q];
        key[3 + q] = x[IW + q];
        key[6 + q] = x[IA + q];
    }
}

/* 1 when the work holds the trig and wrench of x under the faults in force (bit for bit: the
 * sign of a zero angle is part of it) */
TT_INLINE int end_holds(const tt_vehicle_work *w, const double *x)
{
    double key[9];
    if (!w->end_valid || w->end_fault_k != w->fault_k) return 0;
    end_key(x, key);
    return tt_same_bits(key, w->end_x, 9);
}

TT_INLINE void end_load(const tt_vehicle_work *w, veh_trig *tr)
{
    int i;
    tr->att.sphi = w->end_sin[0];
    tr->att.cphi = w->end_cos[0];
    tr->att.sth = w->end_sin[1];
    tr->att.cth = w->end_cos[1];
    tr->spsi = w->end_sin[2];
    tr->cpsi = w->end_cos[2];
    for (i = 0; i < NR; ++i) {
        tr->sa[i] = w->end_sin[3 + i];
        tr->ca[i] = w->end_cos[3 + i];
    }
}

TT_INLINE void end_store(tt_vehicle_work *w, const double *x, const veh_trig *tr, const double F[3], const double M[3])
{
    int i;
    end_key(x, w->end_x);
    w->end_fault_k = w->fault_k;
    w->end_sin[0] = tr->att.sphi;
    w->end_cos[0] = tr->att.cphi;
    w->end_sin[1] = tr->att.sth;
    w->end_cos[1] = tr->att.cth;
    w->end_sin[2] = tr->spsi;
    w->end_cos[2] = tr->cpsi;
    for (i = 0; i < NR; ++i) {
        w->end_sin[3 + i] = tr->sa[i];
        w->end_cos[3 + i] = tr->ca[i];
    }
    for (i = 0; i < 3; ++i) {
        w->end_F[i] = F[i];
        w->end_M[i] = M[i];
    }
    w->end_valid = 1;
}

/* a veh_trig as the six angles' sines and cosines side by side (phi, theta, psi, the tilts), and back */
TT_INLINE void trig_unpack(const veh_trig *t, double s[3 + NR], double c[3 + NR])
{
    int i;
    s[0] = t->att.sphi;
    c[0] = t->att.cphi;
    s[1] = t->att.sth;
    c[1] = t->att.cth;
    s[2] = t->spsi;
    c[2] = t->cpsi;
    for (i = 0; i < NR; ++i) {
        s[3 + i] = t->sa[i];
        c[3 + i] = t->ca[i];
    }
}

TT_INLINE void trig_pack(const double s[3 + NR], const double c[3 + NR], veh_trig *t)
{
    int i;
    t->att.sphi = s[0];
    t->att.cphi = c[0];
    t->att.sth = s[1];
    t->att.cth = c[1];
    t->spsi = s[2];
    t->cpsi = c[2];
    for (i = 0; i < NR; ++i) {
        t->sa[i] = s[3 + i];
        t->ca[i] = c[3 + i];
    }
}

/* trig of an RK4 stage state xs from that of the step's start state x: plant_internal.h's
 * addition formulas (tt_shift_small), for the six angles side by side so that the compiler can
 * vectorise them; libm for an angle that moved by more than 2^-7 rad. A rotor without servo has
 * d = 0 and keeps sin 0, cos 1. */
TT_INLINE void trig_stage(const tt_vehicle_work *w, const double *x, const veh_trig *t0, const double *xs, veh_trig *tr)
{
    double s0[3 + NR], c0[3 + NR], a[3 + NR], d[3 + NR], s[3 + NR], c[3 + NR];
    int i, far = 0;
    trig_unpack(t0, s0, c0);
    for (i = 0; i < 3; ++i) {
        a[i] = xs[i];
        d[i] = xs[i] - x[i];
    }
    for (i = 0; i < NR; ++i) {
        a[3 + i] = xs[IA + i];
        d[3 + i] = w->servo[i] ? xs[IA + i] - x[IA + i] : 0.0;
    }
    for (i = 0; i < 3 + NR; ++i) {
        tt_shift_small(s0[i], c0[i], d[i], &s[i], &c[i]);
        far |= !(fabs(d[i]) <= 0x1p-7);
    }
    if (far)
        for (i = 0; i < 3 + NR; ++i)
            if (!(fabs(d[i]) <= 0x1p-7)) sin_cos(a[i], &s[i], &c[i]);
    trig_pack(s, c, tr);
}

TT_INLINE double clip(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* open-circuit voltage of a LiPo cell [V] at state of charge 0, 0.05, ..., 1 (entries 0..20): the
 * resting discharge curve commonly charted for LiPo packs (4.20 V full, 3.27 V empty); padded with
 * its last value to 32 entries, so that soc = 1 reads 4.20 + 0 (4.20 - 4.20) = 4.20 without a
 * branch and an index masked with 31 is in range (the batch engine's lanes read it without one) */
static const double ocv_cell[32] = {3.27, 3.61, 3.69, 3.71, 3.73, 3.75, 3.77, 3.79, 3.80, 3.82, 3.84,
                                    3.85, 3.87, 3.91, 3.95, 3.98, 4.02, 4.08, 4.11, 4.15, 4.20, 4.20,
                                    4.20, 4.20, 4.20, 4.20, 4.20, 4.20, 4.20, 4.20, 4.20, 4.20};

/* the cell's open-circuit voltage at soc, linear between the chart's points [V] */
TT_INLINE double cell_ocv(double soc)
{
    /* clip(soc, 0, 1), and 0 for NaN (a stage state gone non-finite reads the table in range; the
     * step then ends non-finite) */
    const double s = (soc > 0.0 ? (soc < 1.0 ? soc : 1.0) : 0.0) * 20.0;
    const int k = (int)s & 31; /* 0 .. 20 */
#ifdef TT_OCV_SELECT /* the batch engine: the entries by selects (its lanes have no gather under a mask) */
    double lo = ocv_cell[0], hi = ocv_cell[1];
    int i;
    TT_UNROLL_NX
    for (i = 1; i <= 20; ++i) {
        lo = k == i ? ocv_cell[i] : lo;
        hi = k == i ? ocv_cell[i + 1] : hi;
    }
#else
    const double lo = ocv_cell[k], hi = ocv_cell[(k + 1) & 31];
#endif
    return lo + (s - (double)k) * (hi - lo);
}

/* the pack and the motors at a state (tt_vehicle.h: Battery) */
typedef struct {
    double V, I;         /* pack voltage [V], current [A]  */
    double Im[NR];       /* each motor's current     [A]  */
} veh_power;

TT_INLINE void battery_power(const tt_vehicle_params *p, const double *x, const double *eta, veh_power *b)
{
    const double E = (double)p->cells * cell_ocv(x[IS]), Ep = E - p->resistance * p->i_aux;
    double Pm[NR], P = 0.0, disc;
    int i;
    for (i = 0; i < NR; ++i) {
        const double wi = fabs(x[IW + i]);
        Pm[i] = i < p->n_rotors ? eta[i] * p->k_m * wi * wi * wi / p->eta_m : 0.0;
        P += Pm[i];
    }
    disc = Ep * Ep - 4.0 * p->resistance * P;
    b->V = disc > 0.0 ? 0.5 * (Ep + sqrt(disc)) : 0.5 * Ep;
    b->I = (b->V > 0.0 ? P / b->V : 0.0) + p->i_aux;
    for (i = 0; i < NR; ++i) b->Im[i] = b->V > 0.0 ? Pm[i] / b->V : 0.0;
}

/* the rotors' top speed at state x: w_max, or KV V below it with a battery [rad/s] */
TT_INLINE double top_speed(const tt_vehicle_params *p, const double *x, const double *eta)
{
    veh_power b;
    double w;
    if (!p->battery) return p->w_max;
    battery_power(p, x, eta, &b);
    w = p->kv * (3.14159265358979323846 / 30.0) * b.V;
    return w < p->w_max ? w : p->w_max;
}
/* the constant geometry of the rotors, for wrench_fast */
TT_INLINE void geometry(const tt_vehicle_params *p, tt_vehicle_work *w)
{
    int i, q;
    for (i = 0; i < NR; ++i) {
        double ra0[3], rb[3];
        const double c = i < p->n_rotors ? p->spin[i] * (p->k_m / p->k_f) : 0.0; /* Q / T [m] */
        w->servo[i] = i < p->n_rotors && has_servo(p, i);
        for (q = 0; q < 3; ++q) w->a0[i][q] = w->b[i][q] = w->m0[i][q] = w->m1[i][q] = 0.0;
        if (i >= p->n_rotors) continue;
        cross3(p->pos[i], p->axis0[i], ra0);
        for (q = 0; q < 3; ++q) {
            w->a0[i][q] = p->axis0[i][q];
            w->m0[i][q] = ra0[q] - c * p->axis0[i][q];
        }
        if (w->servo[i]) {
            cross3(p->hinge[i], p->axis0[i], w->b[i]);
            cross3(p->pos[i], w->b[i], rb);
            for (q = 0; q < 3; ++q) w->m1[i][q] = rb[q] - c * w->b[i][q];
        }
    }
}

/* F, M of the rotors at speeds w with tilts of sines sa and cosines ca, from the geometry: with
 * T_i = k_f eta_i w_i |w_i|, F = sum T_i (c_i a0_i + s_i b_i), M = sum T_i (c_i m0_i + s_i m1_i)
 * (a rotor without servo has b_i = m1_i = 0, s_i = 0, c_i = 1) */
TT_INLINE void wrench_fast(const tt_vehicle_params *p, const tt_vehicle_work *g, const double w[3], const double sa[3],
                        const double ca[3], const double *eta, double F[3], double M[3])
{
    int i, q;
    for (q = 0; q < 3; ++q) F[q] = M[q] = 0.0;
    for (i = 0; i < p->n_rotors; ++i) {
        const double T = p->k_f * (eta[i] * w[i] * fabs(w[i])); /* thrust [N] */
        const double Tc = T * ca[i], Ts = T * sa[i];
        for (q = 0; q < 3; ++q) {
            F[q] += Tc * g->a0[i][q] + Ts * g->b[i][q];
            M[q] += Tc * g->m0[i][q] + Ts * g->m1[i][q];
        }
    }
}
static const double ones[NR] = {1.0, 1.0, 1.0};

/* rotor effectiveness in force after fault_k changes */
TT_INLINE const double *fault_eta(const tt_vehicle_params *p, int fault_k)
{
    return fault_k ? p->fault_eta[fault_k - 1] : ones;
}

TT_INLINE int servo_mode(const tt_vehicle_params *p, int fault_k, int i, double *value)
{
    *value = fault_k ? p->fault_servo_value[fault_k - 1][i] : 0.0;
    return fault_k ? p->fault_servo[fault_k - 1][i] : TT_SERVO_HEALTHY;
}

/* what the actuators aim at over a step, from the input held over it and the faults in force */
typedef struct {
    const double *eta; /* rotor effectiveness in force                                */
    int motor[NR];     /* 1: rotor i's speed follows wc (not ideal, i < n_rotors)   */
    double servo[NR];  /* 1: its tilt follows target (a servo neither stuck nor ideal), else 0 (a
                        * double: the batch engine's lanes select on it beside their doubles) */
    double wc[NR];     /* clipped speed command                               [rad/s] */
    double target[NR]; /* clipped tilt command, bias included                  [rad]   */
    double rate[NR];   /* tilt rate limit in force                             [rad/s] */
} veh_aim;

TT_INLINE void aim(const tt_vehicle_params *p, const tt_vehicle_work *w, const double *u, const double *eta,
                double w_top, veh_aim *a)
{
    int i;
    a->eta = eta;
    for (i = 0; i < NR; ++i) {
        a->motor[i] = 0;
        a->servo[i] = 0.0;
        a->wc[i] = a->target[i] = a->rate[i] = 0.0;
        if (p->ideal || i >= p->n_rotors) continue;
        a->motor[i] = 1;
        a->wc[i] = clip(u[i], p->w_min, w_top);
        if (w->servo[i]) {
            double value;
            const int mode = servo_mode(p, w->fault_k, i, &value);
            if (mode == TT_SERVO_STUCK || mode == TT_SERVO_STUCK_AT) continue;
            a->servo[i] = 1.0;
            a->rate[i] = mode == TT_SERVO_RATE ? value : p->rate_max[i];
            a->target[i] = clip(u[3 + i] + (mode == TT_SERVO_BIAS ? value : 0.0), p->tilt_min[i], p->tilt_max[i]);
        }
    }
}

/* R_nb = Rz(psi) Ry(theta) Rx(phi), body FRD to NED, from the trig of the attitude */
TT_INLINE void rot_nb(const veh_trig *tr, double R[3][3])
{
    const double sps = tr->spsi, cps = tr->cpsi;
    const double sph = tr->att.sphi, cph = tr->att.cphi, sth = tr->att.sth, cth = tr->att.cth;
    R[0][0] = cth * cps;
    R[0][1] = sph * sth * cps - cph * sps;
    R[0][2] = cph * sth * cps + sph * sps;
    R[1][0] = cth * sps;
    R[1][1] = sph * sth * sps + cph * cps;
    R[1][2] = cph * sth * sps - sph * cps;
    R[2][0] = -sth;
    R[2][1] = sph * cth;
    R[2][2] = cph * cth;
}

/* R_nb' v: a NED vector in body axes */
TT_INLINE void ned_to_body(const veh_trig *tr, const double v[3], double b[3])
{
    double R[3][3];
    int q;
    rot_nb(tr, R);
    for (q = 0; q < 3; ++q) b[q] = R[0][q] * v[0] + R[1][q] * v[1] + R[2][q] * v[2];
}

/* drag (tt_vehicle.h): its force Fd and moment Md about the CG, body axes, at state x in the
 * wind w->wind_now */
TT_INLINE void drag_wrench(const tt_vehicle_params *p, const tt_vehicle_work *w, const double *x, const veh_trig *tr,
                        double Fd[3], double Md[3])
{
    const double *Om = x + 3;
    double va[3], u[3], speed, c;
    int i;
    va[0] = x[IV] - w->wind_now[0];
    va[1] = x[IV + 1] - w->wind_now[1];
    va[2] = x[IV + 2] - w->wind_now[2];
    ned_to_body(tr, va, u);
    speed = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    c = -0.5 * p->rho * speed;
    Fd[0] = c * p->cda[0] * u[0];
    Fd[1] = c * p->cda[1] * u[1];
    Fd[2] = c * p->cda[2] * u[2];
    Md[0] = Md[1] = Md[2] = 0.0;
    for (i = 0; i < p->n_rotors; ++i) {
        const double *r = p->pos[i];
        const double ca = tr->ca[i], sa = tr->sa[i], k = -p->k_h * fabs(x[IW + i]);
        const double a0 = ca * w->a0[i][0] + sa * w->b[i][0], a1 = ca * w->a0[i][1] + sa * w->b[i][1],
                     a2 = ca * w->a0[i][2] + sa * w->b[i][2];
        /* the hub's air velocity u + Omega x r_i, and its part across the axis */
        const double h0 = u[0] + Om[1] * r[2] - Om[2] * r[1], h1 = u[1] + Om[2] * r[0] - Om[0] * r[2],
                     h2 = u[2] + Om[0] * r[1] - Om[1] * r[0];
        const double ua = h0 * a0 + h1 * a1 + h2 * a2;
        const double D0 = k * (h0 - ua * a0), D1 = k * (h1 - ua * a1), D2 = k * (h2 - ua * a2);
        Fd[0] += D0;
        Fd[1] += D1;
        Fd[2] += D2;
        Md[0] += r[1] * D2 - r[2] * D1;
        Md[1] += r[2] * D0 - r[0] * D2;
        Md[2] += r[0] * D1 - r[1] * D0;
    }
}

/* the rotors' angular momentum's reaction on the body (tt_vehicle.h), from the actuator rates
 * of dx */
TT_INLINE void rotor_inertia_moment(const tt_vehicle_params *p, const tt_vehicle_work *w, const double *x,
                                 const veh_trig *tr, const double *dx, double Mr[3])
{
    const double *Om = x + 3;
    double h0 = 0.0, h1 = 0.0, h2 = 0.0, d0 = 0.0, d1 = 0.0, d2 = 0.0;
    int i;
    for (i = 0; i < p->n_rotors; ++i) {
        const double ca = tr->ca[i], sa = tr->sa[i], sj = p->spin[i] * p->J_r;
        const double *a0 = w->a0[i], *b = w->b[i];
        const double hw = sj * x[IW + i], hd = sj * dx[IW + i], ht = hw * dx[IA + i];
        const double a_0 = ca * a0[0] + sa * b[0], a_1 = ca * a0[1] + sa * b[1], a_2 = ca * a0[2] + sa * b[2];
        /* h += J_r s_i w_i a_i; hdot += J_r s_i (w_i_dot a_i + w_i alpha_i_dot (c b_i - s a0_i)) */
        h0 += hw * a_0;
        h1 += hw * a_1;
        h2 += hw * a_2;
        d0 += hd * a_0 + ht * (ca * b[0] - sa * a0[0]);
        d1 += hd * a_1 + ht * (ca * b[1] - sa * a0[1]);
        d2 += hd * a_2 + ht * (ca * b[2] - sa * a0[2]);
    }
    Mr[0] = -(d0 + Om[1] * h2 - Om[2] * h1);
    Mr[1] = -(d1 + Om[2] * h0 - Om[0] * h2);
    Mr[2] = -(d2 + Om[0] * h1 - Om[1] * h0);
}

/* the derivative, given the trig of its angles, the rotors' force F and moment M (wrench_fast)
 * and the actuators' aim */
TT_INLINE void vehicle_f(const tt_vehicle_params *p, const tt_vehicle_work *w, const tt_plant_exo *e, const double *x,
                      const veh_trig *tr, const double F[3], const double M[3], const veh_aim *a, double *dx)
{
    double R2[3], Fw[3], Mw[3];
    int i;

    for (i = 0; i < NR; ++i) {
        const double wc = a->wc[i];
        dx[IW + i] = a->motor[i] ? (wc - x[IW + i]) * (wc > x[IW + i] ? w->inv_tau_up : w->inv_tau_down) : 0.0;
        dx[IA + i] = a->servo[i] != 0.0 ? clip((a->target[i] - x[IA + i]) * w->inv_tau_servo, -a->rate[i], a->rate[i]) : 0.0;
    }
    dx[IS] = 0.0;
    if (p->battery) {
        veh_power b;
        battery_power(p, x, a->eta, &b);
        dx[IS] = -b.I / (3600.0 * p->capacity);
    }
    if (p->drag || p->rotor_inertia) { /* the air and the rotors' inertia, added where switched on */
        double Fd[3], Md[3];
        int q;
        for (q = 0; q < 3; ++q) {
            Fw[q] = F[q];
            Mw[q] = M[q];
        }
        if (p->drag) {
            drag_wrench(p, w, x, tr, Fd, Md);
            for (q = 0; q < 3; ++q) {
                Fw[q] += Fd[q];
                Mw[q] += Md[q];
            }
        }
        if (p->rotor_inertia) {
            rotor_inertia_moment(p, w, x, tr, dx, Md);
            for (q = 0; q < 3; ++q) Mw[q] += Md[q];
        }
        F = Fw;
        M = Mw;
    }

    tt_att_deriv(&p->att, w->Jinv, e, x, &tr->att, M, dx); /* (1)-(5) with tau = M */

    /* p_dot = v; v_dot = g e3 + R_nb F / m, R_nb = Rz(psi) Ry(theta) Rx(phi) */
    {
        const double Fm[3] = {F[0] * w->inv_mass, F[1] * w->inv_mass, F[2] * w->inv_mass};
        double R[3][3];
        rot_nb(tr, R);
        for (i = 0; i < 3; ++i) R2[i] = R[i][0] * Fm[0] + R[i][1] * Fm[1] + R[i][2] * Fm[2];
    }
    for (i = 0; i < 3; ++i) {
        dx[IP + i] = x[IV + i];
        dx[IV + i] = R2[i] + (i == 2 ? p->g : 0.0);
    }
}

/* apply the fault changes whose onset is at or before t (the start of a plant step) */
TT_INLINE void apply_faults(const tt_vehicle_params *p, tt_vehicle_work *w, double t, double *x)
{
    while (w->fault_k < p->n_faults && t >= p->fault_t[w->fault_k]) {
        int i;
        ++w->fault_k;
        for (i = 0; i < p->n_rotors; ++i) {
            double value;
            const int mode = servo_mode(p, w->fault_k, i, &value);
            if (!has_servo(p, i)) continue;
            if (mode == TT_SERVO_STUCK) {
                const int before = w->fault_k > 1 ? p->fault_servo[w->fault_k - 2][i] : TT_SERVO_HEALTHY;
                if (before != TT_SERVO_STUCK) w->stuck[i] = x[IA + i]; /* its angle at onset */
                x[IA + i] = w->stuck[i];
            } else if (mode == TT_SERVO_STUCK_AT) {
                w->stuck[i] = value;
                x[IA + i] = value;
            }
        }
    }
}

/* ---- the step as pieces: vehicle.c runs them for one world, the batch engine
 * (core/src/sim/batch_vehicle.c) for many side by side, with the very same operations ---- */

/* trig_stage by tt_shift_small alone, whatever the shift: *far |= 1 when a shift exceeds 2^-7 rad
 * (or is NaN), where trig_stage takes libm instead; a step with far set must be taken again with
 * far = NULL */
TT_INLINE void trig_stage_poly(const tt_vehicle_work *w, const double *x, const veh_trig *t0, const double *xs,
                               veh_trig *tr, double *far)
{
    double s0[3 + NR], c0[3 + NR], d[3 + NR], s[3 + NR], c[3 + NR];
    double f = *far;
    int i;
    trig_unpack(t0, s0, c0);
    for (i = 0; i < 3; ++i) d[i] = xs[i] - x[i];
    for (i = 0; i < NR; ++i) d[3 + i] = w->servo[i] ? xs[IA + i] - x[IA + i] : 0.0;
    for (i = 0; i < 3 + NR; ++i) {
        tt_shift_small(s0[i], c0[i], d[i], &s[i], &c[i]);
        f = !(fabs(d[i]) <= 0x1p-7) ? 1.0 : f;
    }
    *far = f;
    trig_pack(s, c, tr);
}

/* What a step holds from its start: the faults' effectiveness, the actuators' aim, the time-only
 * inputs at its start, middle and end, the trig and the rotors' wrench of its start state. */
typedef struct {
    const double *eta;
    veh_aim a;
    tt_plant_exo e0, mid, end;
    veh_trig t0;
    double F[3], M[3];
} veh_begin;

/* The start of plant step i (t = i h) from x under the input held: the ground's plane at step 0,
 * the fault changes due (which may move a stuck servo's angle in x), the aim, the time-only
 * inputs, the start state's trig and wrench (kept by the last step when it ended there). */
TT_INLINE void veh_step_begin(const tt_vehicle_params *p, tt_vehicle_work *w, long i, double h, const double *input,
                              double *x, veh_begin *s)
{
    int q;
    if (i == 0) w->ground_down = x[IP + 2] + p->ground_height;
    apply_faults(p, w, (double)i * h, x); /* faults in force at the start of the step hold over it */
    s->eta = fault_eta(p, w->fault_k);
    aim(p, w, input, s->eta, top_speed(p, x, s->eta), &s->a);
    s->e0 = w->att.exo;
    tt_plant_exo_seq_next(&p->att, &w->att.seq, &s->mid);
    tt_plant_exo_seq_next(&p->att, &w->att.seq, &s->end);
    if (end_holds(w, x)) { /* the last step ended here: its trig and wrench of x */
        end_load(w, &s->t0);
        for (q = 0; q < 3; ++q) {
            s->F[q] = w->end_F[q];
            s->M[q] = w->end_M[q];
        }
    } else {
        trig_libm(w, x, &s->t0);
        wrench_fast(p, w, x + IW, s->t0.sa, s->t0.ca, s->eta, s->F, s->M);
    }
}

/* The classic RK4 step of h [s] from x (overwritten) with what veh_step_begin found. far == NULL:
 * each stage's trig by trig_stage; otherwise by trig_stage_poly (see there). Reads of p: n_rotors,
 * k_f, att (J, lambda_coef, lambda_zeta, zeta_decay, zeta_gain), g, and with the flags drag,
 * rotor_inertia and battery their terms' params; of w: servo, a0, b, m0, m1, Jinv, inv_mass,
 * inv_tau_up, inv_tau_down, inv_tau_servo, wind_now. */
TT_INLINE void veh_rk4(const tt_vehicle_params *p, const tt_vehicle_work *w, const veh_begin *s, double h, double *x,
                       double *far)
{
    double k1[TT_VEHICLE_NX], k2[TT_VEHICLE_NX], k3[TT_VEHICLE_NX], k4[TT_VEHICLE_NX], xs[TT_VEHICLE_NX];
    double F[3], M[3];
    veh_trig ts;
    int q;
    vehicle_f(p, w, &s->e0, x, &s->t0, s->F, s->M, &s->a, k1);
    TT_UNROLL_NX
    for (q = 0; q < TT_VEHICLE_NX; ++q) xs[q] = x[q] + 0.5 * h * k1[q];
    if (far) trig_stage_poly(w, x, &s->t0, xs, &ts, far);
    else trig_stage(w, x, &s->t0, xs, &ts);
    wrench_fast(p, w, xs + IW, ts.sa, ts.ca, s->eta, F, M);
    vehicle_f(p, w, &s->mid, xs, &ts, F, M, &s->a, k2);
    TT_UNROLL_NX
    for (q = 0; q < TT_VEHICLE_NX; ++q) xs[q] = x[q] + 0.5 * h * k2[q];
    if (far) trig_stage_poly(w, x, &s->t0, xs, &ts, far);
    else trig_stage(w, x, &s->t0, xs, &ts);
    wrench_fast(p, w, xs + IW, ts.sa, ts.ca, s->eta, F, M);
    vehicle_f(p, w, &s->mid, xs, &ts, F, M, &s->a, k3);
    TT_UNROLL_NX
    for (q = 0; q < TT_VEHICLE_NX; ++q) xs[q] = x[q] + h * k3[q];
    if (far) trig_stage_poly(w, x, &s->t0, xs, &ts, far);
    else trig_stage(w, x, &s->t0, xs, &ts);
    wrench_fast(p, w, xs + IW, ts.sa, ts.ca, s->eta, F, M);
    vehicle_f(p, w, &s->end, xs, &ts, F, M, &s->a, k4);
    TT_UNROLL_NX
    for (q = 0; q < TT_VEHICLE_NX; ++q) x[q] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q]);
}

/* The end of a step at x: the time-only inputs move on, a non-finite state stops
 * (TT_ERR_PLANT_NONFINITE), the wind moves on, the end state's trig and wrench are kept, the
 * ground ends the run (TT_STOP_LANDED, TT_STOP_CRASHED). */
TT_INLINE tt_status veh_step_end(const tt_vehicle_params *p, tt_vehicle_work *w, const veh_begin *s, const double *x)
{
    double F[3], M[3];
    veh_trig ts;
    w->att.exo = s->end;
    w->end_valid = 0;
    if (!finite_n(x, TT_VEHICLE_NX)) return TT_ERR_PLANT_NONFINITE;
    if (p->drag) { /* the wind of the next step, in force at the state it starts from */
        tt_wind_advance(&p->wind, &w->wind);
        tt_wind_now(&p->wind, &w->wind, w->wind_now);
    }
    /* the trig and wrench of the end state, which the record, the truth and the next step read */
    trig_libm(w, x, &ts);
    wrench_fast(p, w, x + IW, ts.sa, ts.ca, s->eta, F, M);
    end_store(w, x, &ts, F, M);
    if (p->ground && x[IP + 2] >= w->ground_down) { /* touchdown: slow and level, or not */
        const double speed = sqrt(dot3(x + IV, x + IV)), tilt = acos(clip(cos(x[0]) * cos(x[1]), -1.0, 1.0));
        return speed <= p->land_speed && tilt <= p->land_tilt ? TT_STOP_LANDED : TT_STOP_CRASHED;
    }
    return TT_OK;
}

#endif /* TILTRI_VEHICLE_INTERNAL_H */

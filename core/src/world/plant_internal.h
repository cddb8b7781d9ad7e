/* plant_internal.h - the attitude dynamics (1)-(5) as pieces, shared by the plants of the core
 * (plant.c, vehicle.c) so that the rotor-level vehicle integrates its attitude block with the
 * very operations of the paper's plant. Not part of the public API. */
#ifndef TILTRI_PLANT_INTERNAL_H
#define TILTRI_PLANT_INTERNAL_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "tiltri/world/tt_plant.h"

#ifndef TT_INLINE /* the batch engine (core/src/sim/batch.c) makes the pieces always_inline */
#define TT_INLINE static inline
#endif

/* sin and cos of roll and pitch: the only transcendental functions of the attitude state. */
typedef struct {
    double sphi, cphi, sth, cth;
} att_trig;

/* The pieces are inline: the vehicle's RK4 (vehicle.c) runs them in its own stages, with the
 * very operations of the paper's plant. */

/* trig of the attitude block x[0..1] by libm (from local copies of the angles, so that each
 * pair is one sincos: a store through tr might otherwise alias x) */
TT_INLINE void tt_att_trig(const double x[TT_PLANT_NX], att_trig *tr)
{
    const double phi = x[0], theta = x[1];
    const double sphi = sin(phi), cphi = cos(phi), sth = sin(theta), cth = cos(theta);
    tr->sphi = sphi;
    tr->cphi = cphi;
    tr->sth = sth;
    tr->cth = cth;
}

/* 1 when a[i] and b[i] are the same bits for every i < n (a zero's sign included): whether trig
 * kept at the angles b may stand for that of the angles a */
TT_INLINE int tt_same_bits(const double *a, const double *b, int n)
{
    int i, same = 1;
    for (i = 0; i < n; ++i) {
        uint64_t ua, ub;
        memcpy(&ua, &a[i], sizeof ua);
        memcpy(&ub, &b[i], sizeof ub);
        same &= ua == ub;
    }
    return same;
}

/* sin, cos of a + d from s = sin a, c = cos a for |d| <= 2^-7, by the addition formulas with
 * Taylor polynomials of sin d (to d^5) and cos d (to d^6): the first omitted terms,
 * d^7/5040 <= 4.5e-17 |d| and d^8/40320 <= 1.4e-21, are under half an ulp */
TT_INLINE void tt_shift_small(double s, double c, double d, double *s_out, double *c_out)
{
    const double d2 = d * d;
    const double sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0)));
    const double cd = 1.0 - d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)));
    *s_out = s * cd + c * sd;
    *c_out = c * cd - s * sd;
}

/* sin, cos of a + d from s = sin a, c = cos a: tt_shift_small for |d| <= 2^-7 (every RK4 stage
 * of an attitude loop: d = stage fraction * h * angle rate), otherwise from libm at a + d. */
TT_INLINE void tt_shift_trig(double s, double c, double a_plus_d, double d, double *s_out, double *c_out)
{
    if (fabs(d) <= 0x1p-7) {
        tt_shift_small(s, c, d, s_out, c_out);
    } else {
        *s_out = sin(a_plus_d);
        *c_out = cos(a_plus_d);
    }
}

/* trig of a stage state xs from the trig t0 of the step's start state x */
TT_INLINE void tt_att_trig_stage(const double x[TT_PLANT_NX], const att_trig *t0, const double xs[TT_PLANT_NX],
                                     att_trig *tr)
{
    tt_shift_trig(t0->sphi, t0->cphi, xs[0], xs[0] - x[0], &tr->sphi, &tr->cphi);
    tt_shift_trig(t0->sth, t0->cth, xs[1], xs[1] - x[1], &tr->sth, &tr->cth);
}

/* d/dt of the attitude block [Z, Omega, zeta] under the body torque tau [N m], (1)-(5), (67)-(68) */
TT_INLINE void tt_att_deriv(const tt_plant_params *p, const double Jinv[3], const tt_plant_exo *e,
                                const double x[TT_PLANT_NX], const att_trig *tr, const double tau[3],
                                double dx[TT_PLANT_NX])
{
    const double *Z = x, *W = x + 3, zeta = x[6];
    const double sphi = tr->sphi, cphi = tr->cphi, sth = tr->sth, cth = tr->cth;
    const double secth = 1.0 / cth, tth = sth * secth;
    double JW[3], cross[3], rho = 0;
    int i;

    /* (1)-(2): Z_dot = R^-1 Omega */
    dx[0] = W[0] + sphi * tth * W[1] + cphi * tth * W[2];
    dx[1] = cphi * W[1] - sphi * W[2];
    dx[2] = (sphi * W[1] + cphi * W[2]) * secth;

    for (i = 0; i < 3; ++i) JW[i] = p->J[i] * W[i];
    cross[0] = W[1] * JW[2] - W[2] * JW[1];
    cross[1] = W[2] * JW[0] - W[0] * JW[2];
    cross[2] = W[0] * JW[1] - W[1] * JW[0];

    for (i = 0; i < 3; ++i) {
        const double lam = -p->lambda_coef * Z[i] * e->sin_lambda + p->lambda_zeta * zeta * (Z[i] + W[i]); /* (67) */
        dx[3 + i] = (tau[i] + lam - e->d_tau[i] - cross[i]) * Jinv[i];                       /* (3) */
        rho += Z[i] * Z[i] + W[i] * W[i];
    }
    dx[6] = -p->zeta_decay * zeta + p->zeta_gain * rho + e->zeta_forcing; /* docs/model.md V */
}

/* ---- the torque-level plant's step as pieces: plant.c runs them for one world, the batch engine
 * (core/src/sim/batch.c) for many side by side, with the very same operations ---- */

/* trig of a stage state xs from the trig t0 of the step's start state x by tt_shift_small alone,
 * whatever the shift: *far |= 1 when a shift exceeds 2^-7 rad (or is NaN), where tt_att_trig_stage
 * takes libm instead; a step with far set must be taken again by tt_att_rk4 with far = NULL */
TT_INLINE void tt_att_trig_stage_poly(const double x[TT_PLANT_NX], const att_trig *t0, const double xs[TT_PLANT_NX],
                                          att_trig *tr, int *far)
{
    const double d0 = xs[0] - x[0], d1 = xs[1] - x[1];
    *far |= !(fabs(d0) <= 0x1p-7) | !(fabs(d1) <= 0x1p-7);
    tt_shift_small(t0->sphi, t0->cphi, d0, &tr->sphi, &tr->cphi);
    tt_shift_small(t0->sth, t0->cth, d1, &tr->sth, &tr->cth);
}

/* the actuator side of (3): tau = K_u u + tau_f, with the faults in force over the step */
TT_INLINE void tt_att_tau(const double K_u[3], const double tau_f[3], const double u[3], double tau[3])
{
    int i;
    for (i = 0; i < 3; ++i) tau[i] = K_u[i] * u[i] + tau_f[i]; /* (3) */
}

/* One classic RK4 step of h [s] of (1)-(5) under the torque tau held, from x (overwritten) with t0
 * the trig of x and e0, em, e1 the time-only inputs at t, t + h/2, t + h. far == NULL: each
 * stage's trig by tt_att_trig_stage; otherwise by tt_att_trig_stage_poly (see there). */
TT_INLINE void tt_att_rk4(const tt_plant_params *p, const double Jinv[3], const double tau[3], double h,
                              const tt_plant_exo *e0, const tt_plant_exo *em, const tt_plant_exo *e1,
                              const att_trig *t0_in, double x[TT_PLANT_NX], int *far)
{
    const att_trig t0 = *t0_in;
    double k1[TT_PLANT_NX], k2[TT_PLANT_NX], k3[TT_PLANT_NX], k4[TT_PLANT_NX], xs[TT_PLANT_NX];
    att_trig ts;
    int i;

    tt_att_deriv(p, Jinv, e0, x, &t0, tau, k1);
    for (i = 0; i < TT_PLANT_NX; ++i) xs[i] = x[i] + 0.5 * h * k1[i];
    if (far) tt_att_trig_stage_poly(x, &t0, xs, &ts, far);
    else tt_att_trig_stage(x, &t0, xs, &ts);
    tt_att_deriv(p, Jinv, em, xs, &ts, tau, k2);
    for (i = 0; i < TT_PLANT_NX; ++i) xs[i] = x[i] + 0.5 * h * k2[i];
    if (far) tt_att_trig_stage_poly(x, &t0, xs, &ts, far);
    else tt_att_trig_stage(x, &t0, xs, &ts);
    tt_att_deriv(p, Jinv, em, xs, &ts, tau, k3);
    for (i = 0; i < TT_PLANT_NX; ++i) xs[i] = x[i] + h * k3[i];
    if (far) tt_att_trig_stage_poly(x, &t0, xs, &ts, far);
    else tt_att_trig_stage(x, &t0, xs, &ts);
    tt_att_deriv(p, Jinv, e1, xs, &ts, tau, k4);
    for (i = 0; i < TT_PLANT_NX; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* The torque-level plant's step (tt_attitude_model, plant.c) as its start, the RK4 between and its
 * end, so that the gym environment's lanes (core/src/sim/batch.c) run it for many worlds side by
 * side with the very same operations. What step i holds from its start: the time-only inputs at
 * its middle and end, the trig of its start state, the faults in force at t = i h. */
typedef struct {
    tt_plant_exo mid, end;
    att_trig t0;
    const double *K_u, *tau_f;
} att_begin;

/* the kept trig of the work when it was computed at the roll and pitch of x, bit for bit (a state
 * changed since, or a -0 for a +0, is not matched) */
TT_INLINE int tt_att_kept_trig(const tt_attitude_work *w, const double *x, att_trig *tr)
{
    if (!w->trig_ok || !tt_same_bits(x, w->trig_at, 2)) return 0;
    tr->sphi = w->trig[0];
    tr->cphi = w->trig[1];
    tr->sth = w->trig[2];
    tr->cth = w->trig[3];
    return 1;
}

/* the start of step i (t = i h) from x: the time-only inputs move on two stage times, the start
 * state's trig (kept by the last step when it ended there), the faults (tt_plant_faults) */
TT_INLINE void tt_att_step_begin(const tt_plant_params *p, tt_attitude_work *w, long i, double h, const double *x,
                                 att_begin *s)
{
    tt_plant_exo_seq_next(p, &w->seq, &s->mid);
    tt_plant_exo_seq_next(p, &w->seq, &s->end);
    if (!tt_att_kept_trig(w, x, &s->t0)) tt_att_trig(x, &s->t0);
    tt_plant_faults(p, (double)i * h, &s->K_u, &s->tau_f); /* in force at the start of the step, held over it */
}

/* the end of the step at x: the time-only inputs at its end are the next one's start, a
 * non-finite state is TT_ERR_PLANT_NONFINITE, else the end state's trig is kept (for the truth and
 * the next step) */
TT_INLINE tt_status tt_att_step_end(tt_attitude_work *w, const att_begin *s, const double *x)
{
    att_trig t1;
    int q, finite = 1;
    w->exo = s->end;
    w->trig_ok = 0;
    for (q = 0; q < TT_PLANT_NX; ++q) finite &= isfinite(x[q]) != 0;
    if (!finite) return TT_ERR_PLANT_NONFINITE;
    tt_att_trig(x, &t1);
    w->trig_at[0] = x[0];
    w->trig_at[1] = x[1];
    w->trig[0] = t1.sphi;
    w->trig[1] = t1.cphi;
    w->trig[2] = t1.sth;
    w->trig[3] = t1.cth;
    w->trig_ok = 1;
    return TT_OK;
}

/* One sinusoid of tt_plant_exo_seq one grid step on, between anchors: Reinsch's form or the plain
 * one (tt_plant.h) */
TT_INLINE void tt_exo_recur(int reinsch, double coef, double *cur, double *aux)
{
    if (reinsch) {
        *aux -= coef * *cur; /* d_{k+1} = d_k - 4 sin^2(theta/2) s_k */
        *cur += *aux;        /* s_{k+1} = s_k + d_{k+1} */
    } else {
        const double next = coef * *cur - *aux; /* 2 cos(theta) s_k - s_{k-1} */
        *aux = *cur;
        *cur = next;
    }
}

/* the time-only inputs from the five sines val = sin(dist_freq_i t + dist_phase_i) (3),
 * sin(lambda_freq t), sin(zeta_forcing_freq t) */
TT_INLINE void tt_exo_from_sines(const tt_plant_params *p, const double val[5], tt_plant_exo *e)
{
    int i;
    for (i = 0; i < 3; ++i) e->d_tau[i] = p->dist_offset[i] + p->dist_amp[i] * val[i]; /* (68) */
    e->sin_lambda = val[3];                                                            /* (67) */
    e->zeta_forcing = p->zeta_forcing_amp * val[4];                                    /* docs/model.md V */
}

#endif /* TILTRI_PLANT_INTERNAL_H */

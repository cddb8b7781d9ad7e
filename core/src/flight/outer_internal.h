/* outer_internal.h - the outer loop of tt_outer.h and the torque limit as inline bodies, shared by
 * outer.c and the laws (one world at a time) and the batch engine (core/src/sim/batch.c, many
 * worlds side by side in SIMD lanes), so that both run the very same operations. Not part of the
 * public API.
 *
 * The batch engine defines TT_BATCH_BUILD, TT_INLINE (always_inline) and TT_NODE_UNROLL (a full
 * unroll of the loops over the RBF nodes) before including. Without them (the one-world build, the
 * flight controller's) the laws' bodies call the out-of-line tt_inputs_check, tt_outer_eval (which
 * takes its own trig) and tt_saturate of outer.c, as they did before these bodies were shared: the
 * same operations, and no code of outer.c repeated in each law's object. */
#ifndef TILTRI_OUTER_INTERNAL_H
#define TILTRI_OUTER_INTERNAL_H

#include "tiltri/flight/tt_outer.h"

#ifndef TT_INLINE
#define TT_INLINE static inline
#endif

/* sin and cos of roll and pitch of the measured attitude: the only libm calls of the outer loop */
typedef struct {
    tt_real sphi, cphi, sth, cth;
} tt_outer_trig;

TT_INLINE void tt_outer_trig_of(const tt_real Z[3], tt_outer_trig *tr)
{
    const tt_real phi = Z[0], theta = Z[1]; /* local copies: each pair is one sincos */
    const tt_real sphi = tt_sin(phi), cphi = tt_cos(phi), sth = tt_sin(theta), cth = tt_cos(theta);
    tr->sphi = sphi;
    tr->cphi = cphi;
    tr->sth = sth;
    tr->cth = cth;
}

/* tt_inputs_check */
TT_INLINE tt_status tt_inputs_check_inline(const tt_meas *m, const tt_ref *ref, tt_real dt)
{
    if (!(dt > 0) || !tt_isfinite(dt)) return TT_ERR_DT;
    if (!tt_all_finite(m->Z, 3) || !tt_all_finite(m->Omega, 3) || !tt_all_finite(ref->yd, 3)
        || !tt_all_finite(ref->yd_dot, 3) || !tt_all_finite(ref->yd_ddot, 3))
        return TT_ERR_INPUT_NONFINITE;
    return TT_OK;
}

/* tt_outer_eval with the trig of m->Z given */
TT_INLINE tt_status tt_outer_eval_trig(const tt_outer_params *p, const tt_real e0[3], const tt_meas *m,
                                       const tt_ref *ref, const tt_outer_trig *tr, tt_outer_terms *o)
{
    const tt_real *Z = m->Z, *W = m->Omega;
    const tt_real sphi = tr->sphi, cphi = tr->cphi, sth = tr->sth, cth = tr->cth;
    tt_real tth, secth, Zdot[3], w[3], wdot[3], x2c[3], JW[3];
    int i;

    if (tt_fabs(cth) < TT_GIMBAL_COS_MIN) return TT_ERR_SINGULAR;
    secth = TT_R(1.0) / cth;
    tth = sth * secth;

    /* (5): Z_dot = R^-1 Omega, closed form of the inverse of (2) */
    Zdot[0] = W[0] + sphi * tth * W[1] + cphi * tth * W[2];
    Zdot[1] = cphi * W[1] - sphi * W[2];
    Zdot[2] = (sphi * W[1] + cphi * W[2]) * secth;

    for (i = 0; i < 3; ++i) {
        o->e1[i] = Z[i] - ref->yd[i];                                   /* (11) */
        w[i] = -p->k0[i] * e0[i] - p->k1[i] * o->e1[i] + ref->yd_dot[i]; /* (13) bracket */
        /* d/dt of the bracket: e0_dot = e1, e1_dot = Z_dot - yd_dot (12) */
        wdot[i] = -p->k0[i] * o->e1[i] - p->k1[i] * (Zdot[i] - ref->yd_dot[i]) + ref->yd_ddot[i];
    }

    /* (13): x2c = R(Z) w with R of (2) */
    x2c[0] = w[0] - sth * w[2];
    x2c[1] = cphi * w[1] + cth * sphi * w[2];
    x2c[2] = -sphi * w[1] + cth * cphi * w[2];

    /* x2c_dot = R_dot w + R w_dot, R_dot = dR/dphi phi_dot + dR/dtheta theta_dot
     * (docs/model.md V: exact chain rule, no numerical differentiation) */
    {
        const tt_real pd = Zdot[0], td = Zdot[1];
        o->x2c_dot[0] = -cth * td * w[2] + (wdot[0] - sth * wdot[2]);
        o->x2c_dot[1] = -sphi * pd * w[1] + (cth * cphi * pd - sth * sphi * td) * w[2]
                        + (cphi * wdot[1] + cth * sphi * wdot[2]);
        o->x2c_dot[2] = -cphi * pd * w[1] + (-cth * sphi * pd - sth * cphi * td) * w[2]
                        + (-sphi * wdot[1] + cth * cphi * wdot[2]);
    }

    for (i = 0; i < 3; ++i) {
        o->e2[i] = W[i] - x2c[i];
        JW[i] = p->J[i] * W[i];
        o->g[i] = TT_R(1.0) / p->J[i]; /* (4): g = J^-1 */
    }

    /* (4): f = -J^-1 (Omega x J Omega) */
    o->f[0] = -(W[1] * JW[2] - W[2] * JW[1]) * o->g[0];
    o->f[1] = -(W[2] * JW[0] - W[0] * JW[2]) * o->g[1];
    o->f[2] = -(W[0] * JW[1] - W[1] * JW[0]) * o->g[2];

    /* docs/model.md D2: the cross term of (37) is cancelled by R^-T e1 = (R^-1)^T e1 */
    o->RinvT_e1[0] = o->e1[0];
    o->RinvT_e1[1] = sphi * tth * o->e1[0] + cphi * o->e1[1] + sphi * secth * o->e1[2];
    o->RinvT_e1[2] = cphi * tth * o->e1[0] - sphi * o->e1[1] + cphi * secth * o->e1[2];
    return TT_OK;
}

/* tt_saturate */
TT_INLINE int tt_saturate_inline(const tt_outer_params *p, tt_real u[3], int sat[3])
{
    int i, any = 0;
    for (i = 0; i < 3; ++i) { /* as selects, not branches: the batch engine vectorises it */
        const tt_real m = p->u_max[i];
        const int hi = m > 0 && u[i] > m, lo = m > 0 && u[i] < -m; /* never both: -m < 0 < m */
        u[i] = hi ? m : lo ? -m : u[i];
        sat[i] = hi - lo;
        any |= hi | lo;
    }
    return any;
}

/* What the laws' bodies call: inline pieces in the batch engine, outer.c's functions otherwise
 * (tr, the trig of m->Z, is then not read: tt_outer_eval takes its own). */
#ifdef TT_BATCH_BUILD
#define TT_INPUTS_CHECK(m, ref, dt) tt_inputs_check_inline(m, ref, dt)
#define TT_OUTER_EVAL(p, e0, m, ref, tr, o) tt_outer_eval_trig(p, e0, m, ref, tr, o)
#define TT_SATURATE(p, u, sat) tt_saturate_inline(p, u, sat)
#else
#define TT_INPUTS_CHECK(m, ref, dt) tt_inputs_check(m, ref, dt)
#define TT_OUTER_EVAL(p, e0, m, ref, tr, o) ((void)(tr), tt_outer_eval(p, e0, m, ref, o))
#define TT_SATURATE(p, u, sat) tt_saturate(p, u, sat)
#endif

#endif /* TILTRI_OUTER_INTERNAL_H */

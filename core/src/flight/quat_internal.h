/* quat_internal.h - the quaternion operations of the navigation filter (tt_eskf.h's conventions:
 * q = [w, x, y, z] Hamilton, scalar first, body FRD to NED), as inline bodies shared by eskf.c and
 * the flight stack's glue that propagates the law's attitude between filter steps
 * (core/src/sim/vehicle_fcs.c), so that both run the very same operations. Not part of the public
 * API. They are static, not inline, so that the compiler inlines them where it did when they were
 * eskf.c's own (declared inline, the Cortex-M7 object of eskf.c grew by 608 B); an includer uses
 * all of them (an unused one is a -Wunused-function warning, an error in the core's build). */
#ifndef TILTRI_QUAT_INTERNAL_H
#define TILTRI_QUAT_INTERNAL_H

#include <math.h>

#include "tiltri/tt_config.h"

#ifdef TT_SINGLE_PRECISION
#define tt_q_atan2 atan2f
#define TT_Q_SMALL_ANGLE TT_R(1e-5) /* below it q{theta} = [1, theta/2]: equal to the closed form to the last bit */
#else
#define tt_q_atan2 atan2
#define TT_Q_SMALL_ANGLE TT_R(1e-10)
#endif

/* c = a (x) b, Hamilton */
static void tt_q_mul(const tt_real a[4], const tt_real b[4], tt_real c[4])
{
    c[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    c[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    c[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    c[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

/* q{theta} of a rotation vector theta [rad], Sola (101) */
static void tt_q_exp(const tt_real th[3], tt_real q[4])
{
    const tt_real a = tt_sqrt(th[0] * th[0] + th[1] * th[1] + th[2] * th[2]);
    tt_real k;
    if (a < TT_Q_SMALL_ANGLE) {
        q[0] = 1;
        k = TT_R(0.5);
    } else {
        q[0] = tt_cos(TT_R(0.5) * a);
        k = tt_sin(TT_R(0.5) * a) / a;
    }
    q[1] = k * th[0];
    q[2] = k * th[1];
    q[3] = k * th[2];
}

static void tt_q_normalize(tt_real q[4])
{
    const tt_real n = tt_sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    int i;
    for (i = 0; i < 4; ++i) q[i] /= n;
}

/* R(q), body to NED */
static void tt_q_rot(const tt_real q[4], tt_real R[3][3])
{
    const tt_real w = q[0], x = q[1], y = q[2], z = q[3];
    R[0][0] = 1 - 2 * (y * y + z * z);
    R[0][1] = 2 * (x * y - w * z);
    R[0][2] = 2 * (x * z + w * y);
    R[1][0] = 2 * (x * y + w * z);
    R[1][1] = 1 - 2 * (x * x + z * z);
    R[1][2] = 2 * (y * z - w * x);
    R[2][0] = 2 * (x * z - w * y);
    R[2][1] = 2 * (y * z + w * x);
    R[2][2] = 1 - 2 * (x * x + y * y);
}

/* ZYX Euler angles Z = [phi, theta, psi] of q (tt_eskf.h) */
static void tt_q_euler(const tt_real q[4], tt_real Z[3])
{
    const tt_real w = q[0], x = q[1], y = q[2], z = q[3];
    const tt_real r11 = 1 - 2 * (y * y + z * z), r21 = 2 * (x * y + w * z);
    Z[0] = tt_q_atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
    Z[1] = tt_q_atan2(-2 * (x * z - w * y), tt_sqrt(r11 * r11 + r21 * r21));
    Z[2] = tt_q_atan2(r21, r11);
}

#endif /* TILTRI_QUAT_INTERNAL_H */

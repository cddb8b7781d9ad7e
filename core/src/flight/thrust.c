/* thrust.c - collective thrust command (tt_thrust.h). */
#include "tiltri/flight/tt_thrust.h"

#include "tiltri/flight/tt_outer.h"

tt_status tt_thrust_check(const tt_thrust_params *p, const char **field)
{
    if (!p) return TT_ERR_NULL;
    if (!(p->mass > 0) || !tt_isfinite(p->mass)) return tt_reject(field, "mass");
    if (!(p->g > 0) || !tt_isfinite(p->g)) return tt_reject(field, "g");
    if (!(p->kp >= 0) || !tt_isfinite(p->kp)) return tt_reject(field, "kp");
    if (!(p->kd >= 0) || !tt_isfinite(p->kd)) return tt_reject(field, "kd");
    if (!tt_isfinite(p->z_ref)) return tt_reject(field, "z_ref");
    if (!(p->cos_min > 0 && p->cos_min <= 1)) return tt_reject(field, "cos_min");
    return TT_OK;
}

tt_status tt_thrust_cmd(const tt_thrust_params *p, const tt_real Z[3], tt_real z, tt_real v_z, tt_real *T)
{
    tt_real c, t;
    if (!p || !Z || !T) return TT_ERR_NULL;
    if (!tt_all_finite(Z, 3) || !tt_isfinite(z) || !tt_isfinite(v_z)) return TT_ERR_INPUT_NONFINITE;
    c = tt_cos(Z[0]) * tt_cos(Z[1]);
    if (c < p->cos_min) c = p->cos_min;
    t = p->mass * (p->g + p->kp * (z - p->z_ref) + p->kd * v_z) / c;
    if (!tt_isfinite(t)) return TT_ERR_OUTPUT_NONFINITE;
    *T = t;
    return TT_OK;
}

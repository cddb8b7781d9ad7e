/*
 * outer.c - attitude loop of Chao et al. (2024), eqs (11)-(14), shared by
 * RASTC, RASTC without CUC and the SMC baseline.
 */
#include "tiltri/flight/tt_outer.h"
#include "outer_internal.h"

/* One row per tt_status, indexed by its code: the enum's name and what it means. */
static const struct {
    const char *name;
    const char *text;
} status_table[TT_STATUS_COUNT] = {
    {"TT_OK", "ok"},
    {"TT_ERR_NULL", "null pointer"},
    {"TT_ERR_PARAM", "invalid parameter"},
    {"TT_ERR_DT", "invalid time step"},
    {"TT_ERR_INPUT_NONFINITE", "non-finite measurement or reference"},
    {"TT_ERR_SINGULAR", "attitude at gimbal lock"},
    {"TT_ERR_OUTPUT_NONFINITE", "non-finite control output"},
    {"TT_ERR_PLANT_NONFINITE", "non-finite plant state"},
    {"TT_ERR_CALLBACK", "external controller failed"},
    {"TT_ERR_ENVELOPE", "attitude left its envelope"},
    {"TT_STOP_LANDED", "landed"},
    {"TT_STOP_CRASHED", "crashed into the ground"},
};

const char *tt_status_str(int status)
{
    return status >= 0 && status < TT_STATUS_COUNT ? status_table[status].text : "unknown status";
}

const char *tt_status_name(int status)
{
    return status >= 0 && status < TT_STATUS_COUNT ? status_table[status].name : 0;
}

int tt_positive3(const tt_real v[3])
{
    return tt_all_finite(v, 3) && v[0] > 0 && v[1] > 0 && v[2] > 0;
}

tt_status tt_reject(const char **field, const char *name)
{
    if (field) *field = name;
    return TT_ERR_PARAM;
}

tt_status tt_outer_params_check(const tt_outer_params *p, const char **field)
{
    if (!p) return TT_ERR_NULL;
    if (!tt_positive3(p->J)) return tt_reject(field, "outer.J");
    if (!tt_positive3(p->k0)) return tt_reject(field, "outer.k0");
    if (!tt_positive3(p->k1)) return tt_reject(field, "outer.k1");
    if (!tt_positive3(p->k2)) return tt_reject(field, "outer.k2");
    if (!tt_all_finite(p->u_max, 3) || p->u_max[0] < 0 || p->u_max[1] < 0 || p->u_max[2] < 0)
        return tt_reject(field, "outer.u_max");
    if (p->anti_windup != 0 && p->anti_windup != 1) return tt_reject(field, "outer.anti_windup");
    return TT_OK;
}

tt_status tt_inputs_check(const tt_meas *m, const tt_ref *ref, tt_real dt)
{
    return tt_inputs_check_inline(m, ref, dt);
}

int tt_saturate(const tt_outer_params *p, tt_real u[3], int sat[3])
{
    return tt_saturate_inline(p, u, sat);
}

tt_status tt_outer_eval(const tt_outer_params *p, const tt_real e0[3], const tt_meas *m,
                        const tt_ref *ref, tt_outer_terms *o)
{
    tt_outer_trig tr;
    tt_outer_trig_of(m->Z, &tr);
    return tt_outer_eval_trig(p, e0, m, ref, &tr, o);
}

/*
 * tt_smc.h - the paper's "traditional SMC" baseline (docs/model.md, "Values the paper leaves open"):
 * same x2c and e2 as RASTC, sliding variable s = e2,
 *   u = J (x2c_dot - f - k2 e2 - R^-T e1 - eta sign(e2)),  sign(0) = 0.
 */
#ifndef TILTRI_TT_SMC_H
#define TILTRI_TT_SMC_H

#include "tiltri/tt_params.h"
#include "tiltri/flight/tt_outer.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_TABLE_tt_smc_params(PARAM, MEMBER)                                                              \
    MEMBER(S, tt_outer_params, outer, 1, 1, "", "J, k0, k1, k2")                                           \
    PARAM(V, tt_real, eta, 3, 1, "rad/s^2", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "control.smc.switching_gain_rad_s2",  \
      "switching gain per axis, > 0")
TT_STRUCT(tt_smc_params);

#define TT_TABLE_tt_smc_state(PARAM, MEMBER)                      \
    MEMBER(V, tt_real, e0, 3, 1, "rad s", "integral of e1")       \
    MEMBER(V, tt_real, u_last, 3, 1, "N m", "last valid torque")
TT_STRUCT(tt_smc_state);

/* Validate params: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member. */
tt_status tt_smc_check(const tt_smc_params *p, const char **field);
tt_status tt_smc_init(const tt_smc_params *p, tt_smc_state *s);
void tt_smc_reset(const tt_smc_params *p, tt_smc_state *s);
/* One sample; e0 advanced by one Euler step of dt [s]. On error: state untouched, last torque held. */
tt_status tt_smc_step(const tt_smc_params *p, tt_smc_state *s, const tt_meas *m, const tt_ref *ref,
                      tt_real dt, tt_output *out);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_SMC_H */

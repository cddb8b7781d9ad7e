/*
 * tt_thrust.h - the collective thrust command of a multirotor's attitude flight (flight software):
 * hover feed-forward with the model mass, tilted by the attitude, plus an altitude PD,
 *
 *   T = m (g + kp (z - z_ref) + kd v_z) / max(cos(phi) cos(theta), cos_min)
 *
 * with z the NED down position [m] and v_z its rate [m/s] (positive down: below the reference or
 * sinking asks for more thrust). The attitude law supplies the torque; together they form the
 * demand [T; tau] of the allocator (tt_alloc.h).
 */
#ifndef TILTRI_TT_THRUST_H
#define TILTRI_TT_THRUST_H

#include "tiltri/tt_params.h"
#include "tiltri/tt_config.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_TABLE_tt_thrust_params(PARAM, MEMBER)                                                         \
    PARAM(S, tt_real, mass, 1, 1, "kg", (2.5), 0, TT_INF, TT_OPEN, "control.model_mass_kg",              \
      "model mass; defaults to vehicle.mass_kg")                                                         \
    PARAM(S, tt_real, g, 1, 1, "m/s^2", (9.80665), 0, TT_INF, TT_OPEN, "", "gravity: standard gravity")  \
    PARAM(S, tt_real, kp, 1, 1, "1/s^2", (4), 0, TT_INF, TT_HI_OPEN, "vehicle.altitude.kp_1_s2",         \
      "altitude gain, >= 0")                                                                             \
    PARAM(S, tt_real, kd, 1, 1, "1/s", (4), 0, TT_INF, TT_HI_OPEN, "vehicle.altitude.kd_1_s",            \
      "vertical-rate gain, >= 0")                                                                        \
    PARAM(S, tt_real, z_ref, 1, 1, "m", (0), -TT_INF, TT_INF, TT_OPEN, "",                               \
      "NED down position to hold: vehicle.initial_position_m[2]")                                        \
    PARAM(S, tt_real, cos_min, 1, 1, "-", (0.2), 0, 1, TT_LO_OPEN, "",                                   \
      "floor of cos(phi) cos(theta) in the tilt term")
TT_STRUCT(tt_thrust_params);

/* Validate: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member. */
tt_status tt_thrust_check(const tt_thrust_params *p, const char **field);

/* The thrust command [N] at attitude Z [rad] (roll and pitch used), down position z [m] and
 * down velocity v_z [m/s]; TT_ERR_INPUT_NONFINITE (and *T untouched) for NaN/Inf input. */
tt_status tt_thrust_cmd(const tt_thrust_params *p, const tt_real Z[3], tt_real z, tt_real v_z, tt_real *T);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_THRUST_H */

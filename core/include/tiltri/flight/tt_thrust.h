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

#include "tiltri/tt_config.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    tt_real mass;    /* model mass, > 0                                  [kg]     */
    tt_real g;       /* gravity, > 0                                     [m/s^2]  */
    tt_real kp;      /* altitude gain, >= 0                              [1/s^2]  */
    tt_real kd;      /* vertical-rate gain, >= 0                         [1/s]    */
    tt_real z_ref;   /* NED down position to hold                        [m]      */
    tt_real cos_min; /* floor of cos(phi) cos(theta) in the tilt term, in (0, 1] [-] */
} tt_thrust_params;

/* Validate: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member. */
tt_status tt_thrust_check(const tt_thrust_params *p, const char **field);

/* The thrust command [N] at attitude Z [rad] (roll and pitch used), down position z [m] and
 * down velocity v_z [m/s]; TT_ERR_INPUT_NONFINITE (and *T untouched) for NaN/Inf input. */
tt_status tt_thrust_cmd(const tt_thrust_params *p, const tt_real Z[3], tt_real z, tt_real v_z, tt_real *T);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_THRUST_H */

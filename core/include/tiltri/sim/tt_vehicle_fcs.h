/*
 * tt_vehicle_fcs.h - the actuation stage of the rotor-level vehicle: what the flight controller
 * does between the attitude law and the actuators. Each sample it forms the thrust command
 * (tt_thrust.h) from the attitude and the down position and velocity, joins it to the law's
 * torque as the demand [T; tau], and allocates it to rotor speeds and tilts (tt_alloc.h).
 * The result is the vehicle's input [w_cmd (3), tilt_cmd (3)] (tt_vehicle.h).
 */
#ifndef TILTRI_TT_VEHICLE_FCS_H
#define TILTRI_TT_VEHICLE_FCS_H

#include "tiltri/tt_params.h"
#include "tiltri/flight/tt_alloc.h"
#include "tiltri/sim/tt_sim.h"
#include "tiltri/flight/tt_thrust.h"
#include "tiltri/world/tt_vehicle.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_TABLE_tt_vehicle_fcs_params(PARAM, MEMBER)                                     \
    MEMBER(S, tt_thrust_params, thrust, 1, 1, "", "collective thrust command")            \
    MEMBER(S, tt_alloc_params, alloc, 1, 1, "", "the allocator's model of the airframe")
TT_STRUCT(tt_vehicle_fcs_params);

#define TT_TABLE_tt_vehicle_fcs_state(PARAM, MEMBER)  \
    MEMBER(S, tt_alloc_state, alloc, 1, 1, "", "")
TT_STRUCT(tt_vehicle_fcs_state);

/* Validate both parts (*field names the member, e.g. "thrust.kp", "alloc.yaw") and reset. */
tt_status tt_vehicle_fcs_init(const tt_vehicle_fcs_params *p, tt_vehicle_fcs_state *s, const char **field);

/* Fill a with the vehicle's actuation stage over p and s. */
void tt_actuation_vehicle(tt_actuation *a, const tt_vehicle_fcs_params *p, tt_vehicle_fcs_state *s);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_VEHICLE_FCS_H */

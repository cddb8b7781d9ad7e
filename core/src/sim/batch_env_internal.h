/* batch_env_internal.h - the plant steps of the batch engines' lanes for the gym environment's
 * worlds (tt_env_step_lanes, env.c), each world with its own clock: one call steps every lane of a
 * group once, lane l as its plant's one-world step would (pm->step(params[l], work[l], i[l], h,
 * input[l], x[l]), the very operations, bit for bit, the plant's work left as that step leaves
 * it), the start and end of each lane's step per world (its faults, time-only inputs and wind at
 * its own index i[l]), the RK4 between across the lanes (SIMD, the engine's lane code, built with
 * the engine's flags), a lane whose stage angle moved beyond the polynomial's range taken again by
 * the one-world RK4. Not part of the public API.
 *
 * A group's area (size below, 64-byte aligned) is loaded with up to its lanes' worlds, which share
 * the plant step h, then stepped any number of times; live[l] = 0 skips lane l (its world has
 * stopped; its rows are computed on, masked). No allocation, no globals. */
#ifndef TILTRI_BATCH_ENV_INTERNAL_H
#define TILTRI_BATCH_ENV_INTERNAL_H

#include "tiltri/sim/tt_batch.h"
#include "tiltri/sim/tt_batch_vehicle.h"
#include "tiltri/world/tt_plant.h"
#include "tiltri/world/tt_vehicle.h"

/* the torque-level plant (tt_attitude_model), TT_BATCH_LANES lanes a group (batch.c) */
#define TT_ENV_ATT_LANES TT_BATCH_LANES
unsigned long tt_batch_env_att_size(void);
void tt_batch_env_att_load(void *area, int n, const tt_plant_params *const *params, tt_attitude_work *const *work,
                           double h);
void tt_batch_env_att_step(void *area, const int *live, const long *i, const double *const *input, double *const *x,
                           tt_status *ps);

/* the rotor-level vehicle (tt_vehicle_model), TT_BATCH_VEHICLE_LANES lanes a group
 * (batch_vehicle.c): the lanes of the group's RK4 mode (the most common of its lanes': rotors,
 * world terms, servos) across the lanes, the others each by veh_rk4 */
#define TT_ENV_VEH_LANES TT_BATCH_VEHICLE_LANES
unsigned long tt_batch_env_veh_size(void);
void tt_batch_env_veh_load(void *area, int n, const tt_vehicle_params *const *params, tt_vehicle_work *const *work,
                           double h);
void tt_batch_env_veh_step(void *area, const int *live, const long *i, const double *const *input, double *const *x,
                           tt_status *ps);

#endif /* TILTRI_BATCH_ENV_INTERNAL_H */

/* tiltri.h - umbrella header of the tiltri C core. */
#ifndef TILTRI_TILTRI_H
#define TILTRI_TILTRI_H

#include "tiltri/tt_config.h"
#include "tiltri/tt_types.h"
#include "tiltri/flight/tt_outer.h"
#include "tiltri/flight/tt_rastc.h"
#include "tiltri/flight/tt_smc.h"
#include "tiltri/world/tt_plant.h"
#include "tiltri/sim/tt_command.h"
#include "tiltri/sim/tt_sim.h"
#include "tiltri/sim/tt_registry.h"
#include "tiltri/sim/tt_vehicle_fcs.h"
#include "tiltri/sim/tt_sensing.h"
#include "tiltri/sim/tt_env.h"
#include "tiltri/sim/tt_batch.h"
#include "tiltri/sim/tt_batch_vehicle.h"

#ifdef __cplusplus
extern "C" {
#endif


#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TILTRI_H */

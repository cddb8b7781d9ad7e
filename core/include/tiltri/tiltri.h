/* tiltri.h - umbrella header of the tiltri C core. */
#ifndef TILTRI_TILTRI_H
#define TILTRI_TILTRI_H

#include "tt_config.h"
#include "tt_types.h"
#include "tt_outer.h"
#include "tt_rastc.h"
#include "tt_smc.h"
#include "tt_plant.h"
#include "tt_command.h"
#include "tt_sim.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Sizes of the public structs, so that a binding can check its mirror of them.
 * which: 0 tt_rastc_params, 1 tt_rastc_state, 2 tt_smc_params, 3 tt_smc_state,
 * 4 tt_plant_params, 5 tt_sim_params, 6 tt_log, 7 tt_sim_report, 8 tt_output,
 * 9 tt_meas, 10 tt_ref, 11 tt_controller, 12 sizeof(tt_real). Returns 0 otherwise. */
unsigned long tt_abi_sizeof(int which);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TILTRI_H */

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

#ifdef __cplusplus
extern "C" {
#endif

/* The layout of the public structs, so that a binding can check its mirrors of them:
 * tt_abi_sizeof("tt_rastc_params") is the size of a type (0 for a name it does not know;
 * "tt_real" is the controllers' real type), and tt_abi_field(i), i in 0..tt_abi_field_count()-1,
 * gives the offset and size of every member of every struct. */
typedef struct {
    const char *type;     /* the struct, e.g. "tt_rastc_params" */
    const char *field;    /* the member, e.g. "kappa"           */
    unsigned long offset; /* offsetof                   [bytes] */
    unsigned long size;   /* sizeof the member          [bytes] */
} tt_abi_member;

unsigned long tt_abi_sizeof(const char *type);
int tt_abi_field_count(void);
const tt_abi_member *tt_abi_field(int i);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TILTRI_H */

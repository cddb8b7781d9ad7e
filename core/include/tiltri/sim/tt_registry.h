/*
 * tt_registry.h - the one table that names the core's laws, plants and capacity limits.
 *
 * Everything outside the core (the Python names of the laws, the CLI choices, the limits a
 * scenario is checked against, the names of the plant states in messages) is read from
 * here, never re-typed. Adding a law is one entry in laws[] of registry.c.
 */
#ifndef TILTRI_TT_REGISTRY_H
#define TILTRI_TT_REGISTRY_H

#include "tiltri/sim/tt_sim.h"
#include "tiltri/sim/tt_vehicle_fcs.h"
#include "tiltri/sim/tt_sensing.h"
#include "tiltri/flight/tt_pid.h"
#include "tiltri/flight/tt_stsmc.h"
#include "tiltri/flight/tt_astsmc.h"
#include "tiltri/flight/tt_indi.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Prepare a law in caller-owned memory: apply the law's fixed settings to *params (for
 * example cuc = 0 for rastc_nocuc), validate them, set *state to the initial state and fill
 * *c with its adapter. On TT_ERR_PARAM, *field (when field is not NULL) names the rejected
 * member of the params struct ("kappa", "outer.k1", ...). */
typedef tt_status (*tt_law_setup_fn)(void *params, void *state, tt_controller *c, const char **field);

typedef struct {
    const char *name;        /* the law's name everywhere: "rastc", "smc", ...          */
    const char *summary;     /* one line for listings                                   */
    const char *params_type; /* C type of its params struct, e.g. "tt_rastc_params"     */
    const char *state_type;  /* C type of its state struct                              */
    unsigned long params_size; /* sizeof the params struct                     [bytes] */
    unsigned long state_size;  /* sizeof the state struct                      [bytes] */
    tt_law_setup_fn setup;
    int paper;               /* 1: one of the paper's three laws (its Tables 1 and 2)     */
} tt_law_info;

/* Number of registered laws; tt_law(i) for i in 0..count-1, NULL elsewhere. */
int tt_law_count(void);
const tt_law_info *tt_law(int i);
/* Index of the law called name, or -1. */
int tt_law_find(const char *name);

/* A fixed capacity of the core's structs (no malloc: arrays have compile-time sizes). */
typedef struct {
    const char *name;  /* the macro, e.g. "TT_CMD_MAX_STEPS" */
    long value;
    const char *what;  /* what it bounds, in words           */
} tt_limit_info;

int tt_limit_count(void);
const tt_limit_info *tt_limit(int i);

/* A simulated plant: its model, its params type, and its state vector by name and unit. */
typedef struct {
    const char *name;                /* "attitude": the paper's torque-level plant    */
    int nx;                          /* state size                                    */
    const char *const *state_names;  /* nx names, e.g. "phi", "roll_rate"             */
    const char *const *state_units;  /* nx units, e.g. "rad", "rad/s"                 */
    const tt_plant_model *model;     /* the functions the loop calls                  */
    const char *params_type;         /* C type of its params, e.g. "tt_plant_params"  */
} tt_plant_info;

int tt_plant_count(void);
const tt_plant_info *tt_plant(int i);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_REGISTRY_H */

/*
 * tt_registry.h - the one table that names the core's laws, plants and capacity limits.
 *
 * Everything outside the core (the Python names of the laws, the CLI choices, the limits a
 * scenario is checked against, the names of the plant states in messages) is read from
 * here, never re-typed. Adding a law is one entry in laws[] of registry.c.
 */
#ifndef TILTRI_TT_REGISTRY_H
#define TILTRI_TT_REGISTRY_H

#include "tiltri/tt_params.h"
#include "tiltri/sim/tt_sim.h"
#include "tiltri/sim/tt_vehicle_fcs.h"
#include "tiltri/sim/tt_sensing.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Prepare a law in caller-owned memory: apply the law's fixed settings to *params (for
 * example cuc = 0 for rastc_nocuc), validate them, set *state to the initial state and fill
 * *c with its adapter. On TT_ERR_PARAM, *field (when field is not NULL) names the rejected
 * member of the params struct ("kappa", "outer.k1", ...). */
typedef tt_status (*tt_law_setup_fn)(void *params, void *state, tt_controller *c, const char **field);

#define TT_TABLE_tt_law_info(PARAM, MEMBER)                                                                  \
    MEMBER(S, const char *, name, 1, 1, "", "the law's name everywhere: \"rastc\", \"smc\", ...")            \
    MEMBER(S, const char *, summary, 1, 1, "", "one line for listings")                                      \
    MEMBER(S, const char *, params_type, 1, 1, "", "C type of its params struct, e.g. \"tt_rastc_params\"")  \
    MEMBER(S, const char *, state_type, 1, 1, "", "C type of its state struct")                              \
    MEMBER(S, unsigned long, params_size, 1, 1, "bytes", "sizeof the params struct")                         \
    MEMBER(S, unsigned long, state_size, 1, 1, "bytes", "sizeof the state struct")                           \
    MEMBER(S, tt_law_setup_fn, setup, 1, 1, "", "")                                                          \
    MEMBER(S, int, paper, 1, 1, "", "1: one of the paper's three laws (its Tables 1 and 2)")
TT_STRUCT(tt_law_info);

/* Number of registered laws; tt_law(i) for i in 0..count-1, NULL elsewhere. */
int tt_law_count(void);
const tt_law_info *tt_law(int i);
/* Index of the law called name, or -1. */
int tt_law_find(const char *name);

/* A fixed capacity of the core's structs (no malloc: arrays have compile-time sizes). */
#define TT_TABLE_tt_limit_info(PARAM, MEMBER)                                        \
    MEMBER(S, const char *, name, 1, 1, "", "the macro, e.g. \"TT_CMD_MAX_STEPS\"")  \
    MEMBER(S, long, value, 1, 1, "", "")                                             \
    MEMBER(S, const char *, what, 1, 1, "", "what it bounds, in words")
TT_STRUCT(tt_limit_info);

int tt_limit_count(void);
const tt_limit_info *tt_limit(int i);

/* A simulated plant: its model, its params type, and its state vector by name and unit. */
#define TT_TABLE_tt_plant_info(PARAM, MEMBER)                                                         \
    MEMBER(S, const char *, name, 1, 1, "", "\"attitude\": the paper's torque-level plant")           \
    MEMBER(S, int, nx, 1, 1, "", "state size")                                                        \
    MEMBER(S, const char *const *, state_names, 1, 1, "", "nx names, e.g. \"phi\", \"roll_rate\"")    \
    MEMBER(S, const char *const *, state_units, 1, 1, "", "nx units, e.g. \"rad\", \"rad/s\"")        \
    MEMBER(S, const tt_plant_model *, model, 1, 1, "", "the functions the loop calls")                \
    MEMBER(S, const char *, params_type, 1, 1, "", "C type of its params, e.g. \"tt_plant_params\"")
TT_STRUCT(tt_plant_info);

int tt_plant_count(void);
const tt_plant_info *tt_plant(int i);

/* The table of a struct's members (tt_params.h), as the registry exports it: every public
 * struct of the core, so that a binding builds its structures, a scenario its checks and the
 * docs their key tables from the one declaration. These two types are the only ones a binding
 * declares by hand. */
#define TT_MEMBER_MAX_DEFAULTS 4

typedef struct {
    const char *name;       /* the member, e.g. "k1"                                        */
    const char *type;       /* C type of one element: "tt_real", "double", "int", a struct   */
    int shape;              /* TT_SHAPE_S, _V (array [n0]) or _A (array [n0][n1])            */
    int n0, n1;             /* its dimensions (1 where it has none)                           */
    unsigned long offset;   /* offsetof                                             [bytes] */
    unsigned long size;     /* sizeof the member                                    [bytes] */
    const char *unit;       /* SI unit ("-": dimensionless, "": none)                        */
    const char *doc;        /* one line                                                      */
    int param;              /* 1: a parameter (the members below hold), 0: another member    */
    int n_default;          /* 1: one default for every element, or n0 n1 of them            */
    double def[TT_MEMBER_MAX_DEFAULTS];
    double lo, hi;          /* allowed range of every element (+-TT_INF: unbounded)          */
    int ends;               /* TT_CLOSED, TT_LO_OPEN, TT_HI_OPEN or TT_OPEN                  */
    const char *key;        /* the scenario key that sets it, "" when the binding derives it */
    const char *n0_name;    /* n0 and n1 as the table writes them: "3", or a capacity such as   */
    const char *n1_name;    /* "TT_VEHICLE_MAX_ROTORS" (an array of items, not a vector)         */
} tt_member_info;

typedef const tt_member_info *(*tt_members_fn)(int *n);

typedef struct {
    const char *name;       /* the struct, e.g. "tt_stsmc_params"                     */
    unsigned long size;     /* sizeof                                         [bytes] */
    tt_members_fn members;  /* its members, *n of them, in declaration order           */
} tt_struct_info;

/* Number of tabled structs; tt_struct(i) for i in 0..count-1, NULL elsewhere. */
int tt_struct_count(void);
const tt_struct_info *tt_struct(int i);
/* The members of struct i (*n of them), NULL for an i out of range. */
const tt_member_info *tt_struct_members(int i, int *n);
/* The size of a tabled struct, of an opaque state the binding only allocates (e.g.
 * "tt_sensing_state"), or of "tt_real"; 0 for a name the core does not know. */
unsigned long tt_abi_sizeof(const char *type);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_REGISTRY_H */

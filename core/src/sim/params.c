/* params.c - every struct's table of members (tt_params.h), expanded with offsetof and sizeof:
 * what tt_struct exports (tt_registry.h). A struct is tabled by one line below; a standard
 * law's params come with its line of laws.h. */
#include <stddef.h>
#include <string.h>

#include "tiltri/tiltri.h"

#include "laws.h"
#include "tiltri/flight/tt_eskf.h"
#include "tiltri/flight/tt_fdi.h"
#include "tiltri/flight/tt_posctl.h"
#include "tiltri/world/tt_navsensors.h"

#define COUNT(a) ((int)(sizeof(a) / sizeof((a)[0])))

#define ROW_P(shape, type, name, n0, n1, unit, def, lo, hi, ends, key, doc)                                   \
    {#name, #type, TT_SHAPE_##shape, n0, n1, offsetof(THIS_T, name), sizeof(((THIS_T *)0)->name), unit, doc, 1, \
     COUNT(((const double[]){TT_LIST def})), {TT_LIST def}, lo, hi, ends, key, #n0, #n1},
#define ROW_M(shape, type, name, n0, n1, unit, doc)                                                            \
    {#name, #type, TT_SHAPE_##shape, n0, n1, offsetof(THIS_T, name), sizeof(((THIS_T *)0)->name), unit, doc, 0, \
     0, {0}, 0, 0, TT_CLOSED, "", #n0, #n1},

/* the members of a struct, from its table */
#define MEMBERS(type)                                                                                          \
    static const tt_member_info *type##_members(int *n)                                                        \
    {                                                                                                          \
        typedef type THIS_T;                                                                                   \
        static const tt_member_info m[] = {TT_TABLE_##type(ROW_P, ROW_M)};                                     \
        *n = COUNT(m);                                                                                         \
        return m;                                                                                              \
    }
#define ENTRY(type) {#type, sizeof(type), type##_members},

#define TT_TABLED(X) \
    X(tt_alloc_params) \
    X(tt_alloc_output) \
    X(tt_alloc_model) \
    X(tt_alloc_state) \
    X(tt_eskf_params) \
    X(tt_eskf_state) \
    X(tt_eskf_output) \
    X(tt_fdi_params) \
    X(tt_fdi_input) \
    X(tt_fdi_output) \
    X(tt_fdi_state) \
    X(tt_lpf_params) \
    X(tt_mahony_params) \
    X(tt_posctl_params) \
    X(tt_posctl_sp) \
    X(tt_posctl_nav) \
    X(tt_posctl_state) \
    X(tt_posctl_output) \
    X(tt_outer_params) \
    X(tt_rastc_params) \
    X(tt_rastc_state) \
    X(tt_smc_params) \
    X(tt_smc_state) \
    X(tt_thrust_params) \
    X(tt_command) \
    X(tt_env_params) \
    X(tt_env_state) \
    X(tt_plant_record) \
    X(tt_truth) \
    X(tt_plant_model) \
    X(tt_sim_plant) \
    X(tt_law_info) \
    X(tt_limit_info) \
    X(tt_plant_info) \
    X(tt_sensing_params) \
    X(tt_sensing_record) \
    X(tt_sensing) \
    X(tt_controller) \
    X(tt_sim_params) \
    X(tt_log) \
    X(tt_batch_world) \
    X(tt_batch_result) \
    X(tt_batch_window) \
    X(tt_batch_window_result) \
    X(tt_batch_vehicle_world) \
    X(tt_batch_vehicle_result) \
    X(tt_actuation_record) \
    X(tt_actuation) \
    X(tt_sim_report) \
    X(tt_vehicle_fcs_params) \
    X(tt_vehicle_fcs_state) \
    X(tt_meas) \
    X(tt_ref) \
    X(tt_output) \
    X(tt_plant_params) \
    X(tt_gyro_params) \
    X(tt_accel_params) \
    X(tt_heading_params) \
    X(tt_wind_params) \
    X(tt_sensors_params) \
    X(tt_nav_truth) \
    X(tt_gnss_params) \
    X(tt_gnss_output) \
    X(tt_gnss_state) \
    X(tt_baro_params) \
    X(tt_baro_output) \
    X(tt_baro_state) \
    X(tt_mag_params) \
    X(tt_mag_output) \
    X(tt_mag_state) \
    X(tt_vehicle_params) \
    X(tt_mission_params) \
    X(tt_mission_state) \
    X(tt_telemetry_params) \
    X(tt_telemetry_state) \

#define LAW_NONE(name, params, state, setup, paper, summary)
#define STANDARD_MEMBERS(name, paper, summary) MEMBERS(tt_##name##_params)
#define STANDARD_ENTRY(name, paper, summary) ENTRY(tt_##name##_params)

TT_TABLED(MEMBERS)
TT_LAWS(LAW_NONE, STANDARD_MEMBERS)

static const tt_struct_info structs[] = {TT_TABLED(ENTRY) TT_LAWS(LAW_NONE, STANDARD_ENTRY)};

int tt_struct_count(void) { return COUNT(structs); }

const tt_struct_info *tt_struct(int i) { return i >= 0 && i < COUNT(structs) ? &structs[i] : 0; }

const tt_member_info *tt_struct_members(int i, int *n)
{
    int k;
    if (!n) n = &k;
    *n = 0;
    return i >= 0 && i < COUNT(structs) ? structs[i].members(n) : 0;
}

/* states a binding only allocates: their size, no members */
#define OPAQUE(type) {#type, sizeof(type)},
#define STANDARD_STATE(name, paper, summary) OPAQUE(tt_##name##_state)
static const struct {
    const char *name;
    unsigned long size;
} opaque[] = {{"tt_real", sizeof(tt_real)}, OPAQUE(tt_attitude_work) OPAQUE(tt_sensing_state) OPAQUE(tt_wind_state)
              TT_LAWS(LAW_NONE, STANDARD_STATE)};

unsigned long tt_abi_sizeof(const char *type)
{
    int i;
    if (!type) return 0;
    for (i = 0; i < COUNT(structs); ++i)
        if (strcmp(structs[i].name, type) == 0) return structs[i].size;
    for (i = 0; i < COUNT(opaque); ++i)
        if (strcmp(opaque[i].name, type) == 0) return opaque[i].size;
    return 0;
}

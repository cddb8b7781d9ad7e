/* abi.c - struct sizes for bindings to check their layout mirrors against. */
#include "tiltri/tiltri.h"

unsigned long tt_abi_sizeof(int which)
{
    switch (which) {
    case 0: return sizeof(tt_rastc_params);
    case 1: return sizeof(tt_rastc_state);
    case 2: return sizeof(tt_smc_params);
    case 3: return sizeof(tt_smc_state);
    case 4: return sizeof(tt_plant_params);
    case 5: return sizeof(tt_sim_params);
    case 6: return sizeof(tt_log);
    case 7: return sizeof(tt_sim_report);
    case 8: return sizeof(tt_output);
    case 9: return sizeof(tt_meas);
    case 10: return sizeof(tt_ref);
    case 11: return sizeof(tt_controller);
    case 12: return sizeof(tt_real);
    default: return 0;
    }
}

/* laws.h - the laws of the registry (registry.c): a law is its header and one line of TT_LAWS.
 *
 *   LAW(name, params type, state type, setup, paper, summary): a law with its own setup
 *   STANDARD(name, paper, summary): a law with the standard API, tt_NAME_check / _reset / _step
 *       on tt_NAME_params / tt_NAME_state, whose adapter and setup the registry writes
 *
 * paper = 1 marks the paper's three laws (its Tables 1 and 2). */
#ifndef TILTRI_SIM_LAWS_H
#define TILTRI_SIM_LAWS_H

#include "tiltri/flight/tt_astsmc.h"
#include "tiltri/flight/tt_geometric.h"
#include "tiltri/flight/tt_indi.h"
#include "tiltri/flight/tt_pid.h"
#include "tiltri/flight/tt_rastc.h"
#include "tiltri/flight/tt_smc.h"
#include "tiltri/flight/tt_stsmc.h"

#define TT_LAWS(LAW, STANDARD)                                                                                   \
    LAW(rastc, tt_rastc_params, tt_rastc_state, rastc_setup, 1, "NN-based robust adaptive super-twisting FTC, (24)-(27)") \
    LAW(rastc_nocuc, tt_rastc_params, tt_rastc_state, rastc_nocuc_setup, 1, "RASTC without coupled-uncertainty compensation") \
    LAW(smc, tt_smc_params, tt_smc_state, smc_setup, 1, "first-order sliding mode on s = e2 (the paper's traditional SMC)") \
    STANDARD(pid, 0, "PX4-style cascade: attitude P, rate PID with filtered D on the measurement")              \
    STANDARD(stsmc, 0, "fixed-gain super-twisting on e2 (Levant)")                                               \
    STANDARD(astsmc, 0, "adaptive-gain super-twisting on e2 (Shtessel, Taleb, Plestan 2012)")                     \
    STANDARD(indi, 0, "incremental nonlinear dynamic inversion (Smeur, Chu, de Croon 2016)")               \
    STANDARD(geometric, 0, "geometric attitude tracking on SO(3) (Lee, Leok, McClamroch 2010)")

#endif /* TILTRI_SIM_LAWS_H */

/* paper_params.h - the paper scenario of docs/model.md ("Values the paper leaves open") as C structs, shared by the
 * core's tests, the step benchmark and the fuzz target (examples/embedded spells it out). */
#ifndef TT_PAPER_PARAMS_H
#define TT_PAPER_PARAMS_H

#include <string.h>

#include "tiltri/tiltri.h"

#define DEG (3.14159265358979323846 / 180.0)

/* The paper scenario of docs/model.md ("Values the paper leaves open"). */
static inline void paper_plant(tt_plant_params *p)
{
    int i;
    memset(p, 0, sizeof *p);
    for (i = 0; i < 3; ++i) {
        p->K_u[i] = 0.9;
        p->tau_f[i] = 0.15;
        p->dist_amp[i] = 0.5;
        p->dist_freq[i] = 0.5;
    }
    p->J[0] = 0.1; p->J[1] = 0.2; p->J[2] = 0.1;
    p->dist_phase[1] = 3.14159265358979323846 / 2; /* 0.5 cos 0.5t */
    p->lambda_coef = 2; p->lambda_freq = 1; p->lambda_zeta = 1;
    p->zeta_decay = 1; p->zeta_gain = 1; p->zeta_forcing_amp = 0.5; p->zeta_forcing_freq = 1;
}

static inline void paper_outer(tt_outer_params *o)
{
    const tt_real k0[3] = {10, 10, 5}, k1[3] = {20, 20, 10}, J[3] = {TT_R(0.1), TT_R(0.2), TT_R(0.1)};
    memcpy(o->J, J, sizeof J);
    memcpy(o->k0, k0, sizeof k0);
    memcpy(o->k1, k1, sizeof k1);
    memcpy(o->k2, k0, sizeof k0);
}

static inline void paper_rastc(tt_rastc_params *p, int cuc)
{
    int j;
    memset(p, 0, sizeof *p);
    paper_outer(&p->outer);
    p->ups1 = 2; p->ups2 = 1; p->kappa = 1; p->eps1 = TT_R(0.2); p->gamma_th1 = 10; p->th1_0 = 0;
    p->n_nodes = 10;
    for (j = 0; j < 10; ++j) p->mu[j] = (tt_real)(j < 5 ? j - 5 : j - 4); /* -5..-1, 1..5 */
    p->sigma = 1; p->Gamma_Theta = 20; p->lambda_Theta = TT_R(0.01);
    p->gamma0 = TT_R(0.5); p->r0 = 1; p->cuc = cuc;
}

/* The traditional SMC baseline: eta = 10 rad/s^2 on each axis (docs/model.md V). */
static inline void paper_smc(tt_smc_params *p)
{
    memset(p, 0, sizeof *p);
    paper_outer(&p->outer);
    p->eta[0] = p->eta[1] = p->eta[2] = 10;
}

static inline void paper_sim(tt_sim_params *sp, double duration)
{
    memset(sp, 0, sizeof *sp);
    sp->plant_dt = 1e-3;
    sp->substeps = 1;
    sp->n_samples = (long)(duration / 1e-3 + 0.5);
    sp->command.n_steps = 1;
    sp->command.t_step[0] = 10.0;
    sp->command.value[0][0] = 3 * DEG; sp->command.value[0][1] = 0; sp->command.value[0][2] = -2 * DEG;
    sp->command.value[1][0] = -3 * DEG; sp->command.value[1][1] = 3 * DEG; sp->command.value[1][2] = 4 * DEG;
}

#endif /* TT_PAPER_PARAMS_H */

/*
 * smc.c - the paper's traditional SMC as a user law in C, compiled apart from tiltri into a shared
 * library that the C loop calls directly (docs/user_laws.md):
 *
 *   u = J (x2c_dot - f - k2 e2 - R^-T e1 - eta sign(e2)) on the outer loop (11)-(14).
 *
 * Build and run, from the repository root:
 *
 *   cc -std=c99 -O2 -fPIC -shared -Icore/include examples/laws/smc.c -o build/smc_law.so -lm
 *   .venv/bin/tiltri run scenarios/paper.toml --controller build/smc_law.so:smc_step
 *
 * The symbol named in the spec is the step function; tiltri also looks for SYMBOL_state_size
 * (bytes of state, zeroed at the start of every run) and SYMBOL_init (called after that).
 * params is the scenario's tt_outer_params (model inertia and the gains of [control]); the
 * switching gain is compiled in. The arithmetic follows core/src/flight/outer.c and smc.c operation
 * by operation; no torque limit is applied.
 */
#include <math.h>
#include <stddef.h>

#include "tiltri/flight/tt_outer.h" /* tt_outer_params, tt_meas, tt_ref, tt_output, tt_status (double build) */

#define SMC_ETA 10.0 /* switching gain eta, every axis [rad/s^2]: the paper's */

typedef struct {
    double e0[3]; /* integral of e1 [rad s] */
} smc_state;

const size_t smc_step_state_size = sizeof(smc_state);

/* At the start of every run (the state is zeroed before): refuse a model without inertia. */
int smc_step_init(const void *params, void *state)
{
    const tt_outer_params *p = (const tt_outer_params *)params;
    (void)state;
    return (p->J[0] > 0 && p->J[1] > 0 && p->J[2] > 0) ? TT_OK : TT_ERR_PARAM;
}

tt_status smc_step(const void *params, void *state, const tt_meas *m, const tt_ref *ref, tt_real dt,
                   tt_output *out)
{
    const tt_outer_params *p = (const tt_outer_params *)params;
    smc_state *s = (smc_state *)state;
    const double *Z = m->Z, *W = m->Omega;
    const double sphi = sin(Z[0]), cphi = cos(Z[0]), sth = sin(Z[1]), cth = cos(Z[1]);
    double secth, tth, Zdot[3], w[3], wdot[3], x2c[3], x2c_dot[3], JW[3], g[3], f[3], RinvT_e1[3], pd, td;
    int i;

    if (fabs(cth) < 1e-6) return TT_ERR_SINGULAR;
    secth = 1.0 / cth;
    tth = sth * secth;
    Zdot[0] = W[0] + sphi * tth * W[1] + cphi * tth * W[2]; /* (5) */
    Zdot[1] = cphi * W[1] - sphi * W[2];
    Zdot[2] = (sphi * W[1] + cphi * W[2]) * secth;
    for (i = 0; i < 3; ++i) {
        out->e1[i] = Z[i] - ref->yd[i];                                       /* (11) */
        w[i] = -p->k0[i] * s->e0[i] - p->k1[i] * out->e1[i] + ref->yd_dot[i]; /* (13) bracket */
        wdot[i] = -p->k0[i] * out->e1[i] - p->k1[i] * (Zdot[i] - ref->yd_dot[i]) + ref->yd_ddot[i];
    }
    x2c[0] = w[0] - sth * w[2];
    x2c[1] = cphi * w[1] + cth * sphi * w[2];
    x2c[2] = -sphi * w[1] + cth * cphi * w[2];
    pd = Zdot[0];
    td = Zdot[1];
    x2c_dot[0] = -cth * td * w[2] + (wdot[0] - sth * wdot[2]);
    x2c_dot[1] = -sphi * pd * w[1] + (cth * cphi * pd - sth * sphi * td) * w[2] + (cphi * wdot[1] + cth * sphi * wdot[2]);
    x2c_dot[2] = -cphi * pd * w[1] + (-cth * sphi * pd - sth * cphi * td) * w[2] + (-sphi * wdot[1] + cth * cphi * wdot[2]);
    for (i = 0; i < 3; ++i) {
        JW[i] = p->J[i] * W[i];
        g[i] = 1.0 / p->J[i];
    }
    f[0] = -(W[1] * JW[2] - W[2] * JW[1]) * g[0]; /* (4) */
    f[1] = -(W[2] * JW[0] - W[0] * JW[2]) * g[1];
    f[2] = -(W[0] * JW[1] - W[1] * JW[0]) * g[2];
    RinvT_e1[0] = out->e1[0];
    RinvT_e1[1] = sphi * tth * out->e1[0] + cphi * out->e1[1] + sphi * secth * out->e1[2];
    RinvT_e1[2] = cphi * tth * out->e1[0] - sphi * out->e1[1] + cphi * secth * out->e1[2];
    for (i = 0; i < 3; ++i) {
        out->e2[i] = W[i] - x2c[i];
        out->v[i] = SMC_ETA * (out->e2[i] > 0 ? 1.0 : (out->e2[i] < 0 ? -1.0 : 0.0));
        out->u[i] = p->J[i] * (x2c_dot[i] - f[i] - p->k2[i] * out->e2[i] - RinvT_e1[i] - out->v[i]);
    }
    for (i = 0; i < 3; ++i) s->e0[i] = s->e0[i] + dt * out->e1[i];
    return TT_OK;
}

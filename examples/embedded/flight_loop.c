/*
 * flight_loop.c - a 1 kHz attitude loop as a flight stack runs it, against the simulated
 * tilt tri-rotor, using only the tiltri C API (no allocation, no globals in the library).
 *
 * Each millisecond: read the attitude estimate (here: the plant state), form the command,
 * call tt_rastc_step, check its status, send the torque to the mixer (here: the plant),
 * and let 1 ms of flight pass (here: one RK4 step). See docs/embedded.md.
 *
 * Exit status 0 when the attitude settled within 0.5 deg of each command.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tiltri/tiltri.h"

#define DEG (3.14159265358979323846 / 180.0)

int main(void)
{
    /* --- the controller: parameters of the paper (Section 4), validated once --- */
    tt_rastc_params p;
    tt_rastc_state s;
    tt_meas meas;
    tt_ref ref;
    tt_output out;
    /* --- the vehicle (replaced by sensors and the mixer in flight) --- */
    tt_plant_params plant;
    tt_plant_exo exo;
    double x[TT_PLANT_NX] = {-2 * DEG, 2 * DEG, 0, 0, 0, 0, 0}, worst = 0.0, ise = 0.0;
    const tt_real dt = TT_R(0.001); /* loop period [s] */
    long k, errors = 0;
    int i, j;

    memset(&p, 0, sizeof p);
    p.outer.J[0] = TT_R(0.1); p.outer.J[1] = TT_R(0.2); p.outer.J[2] = TT_R(0.1);
    for (i = 0; i < 3; ++i) {
        p.outer.k0[i] = i < 2 ? 10 : 5;
        p.outer.k1[i] = i < 2 ? 20 : 10;
        p.outer.k2[i] = i < 2 ? 10 : 5;
        p.outer.u_max[i] = 0; /* no torque limit here; set the actuator's in flight */
    }
    p.outer.anti_windup = 1;
    p.ups1 = 2; p.ups2 = 1; p.kappa = 1; p.eps1 = TT_R(0.2); p.gamma_th1 = 10; p.th1_0 = 0;
    p.n_nodes = 10;
    for (j = 0; j < 10; ++j) p.mu[j] = (tt_real)(j < 5 ? j - 5 : j - 4);
    p.sigma = 1; p.Gamma_Theta = 20; p.lambda_Theta = TT_R(0.01);
    p.gamma0 = TT_R(0.5); p.r0 = 1; p.cuc = 1;
    if (tt_rastc_init(&p, &s) != TT_OK) {
        fprintf(stderr, "invalid controller parameters\n");
        return 2;
    }

    memset(&plant, 0, sizeof plant);
    plant.J[0] = 0.1; plant.J[1] = 0.2; plant.J[2] = 0.1;
    for (i = 0; i < 3; ++i) {
        plant.K_u[i] = 0.9;
        plant.tau_f[i] = 0.15;
        plant.dist_amp[i] = 0.5;
        plant.dist_freq[i] = 0.5;
    }
    plant.dist_phase[1] = 3.14159265358979323846 / 2;
    plant.lambda_coef = 2; plant.lambda_freq = 1; plant.lambda_zeta = 1;
    plant.zeta_decay = 1; plant.zeta_gain = 1; plant.zeta_forcing_amp = 0.5; plant.zeta_forcing_freq = 1;
    tt_plant_exogenous(&plant, 0.0, &exo);

    memset(&ref, 0, sizeof ref);
    for (k = 0; k <= 20000; ++k) {
        const double t = 1e-3 * (double)k;
        const double cmd[3] = {t <= 10 ? 3 * DEG : -3 * DEG, t <= 10 ? 0 : 3 * DEG, t <= 10 ? -2 * DEG : 4 * DEG};
        double u[3];
        tt_status st;

        for (i = 0; i < 3; ++i) { /* estimator output, in the units of tt_meas: rad, rad/s */
            meas.Z[i] = (tt_real)x[i];
            meas.Omega[i] = (tt_real)x[3 + i];
            ref.yd[i] = (tt_real)cmd[i]; /* steps: yd_dot = yd_ddot = 0 */
        }
        st = tt_rastc_step(&p, &s, &meas, &ref, dt, &out);
        if (st != TT_OK) ++errors; /* out.u holds the last valid torque: still safe to send */
        for (i = 0; i < 3; ++i) {
            const double e = x[i] - cmd[i];
            u[i] = (double)out.u[i]; /* body torque [N m] to the mixer */
            ise += 1e-3 * e * e;
            if (((t >= 5 && t <= 10) || t >= 15) && fabs(e) > worst) worst = fabs(e);
        }
        if (tt_plant_rk4_step(&plant, t, 1e-3, u, &exo, &exo, x) != TT_OK) {
            fprintf(stderr, "vehicle state became non-finite at t = %.3f s\n", t);
            return 1;
        }
    }
    printf("%s controller: ISE %.4f deg^2 s, worst settled error %.3f deg, %ld step errors\n",
           sizeof(tt_real) == sizeof(float) ? "float" : "double", ise / (DEG * DEG), worst / DEG, errors);
    return (worst < 0.5 * DEG && errors == 0) ? 0 : 1;
}

/* sensing_params.h - a sensing stage (tt_sensing.h) for the batch engines' tests: a noisy, biased
 * gyro and a noisy accelerometer and heading (seeded), a 40 Hz gyro low-pass at 1 kHz, and
 * optionally the Mahony estimator; shared by test_batch.c and test_batch_vehicle.c. */
#ifndef TT_SENSING_PARAMS_H
#define TT_SENSING_PARAMS_H

#include <stdint.h>

#include "tiltri/tiltri.h"

/* The stage's params into p, and its state s initialised at the truth of plant state x0 (the
 * attitude and rate, the specific force (0, 0, fz) [m/s^2]) and bound into b. Mahony runs when
 * estimator is set; accel_band [-] is its band of trusted accelerometer magnitudes. */
static inline tt_status sensing_stage(tt_sensing_params *p, tt_sensing_state *s, tt_sensing *b, uint64_t seed,
                                      int estimator, tt_real accel_band, const double *x0, double fz)
{
    tt_truth truth;
    tt_status st;
    int i;
    tt_sensors_ideal(&p->sensors, 1e-3);
    p->sensors.gyro.noise_density = 0.003;
    p->sensors.gyro.bias[1] = 0.01;
    p->sensors.gyro.seed = p->sensors.accel.seed = p->sensors.heading.seed = seed;
    p->sensors.accel.noise_density = 0.002;
    p->sensors.heading.noise_density = 0.001;
    p->lpf.cutoff_hz = 40;
    p->lpf.sample_hz = 1000;
    p->mahony.k_P = 1;
    p->mahony.k_I = TT_R(0.1);
    p->mahony.w_heading = 1;
    p->mahony.g = TT_R(9.80665);
    p->mahony.accel_band = accel_band;
    for (i = 0; i < 3; ++i) p->mahony.b0[i] = 0;
    p->estimator = estimator;
    for (i = 0; i < 3; ++i) {
        truth.Z[i] = x0[i];
        truth.Omega[i] = x0[3 + i];
        truth.specific_force[i] = 0;
    }
    truth.specific_force[2] = fz;
    st = tt_sensing_init(p, s, &truth, 0, 0);
    if (st == TT_OK) tt_sensing_bind(b, p, s);
    return st;
}

#endif /* TT_SENSING_PARAMS_H */

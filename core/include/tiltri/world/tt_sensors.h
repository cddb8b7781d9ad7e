/*
 * tt_sensors.h - the simulated sensors (simulated world, double): a 3-axis gyro, a 3-axis
 * accelerometer and a heading (yaw) sensor, stepped once per controller sample.
 *
 * Error model of each axis (the IMU convention of the Allan-variance analysis, IEEE Std 952):
 *   y_j = s x(t_j) + b_j + sigma n_j,   sigma = N sqrt(f_s)
 *   b_0 = bias,  b_j = b_{j-1} + K sqrt(T_s) w_j   (j >= 1)
 * where j counts the sensor's own samples, T_s = period * dt its sample period [s],
 * f_s = 1 / T_s its rate [Hz], x the true value, s = 1 + scale_error the scale factor, N the
 * white-noise density (angle / velocity random walk: the Allan deviation at tau is N / sqrt(tau)),
 * K the bias random-walk density (rate random walk: the Allan deviation rises as K sqrt(tau / 3)),
 * and  * n_j, w_j independent standard normals. After T seconds the walk has variance K^2 T.
 *
 * Sampling: the sensor measures at the controller samples k = 0, period, 2 period, ... and holds
 * its last value in between. Transport delay: the output at controller sample k is the held value
 * of sample k - delay; before any measurement has come through (k < delay) it is the measurement
 * of sample 0, as if the vehicle had been at its initial state before t = 0.
 *
 * Noise: n_j and w_j are the j-th normals of counter-based streams (tt_rng.h), one per sensor,
 * axis and kind: tt_rng_normal(seed, TT_SENSOR_STREAM(stream, axis, kind), j) with the sensor's
 * seed and stream. The state carries no generator state besides the controller-sample counter:
 * what it keeps of the draws (tt_sensor_draws) is a function of the params and the counter.
 * A term that is zero (N = 0, K = 0) draws nothing.
 *
 * Exactness: with N = 0, bias = 0, K = 0, scale_error 0, period 1 and delay 0 the output is the input,
 * bit for bit (a zero is never added, a scale of 1 never multiplied).
 * The heading is not wrapped: it follows the branch of the yaw input.
 *
 * Use: tt_sensors_init() once (validates params, resets the state), tt_sensors_step() each
 * controller sample, tt_sensors_reset() to start again at sample 0.
 */
#ifndef TILTRI_TT_SENSORS_H
#define TILTRI_TT_SENSORS_H

#include <stdint.h>

#include "tiltri/tt_params.h"
#include "tiltri/tt_config.h"
#include "tiltri/world/tt_rng.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_SENSOR_MAX_DELAY 32 /* the largest transport delay              [controller samples] */
#define TT_SENSOR_RING (TT_SENSOR_MAX_DELAY + 1) /* length of the delay ring buffer  [samples] */
/* stream ids must lie below this, so that the sub-streams of distinct ids are distinct          */
#define TT_SENSOR_STREAM_MAX (UINT64_C(1) << 61)
/* the stream of axis a (0..2) and kind (TT_SENSOR_NOISE, TT_SENSOR_WALK) of a sensor's stream id */
#define TT_SENSOR_NOISE 0
#define TT_SENSOR_WALK 1
#define TT_SENSOR_STREAM(stream, axis, kind) ((uint64_t)(stream) * 8u + (uint64_t)(axis) * 2u + (uint64_t)(kind))

/* Channels of the state's per-axis arrays: gyro x, y, z; accel x, y, z; heading.              */
#define TT_SENSORS_GYRO 0
#define TT_SENSORS_ACCEL 3
#define TT_SENSORS_HEADING 6
#define TT_SENSORS_NCH 7

/* The gyro; the accelerometer has the same members in its own units. Its scale factor in the
 * model above is s = 1 + scale_error, per axis.                                               */
#define TT_TABLE_tt_gyro_params(PARAM, MEMBER)                                                             \
    PARAM(S, double, noise_density, 1, 1, "rad/s/sqrt(Hz)", (0), 0, TT_INF, TT_HI_OPEN,                    \
          "sensors.gyro.noise_density_deg_s_sqrthz", "white-noise density N (angle random walk), as datasheets give it") \
    PARAM(V, double, bias, 3, 1, "rad/s", (0), -TT_INF, TT_INF, TT_OPEN, "sensors.gyro.bias_deg_s",        \
          "constant bias b_0, FRD")                                                                        \
    PARAM(S, double, bias_walk, 1, 1, "rad/s^2/sqrt(Hz)", (0), 0, TT_INF, TT_HI_OPEN,                      \
          "sensors.gyro.bias_walk_deg_s2_sqrthz", "bias random-walk density K (rate random walk)")         \
    PARAM(V, double, scale_error, 3, 1, "-", (0), -1, TT_INF, TT_OPEN, "sensors.gyro.scale_error",         \
          "scale-factor error: the gain is 1 + scale_error")                                               \
    PARAM(S, int, period, 1, 1, "controller samples", (1), 1, 1000, TT_CLOSED, "sensors.gyro.period_samples", \
          "sample period")                                                                                 \
    PARAM(S, int, delay, 1, 1, "controller samples", (0), 0, TT_SENSOR_MAX_DELAY, TT_CLOSED,               \
          "sensors.gyro.delay_samples", "transport delay")                                                 \
    PARAM(S, uint64_t, seed, 1, 1, "-", (0), 0, TT_INF, TT_CLOSED, "", "seed of its noise (sensors.seed)") \
    PARAM(S, uint64_t, stream, 1, 1, "-", (1), 0, TT_INF, TT_CLOSED, "", "stream id, < TT_SENSOR_STREAM_MAX")
TT_STRUCT(tt_gyro_params);

#define TT_TABLE_tt_accel_params(PARAM, MEMBER)                                                            \
    PARAM(S, double, noise_density, 1, 1, "m/s^2/sqrt(Hz)", (0), 0, TT_INF, TT_HI_OPEN,                    \
          "sensors.accel.noise_density_m_s2_sqrthz", "white-noise density N (velocity random walk)")       \
    PARAM(V, double, bias, 3, 1, "m/s^2", (0), -TT_INF, TT_INF, TT_OPEN, "sensors.accel.bias_m_s2",        \
          "constant bias b_0, FRD")                                                                        \
    PARAM(S, double, bias_walk, 1, 1, "m/s^3/sqrt(Hz)", (0), 0, TT_INF, TT_HI_OPEN,                        \
          "sensors.accel.bias_walk_m_s3_sqrthz", "bias random-walk density K")                             \
    PARAM(V, double, scale_error, 3, 1, "-", (0), -1, TT_INF, TT_OPEN, "sensors.accel.scale_error",        \
          "scale-factor error: the gain is 1 + scale_error")                                               \
    PARAM(S, int, period, 1, 1, "controller samples", (1), 1, 1000, TT_CLOSED, "sensors.accel.period_samples", \
          "sample period")                                                                                 \
    PARAM(S, int, delay, 1, 1, "controller samples", (0), 0, TT_SENSOR_MAX_DELAY, TT_CLOSED,               \
          "sensors.accel.delay_samples", "transport delay")                                                \
    PARAM(S, uint64_t, seed, 1, 1, "-", (0), 0, TT_INF, TT_CLOSED, "", "seed of its noise (sensors.seed)") \
    PARAM(S, uint64_t, stream, 1, 1, "-", (2), 0, TT_INF, TT_CLOSED, "", "stream id, < TT_SENSOR_STREAM_MAX")
TT_STRUCT(tt_accel_params);

/* The heading sensor (a magnetometer or GNSS heading after its own processing), without scale. */
#define TT_TABLE_tt_heading_params(PARAM, MEMBER)                                                          \
    PARAM(S, double, noise_density, 1, 1, "rad/sqrt(Hz)", (0), 0, TT_INF, TT_HI_OPEN,                      \
          "sensors.heading.noise_density_deg_sqrthz", "white-noise density N")                             \
    PARAM(S, double, bias, 1, 1, "rad", (0), -TT_INF, TT_INF, TT_OPEN, "sensors.heading.bias_deg",         \
          "constant bias b_0")                                                                             \
    PARAM(S, double, bias_walk, 1, 1, "rad/s/sqrt(Hz)", (0), 0, TT_INF, TT_HI_OPEN,                        \
          "sensors.heading.bias_walk_deg_s_sqrthz", "bias random-walk density K")                          \
    PARAM(S, int, period, 1, 1, "controller samples", (1), 1, 1000, TT_CLOSED,                             \
          "sensors.heading.period_samples", "sample period")                                               \
    PARAM(S, int, delay, 1, 1, "controller samples", (0), 0, TT_SENSOR_MAX_DELAY, TT_CLOSED,               \
          "sensors.heading.delay_samples", "transport delay")                                              \
    PARAM(S, uint64_t, seed, 1, 1, "-", (0), 0, TT_INF, TT_CLOSED, "", "seed of its noise (sensors.seed)") \
    PARAM(S, uint64_t, stream, 1, 1, "-", (3), 0, TT_INF, TT_CLOSED, "", "stream id, < TT_SENSOR_STREAM_MAX")
TT_STRUCT(tt_heading_params);

#define TT_TABLE_tt_sensors_params(PARAM, MEMBER)                         \
    MEMBER(S, double, dt, 1, 1, "s", "controller sample period, > 0")     \
    MEMBER(S, tt_gyro_params, gyro, 1, 1, "", "body angular rate")        \
    MEMBER(S, tt_accel_params, accel, 1, 1, "", "body specific force")    \
    MEMBER(S, tt_heading_params, heading, 1, 1, "", "yaw")
TT_STRUCT(tt_sensors_params);

/* The true values at a controller sample.                                                    */
typedef struct {
    double rate[3];           /* body angular rate Omega [p, q, r]                   [rad/s]  */
    double specific_force[3]; /* body specific force (acceleration minus gravity)    [m/s^2]  */
    double yaw;               /* yaw psi                                             [rad]    */
} tt_sensors_input;

/* What the sensors report at a controller sample.                                            */
typedef struct {
    double gyro[3];  /* measured body rate                                           [rad/s]  */
    double accel[3]; /* measured specific force                                      [m/s^2]  */
    double heading;  /* measured yaw                                                 [rad]    */
} tt_sensors_output;

/* What the draws of one sensor share, derived from its params and kept with the values it was
 * derived from (a step derives it again when they differ). It changes no value: the noise stays
 * a function of the counter.                                                                  */
typedef struct {
    double N, K, ts;          /* noise density, walk density, sample period T_s it was derived at */
    uint64_t seed, stream;    /* the sensor's seed and stream id it was derived at           [-]  */
    double sigma;             /* N sqrt(f_s)                      [rad/s] | [m/s^2] | [rad]       */
    double walk;              /* K sqrt(T_s), same units                                          */
    uint64_t key[2][3];       /* tt_rng_key of kind TT_SENSOR_NOISE / TT_SENSOR_WALK, axis a [-]  */
} tt_sensor_draws;

typedef struct {
    uint64_t k;                    /* controller samples stepped since reset            [-]  */
    double bias[TT_SENSORS_NCH];   /* current bias b_j of each channel (TT_SENSORS_*): gyro
                                    * [rad/s], accel [m/s^2], heading [rad]                   */
    double held[TT_SENSORS_NCH];   /* the last measurement of each channel, before the delay,
                                    * same units                                              */
    double ring[TT_SENSOR_RING][TT_SENSORS_NCH]; /* held values of the last TT_SENSOR_RING
                                    * controller samples, slot k % TT_SENSOR_RING, same units */
    tt_sensors_output last;        /* output of the last valid step (0 after reset)           */
    tt_sensor_draws draws[3];      /* of the gyro, the accelerometer and the heading sensor    */
} tt_sensors_state;

/* Fill *p with ideal sensors at controller period dt [s]: no noise, bias or walk, scale error 0,
 * period 1, delay 0, seed 0, streams 1 (gyro), 2 (accel) and 3 (heading).                    */
void tt_sensors_ideal(tt_sensors_params *p, double dt);

/* Validate params: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the first rejected
 * member: "dt", then for "gyro", "accel" and "heading" in turn ".noise_density", ".bias",
 * ".bias_walk", ".scale_error", ".period", ".delay", ".stream" (e.g. "gyro.delay"); ".noise_density"
 * and ".bias_walk" also when N sqrt(f_s) or K sqrt(T_s) is not finite; ".stream" also when a
 * sensor has the seed and stream of one before it (their noise would be the same).            */
tt_status tt_sensors_check(const tt_sensors_params *p, const char **field);

/* Validate params (tt_sensors_check); on success reset *s.                                   */
tt_status tt_sensors_init(const tt_sensors_params *p, tt_sensors_state *s);

/* Back to controller sample 0: biases b_0, held values, ring and last output 0.              */
void tt_sensors_reset(const tt_sensors_params *p, tt_sensors_state *s);

/* One controller sample: measure `in`, write the output of this sample to *out and advance the
 * counter. On error the state is left untouched and *out is the last valid output:
 * TT_ERR_NULL, TT_ERR_INPUT_NONFINITE for NaN/Inf in the input, TT_ERR_PARAM for a period or
 * delay out of range (params not validated), TT_ERR_OUTPUT_NONFINITE when a measurement or bias
 * would overflow.                                                                             */
tt_status tt_sensors_step(const tt_sensors_params *p, tt_sensors_state *s, const tt_sensors_input *in,
                          tt_sensors_output *out);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_SENSORS_H */

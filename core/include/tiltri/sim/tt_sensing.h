/*
 * tt_sensing.h - the sensing stage of the digital loop: what the law measures.
 *
 * Each sample the plant's true rate, specific force and yaw (tt_truth) pass through the simulated
 * sensors (tt_sensors.h: noise, bias, random walk, scale, sample rate, delay), then through the
 * flight software: the gyro low-pass (tt_lpf.h) and, when enabled, the attitude estimator
 * (tt_mahony.h). The law receives the estimated attitude and the filtered, bias-corrected rate;
 * without the estimator, the true attitude and the filtered gyro. NULL in tt_sim_run: perfect
 * sensing, the law reads the plant's attitude block.
 */
#ifndef TILTRI_TT_SENSING_H
#define TILTRI_TT_SENSING_H

#include "tiltri/tt_params.h"
#include "tiltri/flight/tt_lpf.h"
#include "tiltri/flight/tt_mahony.h"
#include "tiltri/sim/tt_plant_model.h"
#include "tiltri/world/tt_sensors.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_TABLE_tt_sensing_params(PARAM, MEMBER)                                                            \
    MEMBER(S, tt_sensors_params, sensors, 1, 1, "", "the simulated gyro, accelerometer and heading sensor")  \
    MEMBER(S, tt_lpf_params, lpf, 1, 1, "", "gyro low-pass (cutoff <= 0: none)")                             \
    MEMBER(S, tt_mahony_params, mahony, 1, 1, "", "attitude estimator")                                      \
    MEMBER(S, int, estimator, 1, 1, "", "1: the law gets the estimate; 0: the true attitude")
TT_STRUCT(tt_sensing_params);

typedef struct {
    tt_sensors_state sensors;
    tt_lpf_state lpf;
    tt_mahony_state mahony;
} tt_sensing_state;

/* What the stage reports at a sample (logged). */
#define TT_TABLE_tt_sensing_record(PARAM, MEMBER)                                       \
    MEMBER(V, double, gyro, 3, 1, "rad/s", "the gyro as measured")                      \
    MEMBER(V, double, attitude_estimate, 3, 1, "rad", "the attitude the law received")
TT_STRUCT(tt_sensing_record);

/* The stage as the loop calls it. */
typedef tt_status (*tt_sensing_step_fn)(const void *params, void *state, const tt_truth *truth, tt_meas *meas, tt_sensing_record *rec);
#define TT_TABLE_tt_sensing(PARAM, MEMBER)             \
    MEMBER(S, tt_sensing_step_fn, step, 1, 1, "", "")  \
    MEMBER(S, const void *, params, 1, 1, "", "")      \
    MEMBER(S, void *, state, 1, 1, "", "")
TT_STRUCT(tt_sensing);

/* Validate every part and start from the true state: the filter at the true rate, the estimate
 * at the true attitude. On TT_ERR_PARAM *part names the part ("sensors", "lpf", "mahony",
 * "estimator") and *field its member ("gyro.delay", "k_P", ...), when not NULL. */
tt_status tt_sensing_init(const tt_sensing_params *p, tt_sensing_state *s, const tt_truth *initial,
                          const char **part, const char **field);

/* Fill sn with the stage over p and s. */
void tt_sensing_bind(tt_sensing *sn, const tt_sensing_params *p, tt_sensing_state *s);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_SENSING_H */

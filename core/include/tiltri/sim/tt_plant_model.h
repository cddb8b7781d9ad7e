/*
 * tt_plant_model.h - the interface every simulated plant implements, so that one digital loop
 * (tt_sim_run) runs them all: the paper's torque-level attitude plant (tt_attitude_model) and
 * the rotor-level vehicle (tt_vehicle_model).
 *
 * A plant is a model (functions and sizes, const), its params (const, validated by check) and a
 * caller-owned work area (exogenous-input sequences, fault bookkeeping) of work_size bytes.
 * Its state vector starts with the attitude block [Z (3) rad, Omega (3) rad/s, zeta (1)], so the
 * law's true measurement and the attitude log are the same for every plant.
 */
#ifndef TILTRI_TT_PLANT_MODEL_H
#define TILTRI_TT_PLANT_MODEL_H

#include "tiltri/tt_params.h"
#include "tiltri/tt_types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_SIM_NX_MAX 32 /* the largest plant state the loop carries              */
#define TT_SIM_NU_MAX 8  /* the largest plant input (held over a controller sample) */

/* What the loop logs of a plant at a sample; members a plant does not have stay 0. */
#define TT_TABLE_tt_plant_record(PARAM, MEMBER)                                      \
    MEMBER(V, double, position, 3, 1, "m", "NED position")                           \
    MEMBER(V, double, velocity, 3, 1, "m/s", "NED velocity")                         \
    MEMBER(V, double, rotor_speed, 3, 1, "rad/s", "rotor speeds")                    \
    MEMBER(V, double, tilt, 3, 1, "rad", "tilt angles (0 without a servo)")          \
    MEMBER(V, double, thrust, 3, 1, "N", "rotor thrusts")                            \
    MEMBER(V, double, wrench, 4, 1, "N, N m", "[T; tau] the actuators produce now")      \
    MEMBER(V, double, wind, 3, 1, "m/s", "the wind at the vehicle, NED")                \
    MEMBER(S, double, airspeed, 1, 1, "m/s", "|v - wind|, the speed through the air")   \
    MEMBER(S, double, battery_voltage, 1, 1, "V", "the pack's voltage")                 \
    MEMBER(S, double, battery_current, 1, 1, "A", "the pack's current")                 \
    MEMBER(S, double, battery_soc, 1, 1, "-", "its state of charge")                    \
    MEMBER(V, double, motor_current, 3, 1, "A", "each motor's current")
TT_STRUCT(tt_plant_record);

/* What the vehicle's sensors would measure if they were perfect (tt_sensors.h). */
#define TT_TABLE_tt_truth(PARAM, MEMBER)                                                        \
    MEMBER(V, double, Z, 3, 1, "rad", "attitude [phi, theta, psi]")                             \
    MEMBER(V, double, Omega, 3, 1, "rad/s", "body rates")                                       \
    MEMBER(V, double, specific_force, 3, 1, "m/s^2",                                            \
      "body FRD: what an accelerometer reads, (a - g) in body axes; (0, 0, -g) at rest level")
TT_STRUCT(tt_truth);

typedef tt_status (*tt_plant_model_check_fn)(const void *params, const char **field);
typedef void (*tt_plant_model_start_fn)(const void *params, double h, void *work);
typedef void (*tt_plant_model_sample_fn)(const void *params, void *work, double t, const double *input, double *x);
typedef void (*tt_plant_model_record_fn)(const void *params, const void *work, const double *x, const double *input, tt_plant_record *rec);
typedef tt_status (*tt_plant_model_step_fn)(const void *params, void *work, long i, double h, const double *input, double *x);
typedef void (*tt_plant_model_truth_fn)(const void *params, const void *work, const double *x, tt_truth *tr);
#define TT_TABLE_tt_plant_model(PARAM, MEMBER)                                                            \
    MEMBER(S, const char *, name, 1, 1, "", "the plant's name in the registry")                           \
    MEMBER(S, int, nx, 1, 1, "Z, Omega, zeta", "state size, 7..TT_SIM_NX_MAX; x[0..6] =")                 \
    MEMBER(S, int, nu, 1, 1, "", "input size, 1..TT_SIM_NU_MAX")                                          \
    MEMBER(S, unsigned long, work_size, 1, 1, "", "bytes of the caller-owned work area")                  \
    /* Validate params: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member. */          \
    MEMBER(S, tt_plant_model_check_fn, check, 1, 1, "", "")                                               \
    /* Before the first step of a run with plant step h [s]. */                                           \
    MEMBER(S, tt_plant_model_start_fn, start, 1, 1, "", "")                                               \
    /* At each controller sample k (time t [s]), after the input is computed and before the plant steps:  \
     * discrete events of the plant (actuators that follow their commands exactly, a servo that sticks    \
     * at onset); may change x. */                                                                        \
    MEMBER(S, tt_plant_model_sample_fn, sample, 1, 1, "", "")                                             \
    /* What the loop logs of the plant at the state x with the input held. */                             \
    MEMBER(S, tt_plant_model_record_fn, record, 1, 1, "", "")                                             \
    /* One step of h [s], plant step index i (t = i h), input held: TT_OK, TT_STOP_LANDED or             \
     * TT_STOP_CRASHED (the run ends at the new x), or TT_ERR_PLANT_NONFINITE (x                        \
     * is still overwritten; the loop keeps the previous state). */                                       \
    MEMBER(S, tt_plant_model_step_fn, step, 1, 1, "", "")                                                 \
    /* The true signals the sensors see at state x. */                                                    \
    MEMBER(S, tt_plant_model_truth_fn, truth, 1, 1, "", "")
TT_STRUCT(tt_plant_model);

/* A plant instance: the model, its params and its work area. */
#define TT_TABLE_tt_sim_plant(PARAM, MEMBER)                \
    MEMBER(S, const tt_plant_model *, model, 1, 1, "", "")  \
    MEMBER(S, const void *, params, 1, 1, "", "")           \
    MEMBER(S, void *, work, 1, 1, "", "")
TT_STRUCT(tt_sim_plant);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_PLANT_MODEL_H */

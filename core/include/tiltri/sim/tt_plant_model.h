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

#include "tiltri/tt_types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_SIM_NX_MAX 32 /* the largest plant state the loop carries              */
#define TT_SIM_NU_MAX 8  /* the largest plant input (held over a controller sample) */

/* What the loop logs of a plant at a sample; members a plant does not have stay 0. */
typedef struct {
    double position[3];    /* NED position                                 [m]      */
    double velocity[3];    /* NED velocity                                 [m/s]    */
    double rotor_speed[3]; /* rotor speeds                                 [rad/s]  */
    double tilt[3];        /* tilt angles (0 without a servo)              [rad]    */
    double thrust[3];      /* rotor thrusts                                [N]      */
    double wrench[4];      /* [T; tau] the actuators produce now           [N, N m] */
} tt_plant_record;

/* What the vehicle's sensors would measure if they were perfect (tt_sensors.h). */
typedef struct {
    double Z[3];              /* attitude [phi, theta, psi]                    [rad]    */
    double Omega[3];          /* body rates                                    [rad/s]  */
    double specific_force[3]; /* body FRD: what an accelerometer reads, (a - g) in body axes;
                               * (0, 0, -g) at rest level                       [m/s^2]  */
} tt_truth;

typedef struct {
    const char *name;   /* the plant's name in the registry                           */
    int nx;             /* state size, 7..TT_SIM_NX_MAX; x[0..6] = [Z, Omega, zeta]    */
    int nu;             /* input size, 1..TT_SIM_NU_MAX                                */
    unsigned long work_size; /* bytes of the caller-owned work area                    */
    /* Validate params: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member. */
    tt_status (*check)(const void *params, const char **field);
    /* Before the first step of a run with plant step h [s]. */
    void (*start)(const void *params, double h, void *work);
    /* At each controller sample k (time t [s]), after the input is computed and before the plant
     * steps: discrete events of the plant (actuators that follow their commands exactly, a servo
     * that sticks at onset); may change x. */
    void (*sample)(const void *params, void *work, double t, const double *input, double *x);
    /* What the loop logs of the plant at the state x with the input held. */
    void (*record)(const void *params, const void *work, const double *x, const double *input,
                   tt_plant_record *rec);
    /* One step of h [s], plant step index i (t = i h), input held: TT_OK or TT_ERR_PLANT_NONFINITE
     * (x is still overwritten; the loop keeps the previous state). */
    tt_status (*step)(const void *params, void *work, long i, double h, const double *input, double *x);
    /* The true signals the sensors see at state x. */
    void (*truth)(const void *params, const void *work, const double *x, tt_truth *tr);
} tt_plant_model;

/* A plant instance: the model, its params and its work area. */
typedef struct {
    const tt_plant_model *model;
    const void *params;
    void *work;
} tt_sim_plant;

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_PLANT_MODEL_H */

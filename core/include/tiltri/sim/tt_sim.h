/*
 * tt_sim.h - the digital closed loop, the one loop of the project for every plant
 * (tt_plant_model.h): plant by fixed-step RK4, controller sampled every `substeps`
 * plant steps with zero-order hold on the plant input.
 *
 * Sample k (k = 0..n_samples) is at t_k = k * substeps * plant_dt. At each
 * sample the controller reads the plant's attitude block and the command,
 * returns u_k and advances its own states once; the actuation stage (none:
 * the plant input is u_k; the vehicle: thrust command and allocator) turns it
 * into the plant input; row k of the log is written; then the plant integrates
 * to t_{k+1} with that input held. The run stops early, with a status and the
 * time and plant state at the stop, when the controller or the actuation fails
 * or the plant state becomes non-finite.
 */
#ifndef TILTRI_TT_SIM_H
#define TILTRI_TT_SIM_H

#include "tiltri/sim/tt_command.h"
#include "tiltri/world/tt_plant.h"
#include "tiltri/sim/tt_plant_model.h"
#include "tiltri/sim/tt_sensing.h"
#include "tiltri/flight/tt_rastc.h"
#include "tiltri/flight/tt_smc.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Any controller: the laws of the core, or one supplied from outside (a Python prototype through
 * the binding, or a user's compiled law: docs/user_laws.md). The loop sets every member of *out
 * to 0 before each call, so a law may fill u alone; TT_OK, or any other status to stop the run. */
typedef tt_status (*tt_ctrl_step_fn)(const void *params, void *state, const tt_meas *m,
                                     const tt_ref *ref, tt_real dt, tt_output *out);

typedef struct {
    tt_ctrl_step_fn step;
    const void *params;
    void *state;
    const tt_real *weights; /* optional values logged each sample (NN weights), or NULL */
    int n_weights;          /* how many                                                  */
} tt_controller;

/* Fill c with the RASTC (or RASTC without CUC, by p->cuc) adapter; weights = Theta_hat. */
void tt_controller_rastc(tt_controller *c, const tt_rastc_params *p, tt_rastc_state *s);
/* Fill c with the SMC adapter; no weights. */
void tt_controller_smc(tt_controller *c, const tt_smc_params *p, tt_smc_state *s);

typedef struct {
    double plant_dt;    /* RK4 step h > 0                                     [s] */
    int substeps;       /* plant steps per controller sample, >= 1                */
    long n_samples;     /* samples after t = 0; the log has n_samples + 1 rows    */
    tt_command command; /* attitude command                                      */
    int compute_delay;  /* 1: the input computed at sample k acts from sample k + 1 (one sample of
                         * computation delay; the first input acts over the first two samples)   */
} tt_sim_params;

/* Caller-owned output buffers; any pointer may be NULL to skip it. Row k of a signal starts
 * at ptr + k * stride (stride 0: packed, i.e. 3 for vectors, 1 for scalars, n_weights for the
 * weights); a stride that interleaves every signal in one row-major table writes a single
 * memory stream, which is faster than many. */
typedef struct {
    long stride;     /* doubles from one row to the next; 0: packed        */
    double *t;       /* (rows)        sample time                [s]     */
    double *Z;       /* (rows, 3)     attitude                   [rad]   */
    double *Omega;   /* (rows, 3)     body rate                  [rad/s] */
    double *zeta;    /* (rows)        unmodeled dynamics state   [-]     */
    double *y_d;     /* (rows, 3)     command                    [rad]   */
    double *u;       /* (rows, 3)     commanded torque           [N m]   */
    double *e1;      /* (rows, 3)                                [rad]   */
    double *e2;      /* (rows, 3)                                [rad/s] */
    double *v;       /* (rows, 3)     robust term                [rad/s^2] */
    double *th1_hat; /* (rows)                                   [-]     */
    double *th2_hat; /* (rows)                                   [-]     */
    double *r;       /* (rows)        dynamic signal             [-]     */
    double *theta_norm; /* (rows)     |Theta_hat|_F              [N m]   */
    double *weights; /* (rows, n_weights) or NULL                        */
    /* the plant's record (tt_plant_record) and the actuation's (tt_actuation_record) */
    double *position;    /* (rows, 3)  NED position                  [m]      */
    double *velocity;    /* (rows, 3)  NED velocity                  [m/s]    */
    double *rotor_speed; /* (rows, 3)                                [rad/s]  */
    double *tilt;        /* (rows, 3)                                [rad]    */
    double *thrust;      /* (rows, 3)                                [N]      */
    double *wrench;      /* (rows, 4)  [T; tau] produced             [N, N m] */
    double *wrench_cmd;  /* (rows, 4)  [T; tau] demanded             [N, N m] */
    double *alloc_error; /* (rows, 4)  allocated - demanded          [N, N m] */
    double *saturated;   /* (rows)     1 when an actuator limit was active, else 0 */
    /* the sensing stage's record (tt_sensing_record); without one, the truth */
    double *gyro;              /* (rows, 3)  gyro as measured           [rad/s] */
    double *attitude_estimate; /* (rows, 3)  attitude the law received  [rad]   */
} tt_log;

/* What an actuation stage reports at a sample (logged). */
typedef struct {
    double wrench_cmd[4];  /* [T; tau] demanded of the actuators          [N, N m] */
    double alloc_error[4]; /* the allocator's achieved - demanded wrench   [N, N m] */
    int saturated;         /* 1 when an actuator limit was active                  */
} tt_actuation_record;

/* Between the law and the plant: from the law's output and the plant state x at time t [s] to
 * the plant input (the plant's nu values). NULL in tt_sim_run: the input is the torque u. */
typedef struct {
    tt_status (*step)(const void *params, void *state, double t, const double *x, const tt_output *out,
                      double *input, tt_actuation_record *rec);
    const void *params;
    void *state;
} tt_actuation;

typedef struct {
    int status;                   /* tt_status of the run                           */
    long rows;                    /* log rows written                               */
    double t_stop;                /* time of the last finite plant state      [s]   */
    double x_stop[TT_SIM_NX_MAX]; /* that state (the plant's nx values)             */
    int nonfinite;                /* TT_ERR_PLANT_NONFINITE: bit q set when state q became
                                   * NaN/Inf in the step after t_stop; 0 otherwise  */
} tt_sim_report;

/* Run the closed loop of plant from state x0 (plant->model->nx values). The controller, and the
 * sensing and actuation stages when not NULL, must be initialised; the plant's work area is
 * started here. */
tt_status tt_sim_run(const tt_sim_params *sp, const tt_sim_plant *plant, const double *x0, const tt_sensing *sens,
                     const tt_controller *c, const tt_actuation *act, const tt_log *log, tt_sim_report *rep);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_SIM_H */

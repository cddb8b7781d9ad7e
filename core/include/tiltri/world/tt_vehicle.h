/*
 * tt_vehicle.h - the rotor-level tilt tri-rotor (simulated world): a 6-DOF rigid body driven by
 * up to three rotors with first-order motors and optional tilt servos, with the paper's
 * disturbance d_tau, uncertainty Lambda and unmodeled dynamics zeta acting as external torques.
 *
 * State (TT_VEHICLE_NX = 20): [Z (3) rad, Omega (3) rad/s, zeta (1) | p (3) NED position m,
 * v (3) NED velocity m/s | w (3) rotor speeds rad/s | alpha (3) tilt angles rad | soc (1) the
 * battery's state of charge, constant without a battery]. The first
 * block is the attitude plant's state, so the law's measurement is the same on both plants.
 * Input (TT_VEHICLE_NU = 6): [w_cmd (3) rad/s, alpha_cmd (3) rad], held over a controller sample.
 *
 *   p_dot = v,  v_dot = g e3 + R_nb(Z) F / m            (NED, e3 down; R_nb = Rz(psi) Ry(theta) Rx(phi))
 *   attitude block: (1)-(5) of the paper with tau = M   (plant.c)
 *   a_i = cos(alpha_i) a0_i + sin(alpha_i) (h_i x a0_i)
 *   T_i = eta_i k_f w_i |w_i|;  F = sum T_i a_i;  M = sum T_i (r_i x a_i) - s_i eta_i k_m w_i |w_i| a_i
 *   w_i_dot = (clip(w_cmd_i) - w_i) / (tau_up if the command is above w_i, else tau_down)
 *   alpha_i_dot = clip((clip(alpha_cmd_i [+ bias]) - alpha_i) / tau_servo, -rate_i, rate_i)
 *
 * The air and the rotors' inertia, each switched on by its own flag (off: the terms are absent,
 * bit for bit). With the air velocity u = R_nb' (v - w) in body axes, w the wind (tt_wind.h,
 * held over a plant step), and the hub's u_i = u + Omega x r_i:
 *   drag:  D_i = -k_h |w_i| (u_i - (u_i . a_i) a_i)  at the hub, D_b = -rho/2 C_dA (.) u |u|  at the CG,
 *          F += sum D_i + D_b,  M += sum r_i x D_i
 *   rotor inertia: h = J_r sum s_i w_i a_i,  M -= J_r sum s_i (w_i_dot a_i + w_i a_i_dot) + Omega x h,
 *          a_i_dot = alpha_i_dot (cos(alpha_i) (h_i x a0_i) - sin(alpha_i) a0_i)
 * The accelerometer reads (F, drag included) / m.
 * Battery (flag battery): a Thevenin pack of `cells` LiPo cells, E = cells E_cell(soc) (the
 * open-circuit curve of vehicle.c), internal resistance R. The motors draw P = sum eta_i k_m |w_i|^3
 * / eta_m (shaft power over efficiency), the avionics i_aux: V = (E' + sqrt(E'^2 - 4 R P)) / 2 with
 * E' = E - R i_aux (V = E'/2 where the pack cannot deliver P), I = P / V + i_aux,
 * soc_dot = -I / (3600 capacity). Each rotor's top speed is min(w_max, KV V), KV in rad/s/V, the
 * voltage taken at the start of each plant step and held over it.
 * Ground (flag ground): a plane ground_height below the start; the step whose end state is at or
 * below it returns TT_STOP_LANDED when |v| <= land_speed and acos(cos(phi) cos(theta)) <= land_tilt
 * there, else TT_STOP_CRASHED: the run ends at that state.
 *
 * With ideal = 1 the actuators follow their commands exactly at each sample (w may be negative,
 * no limits): the verification mode in which every commanded wrench is produced.
 * Faults are piecewise constant from their onset (a change applies from the first plant step
 * that starts at or after it): rotor effectiveness eta_i in [0, 1]; a servo stuck at its angle at
 * onset, stuck at a given angle, biased, or rate-limited more.
 */
#ifndef TILTRI_TT_VEHICLE_H
#define TILTRI_TT_VEHICLE_H

#include "tiltri/tt_params.h"
#include "tiltri/world/tt_plant.h"
#include "tiltri/world/tt_wind.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_VEHICLE_MAX_ROTORS 3
#define TT_VEHICLE_NX 20
#define TT_VEHICLE_NU 6
#define TT_VEHICLE_MAX_FAULTS 16 /* distinct onset times of rotor and servo faults */

/* What a servo does from a fault's onset on. */
typedef enum {
    TT_SERVO_HEALTHY = 0,
    TT_SERVO_STUCK = 1,    /* stays at its angle at onset                           */
    TT_SERVO_STUCK_AT = 2, /* jumps to value [rad] at onset and stays there         */
    TT_SERVO_BIAS = 3,     /* tracks the command + value [rad]                      */
    TT_SERVO_RATE = 4      /* rate limit replaced by value [rad/s] (> 0)            */
} tt_servo_fault;

#define TT_TABLE_tt_vehicle_params(PARAM, MEMBER)                                                                   \
    MEMBER(S, tt_plant_params, att, 1, 1, "", "J, d_tau, Lambda, zeta of the paper; K_u = 1, tau_f = 0, no events") \
    PARAM(S, double, mass, 1, 1, "kg", (2.5), 0, TT_INF, TT_OPEN, "vehicle.mass_kg", "the vehicle's mass m")        \
    MEMBER(S, double, g, 1, 1, "m/s^2", "gravity: standard gravity")                                                \
    MEMBER(S, int, n_rotors, 1, 1, "-", "1..TT_VEHICLE_MAX_ROTORS: the number of vehicle.airframe.rotors")          \
    /* per rotor i, from the airframe's [[rotors]] (a key with rotors[] sets rotor i from table i) */               \
    PARAM(A, double, pos, TT_VEHICLE_MAX_ROTORS, 3, "m", (TT_REQUIRED), -TT_INF, TT_INF, TT_OPEN,                   \
          "vehicle.airframe.rotors[].position_m", "hub position r_i about the CG, body FRD")                        \
    PARAM(A, double, axis0, TT_VEHICLE_MAX_ROTORS, 3, "-", (0, 0, -1), -TT_INF, TT_INF, TT_OPEN,                    \
          "vehicle.airframe.rotors[].axis", "thrust axis a0_i at tilt 0 (normalised)")                              \
    PARAM(A, double, hinge, TT_VEHICLE_MAX_ROTORS, 3, "-", (0), -TT_INF, TT_INF, TT_OPEN,                           \
          "vehicle.airframe.rotors[].hinge", "servo hinge h_i (normalised), perpendicular to a0_i; 0: no servo")    \
    PARAM(V, double, spin, TT_VEHICLE_MAX_ROTORS, 1, "-", (TT_REQUIRED), -1, 1, TT_CLOSED,                          \
          "vehicle.airframe.rotors[].spin", "s_i = +1 or -1: +1 turns positively about its axis")                   \
    PARAM(S, double, k_f, 1, 1, "N s^2", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "vehicle.airframe.k_f_n_s2",            \
          "thrust coefficient, T = k_f w |w|")                                                                      \
    PARAM(S, double, k_m, 1, 1, "N m s^2", (TT_REQUIRED), 0, TT_INF, TT_HI_OPEN,                                    \
          "vehicle.airframe.k_m_n_m_s2", "reaction torque coefficient")                                             \
    PARAM(S, double, w_min, 1, 1, "rad/s", (TT_REQUIRED), 0, TT_INF, TT_HI_OPEN,                                    \
          "vehicle.airframe.rotor_speed_min_rad_s", "lowest rotor speed")                                           \
    PARAM(S, double, w_max, 1, 1, "rad/s", (TT_REQUIRED), 0, TT_INF, TT_OPEN,                                       \
          "vehicle.airframe.rotor_speed_max_rad_s", "highest rotor speed, above w_min")                             \
    PARAM(S, double, tau_up, 1, 1, "s", (TT_REQUIRED), 0, TT_INF, TT_OPEN,                                          \
          "vehicle.airframe.motor_time_constant_up_s", "motor time constant speeding up")                           \
    PARAM(S, double, tau_down, 1, 1, "s", (TT_REQUIRED), 0, TT_INF, TT_OPEN,                                        \
          "vehicle.airframe.motor_time_constant_down_s", "motor time constant slowing down")                        \
    PARAM(V, double, tilt_min, TT_VEHICLE_MAX_ROTORS, 1, "rad", (0), -TT_INF, TT_INF, TT_OPEN,                      \
          "vehicle.airframe.rotors[].tilt_min_deg", "lowest servo tilt")                                            \
    PARAM(V, double, tilt_max, TT_VEHICLE_MAX_ROTORS, 1, "rad", (0), -TT_INF, TT_INF, TT_OPEN,                      \
          "vehicle.airframe.rotors[].tilt_max_deg", "highest servo tilt, at least tilt_min")                        \
    PARAM(S, double, tau_servo, 1, 1, "s", (TT_REQUIRED), 0, TT_INF, TT_OPEN,                                       \
          "vehicle.airframe.servo_time_constant_s", "servo time constant")                                          \
    PARAM(V, double, rate_max, TT_VEHICLE_MAX_ROTORS, 1, "rad/s", (TT_REQUIRED), 0, TT_INF, TT_OPEN,                \
          "vehicle.airframe.servo_rate_limit_deg_s", "servo rate limit (one value, every servo)")                   \
    PARAM(S, int, ideal, 1, 1, "-", (0), 0, 1, TT_CLOSED, "vehicle.actuators.ideal",                                \
          "1: motors and servos follow their commands exactly, without limits")                                     \
    /* the air and the rotors' inertia (docs/vehicle.md): each term off by default */                               \
    PARAM(S, int, drag, 1, 1, "-", (0), 0, 1, TT_CLOSED, "world.drag",                                              \
          "1: rotor drag and body drag against the air-relative velocity (the wind acts through them)")             \
    PARAM(S, int, rotor_inertia, 1, 1, "-", (0), 0, 1, TT_CLOSED, "world.rotor_inertia",                            \
          "1: the rotors' angular momentum: gyroscopic, spin-up and tilt-rate torques")                             \
    PARAM(S, double, rho, 1, 1, "kg/m^3", (1.225), 0, TT_INF, TT_OPEN, "world.air_density_kg_m3",                   \
          "air density (ISA sea level)")                                                                            \
    PARAM(S, double, k_h, 1, 1, "N s^2/m", (0), 0, TT_INF, TT_HI_OPEN, "vehicle.airframe.rotor_drag_n_s2_m",        \
          "rotor (H-force) drag: D_i = -k_h |w_i| v_perp, v_perp the hub's air velocity across the rotor axis")      \
    PARAM(V, double, cda, 3, 1, "m^2", (0), 0, TT_INF, TT_HI_OPEN, "vehicle.airframe.body_drag_area_m2",            \
          "C_d A of the body per body axis FRD: D_b = -rho/2 C_dA v |v|")                                           \
    PARAM(S, double, J_r, 1, 1, "kg m^2", (0), 0, TT_INF, TT_HI_OPEN, "vehicle.airframe.rotor_inertia_kg_m2",       \
          "each rotor's inertia about its axis (propeller and motor bell)")                                         \
    MEMBER(S, tt_wind_params, wind, 1, 1, "", "the wind at the vehicle (tt_wind.h), acting through the drag")       \
    PARAM(S, int, battery, 1, 1, "-", (0), 0, 1, TT_CLOSED, "world.battery",                                        \
          "1: the rotors draw on a battery whose voltage sags with the current and sets their top speed")           \
    PARAM(S, int, cells, 1, 1, "-", (6), 1, 14, TT_CLOSED, "vehicle.battery.cells", "LiPo cells in series (S)")      \
    PARAM(S, double, capacity, 1, 1, "A h", (10), 0, TT_INF, TT_OPEN, "vehicle.battery.capacity_ah",                 \
          "capacity from full to empty")                                                                            \
    PARAM(S, double, resistance, 1, 1, "ohm", (0.025), 0, TT_INF, TT_HI_OPEN, "vehicle.battery.resistance_ohm",      \
          "internal resistance of the pack (and its leads)")                                                        \
    PARAM(S, double, soc0, 1, 1, "-", (1), 0, 1, TT_LO_OPEN, "vehicle.battery.initial_soc",                         \
          "state of charge at t = 0 (1: full)")                                                                     \
    PARAM(S, double, i_aux, 1, 1, "A", (0.5), 0, TT_INF, TT_HI_OPEN, "vehicle.battery.avionics_current_a",          \
          "current of everything but the motors")                                                                   \
    PARAM(S, double, kv, 1, 1, "rpm/V", (600), 0, TT_INF, TT_OPEN, "vehicle.airframe.motor_kv_rpm_v",               \
          "the motors' speed per volt under the propeller's load: top speed KV V")                                  \
    PARAM(S, double, eta_m, 1, 1, "-", (0.8), 0, 1, TT_LO_OPEN, "vehicle.airframe.motor_efficiency",                \
          "shaft power over electrical power of a motor and its ESC")                                               \
    PARAM(S, int, ground, 1, 1, "-", (0), 0, 1, TT_CLOSED, "world.ground",                                          \
          "1: a ground plane; touching it ends the run, landed (slow and level) or crashed")                        \
    PARAM(S, double, ground_height, 1, 1, "m", (10), 0, TT_INF, TT_OPEN, "world.ground_height_m",                   \
          "height of the vehicle's start above the ground plane")                                                   \
    PARAM(S, double, land_speed, 1, 1, "m/s", (1), 0, TT_INF, TT_OPEN, "world.landing_speed_m_s",                   \
          "a touchdown at a speed |v| up to this (and level) is a landing")                                         \
    PARAM(S, double, land_tilt, 1, 1, "rad", (0.17453292519943295), 0, 1.5707963267948966, TT_LO_OPEN,              \
          "world.landing_tilt_deg", "... with a tilt acos(cos(phi) cos(theta)) up to this")                          \
    /* rotor and servo faults: vehicle.faults, as a schedule */                                                     \
    MEMBER(S, int, n_faults, 1, 1, "-", "0..TT_VEHICLE_MAX_FAULTS")                                                 \
    MEMBER(V, double, fault_t, TT_VEHICLE_MAX_FAULTS, 1, "s", "onsets, strictly increasing")                        \
    MEMBER(A, double, fault_eta, TT_VEHICLE_MAX_FAULTS, TT_VEHICLE_MAX_ROTORS, "-",                                 \
          "rotor effectiveness from then, [0, 1]")                                                                  \
    MEMBER(A, int, fault_servo, TT_VEHICLE_MAX_FAULTS, TT_VEHICLE_MAX_ROTORS, "-", "tt_servo_fault from then")      \
    MEMBER(A, double, fault_servo_value, TT_VEHICLE_MAX_FAULTS, TT_VEHICLE_MAX_ROTORS, "rad, rad/s",                \
          "its value: an angle, or a rate")
TT_STRUCT(tt_vehicle_params);

typedef struct {
    tt_attitude_work att;  /* the time-only inputs                                      */
    int fault_k;           /* fault changes applied so far                              */
    double stuck[TT_VEHICLE_MAX_ROTORS]; /* angle of a stuck servo                 [rad] */
    /* the rotors' geometry, constant over a run (set by start): with b_i = h_i x a0_i, the
     * axis a_i = c a0_i + s b_i and the moment per unit thrust r_i x a_i - spin_i (k_m / k_f) a_i
     * = c m0_i + s m1_i */
    int servo[TT_VEHICLE_MAX_ROTORS];      /* 1: rotor i has a tilt servo              */
    double a0[TT_VEHICLE_MAX_ROTORS][3];   /* a0_i (0 past n_rotors)              [-]  */
    double b[TT_VEHICLE_MAX_ROTORS][3];    /* h_i x a0_i (0 without servo)        [-]  */
    double m0[TT_VEHICLE_MAX_ROTORS][3];   /* r_i x a0_i - spin_i (k_m / k_f) a0_i [m]  */
    double m1[TT_VEHICLE_MAX_ROTORS][3];   /* r_i x b_i - spin_i (k_m / k_f) b_i  [m]  */
    /* reciprocals of the params the derivative divides by (set by start) */
    double Jinv[3];                        /* 1 / J                          [1/(kg m^2)] */
    double inv_mass;                       /* 1 / mass                            [1/kg] */
    double inv_tau_up, inv_tau_down;       /* 1 / tau_up, 1 / tau_down            [1/s]  */
    double inv_tau_servo;                  /* 1 / tau_servo                       [1/s]  */
    /* what the last step found at the state it ended in (the same operations at the same
     * values as the record, the truth and the next step would use, done once): valid while
     * that state's angles and rotor speeds and the faults in force are those it was taken at */
    int end_valid;                         /* 1: the members below hold               */
    int end_fault_k;                       /* fault_k they were taken with            */
    double end_x[9];                       /* Z [rad], w [rad/s], alpha [rad] of that state */
    double end_sin[6], end_cos[6];         /* of phi, theta, psi, alpha_1..3       [-]  */
    double end_F[3];                       /* rotor force there, body              [N]  */
    double end_M[3];                       /* rotor moment there, body             [N m] */
    tt_wind_state wind;                    /* the wind block (drag on)                    */
    double ground_down;                    /* the ground plane's NED down, set at step 0   [m]  */
    double wind_now[3];                    /* the wind at the state's time, NED    [m/s]  */
} tt_vehicle_work;

/* Check params: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member. */
tt_status tt_vehicle_check(const tt_vehicle_params *p, const char **field);

/* Force F (body, 3) [N] and moment M (body, 3) [N m] of the rotors at speeds w and tilts alpha,
 * with rotor effectiveness eta (NULL: healthy). */
void tt_vehicle_wrench(const tt_vehicle_params *p, const double w[3], const double alpha[3], const double *eta,
                       double F[3], double M[3]);

/* dx/dt (19) at state x with input u (6) held, faults of schedule entry fault_k in force. */
void tt_vehicle_deriv(const tt_vehicle_params *p, const tt_vehicle_work *w, const tt_plant_exo *e,
                      const double x[TT_VEHICLE_NX], const double u[TT_VEHICLE_NU], double dx[TT_VEHICLE_NX]);

extern const tt_plant_model tt_vehicle_model;

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_VEHICLE_H */

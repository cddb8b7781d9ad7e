/*
 * tt_vehicle_fcs.h - what the flight controller of the rotor-level vehicle does around the attitude
 * law: the outer loops before it (the guide) and the actuation after it.
 *
 * Attitude flight (stack = 0, the paper's studies): the command is the law's reference; each sample
 * the thrust command (tt_thrust.h) comes from the attitude and the true down position and velocity,
 * joins the law's torque as the demand [T; tau], and is allocated to rotor speeds and tilts
 * (tt_alloc.h). The vehicle's input is [w_cmd (3), tilt_cmd (3)] (tt_vehicle.h).
 *
 * The position flight stack (stack = 1), each controller sample:
 *   guide (before the law): the mission (tt_mission.h) gives the position set-point from the time
 *     and the navigation position; the position loop (tt_posctl.h) turns it into the collective
 *     thrust, the body horizontal force on its force axes and the attitude set-point, whose filtered
 *     form (y_d, y_d_dot, y_d_ddot) replaces the command as the law's reference. Navigation (nav):
 *     nav = 0 (truth): the plant's true position and velocity and the measured specific force (the
 *       attitude is the law's measurement: the estimator's when one runs);
 *     nav = 1 (the navigation filter, below): the filter's position, velocity and attitude, and the
 *       guide replaces the law's measurement with the filter's attitude and rate.
 *   actuation (after the law): the actuators' feedback (tt_telemetry.h: servo angles, rotor speeds,
 *     with noise) and the IMU feed the fault detector (tt_fdi.h); the demand
 *     [T; tau; F_x; F_y] is allocated (tt_alloc_step6):
 *       passive (active = 0): with the airframe model as built, fault-blind: every rotor healthy,
 *         every servo where it was told to go;
 *       active (active = 1): the allocator's params reconfigured from what the detector declared:
 *         a faulty rotor's estimated effectiveness (relative to the other rotors': the common part is
 *         the position loop's, tt_fdi.h), a stuck or slow servo locked at its measured angle (a slow
 *         servo in the attitude loop limit-cycles: held, it is a fixed rotor the allocator knows), the
 *         measured servo angles (tt_alloc.h, "servo feedback"), roll and pitch first, then thrust within
 *         the position loop's thrust range, then yaw (yaw_last), and the axes the airframe has left
 *         (partial). When the allocator reports an axis it cannot produce, the stack gives up yaw
 *         (its set-point follows the measured yaw) and, with land_on_lost, lands where it is.
 *
 * Navigation as on a flight controller (nav = 1, with the stack or without it: in attitude flight the
 * guide runs the navigation alone, the command stays the law's reference and the thrust command keeps
 * the true height), each controller sample k at t_k, dt = the controller period, N = nav_decimation
 * (the filter's rate is 1 / (N dt): 250 Hz at 1 kHz, N = 4):
 *   start (k = 0): the filter (tt_eskf.h) is reset at the true state (q of the true Euler angles,
 *     the true position and velocity, zero biases): a flight controller aligned on the ground.
 *   filter step: when N raw IMU samples (m->gyro, m->accel: the sensors' raw readings, before any
 *     low-pass) have been summed (those of samples k-N .. k-1), tt_eskf_predict runs on their mean
 *     with dt_f = N dt; each sample stands for the interval [t_j, t_j + dt] (forward Euler), so the
 *     filter's output is at t_k exactly. Then sample k's IMU is added to the next sum.
 *   sensors (the simulated world, tt_navsensors.h), stepped on the truth of the sample (Euler
 *     x[0..2], position x[7..9], velocity x[10..12], t_k); a new reading is handed to the filter
 *     with its delay in filter samples, d = floor(delay / N + 1/2) (delay in controller samples),
 *     which must not exceed the horizon eskf.delay (checked at init):
 *       GNSS: position + gnss.home (back to the world frame the filter runs in) and velocity;
 *       baro: the altitude up;
 *       mag: a heading from the body field m with the law's current roll phi and pitch theta
 *         (the filter's): levelled, a = Rx(phi) m, m' = Ry(theta) a, psi_m = atan2(-m'_y, m'_x),
 *         then yaw = psi_m + mag.declination (east of true north positive: a field pointing east
 *         of north reads psi - D, tt_navsensors.h), fused by tt_eskf_fuse_mag_yaw.
 *     The declination is the place's (a flight controller's magnetic model); hard and soft iron and
 *     disturbances are not compensated (the gate rejects what does not fit).
 *   the law's measurement: Z = the Euler angles of q_n, propagated each sample by the bias-corrected
 *     gyro of the previous sample, q_n <- q_n (x) q{(gyro_{k-1} - b_g) dt} (the filter's own
 *     forward-Euler step at the controller rate: holding the output would hand the law an attitude
 *     up to (N - 1) dt old, a lag inside the attitude loop), and drawn to the filter's output q_o:
 *       nav_att_tau = 0: q_n = q_o at each filter step (a fusion between steps, only while the
 *         horizon's buffer fills, moves q_n by the change it made to the output, q_n <- q_o' q_o^-1 q_n);
 *       nav_att_tau > 0 (EKF2's output tracking): at each filter step, after this sample's
 *         propagation, q_n <- q_n (x) q{g e}, e = 2 sgn(d_w) (d_x, d_y, d_z) with d = q_n^-1 (x) q_o
 *         (the small-angle rotation from q_n to the output), g = min(1, N dt / nav_att_tau): a
 *         first-order tracking of time constant nav_att_tau, so a fusion's correction reaches the
 *         law spread over it instead of as a step. (EKF2 applies 0.5 dt / delay of the error per
 *         update, a time constant of about twice the delay, because it compares at the delayed
 *         horizon; q_n is compared with the output now, so the loop has no delay.)
 *     Omega = the sensing stage's low-passed gyro (m->gyro_filtered) - b_g.
 *   the position loop's nav: the filter's output position and velocity (held between steps; the
 *     mission's position too), Z as the law's, and the kinematic acceleration for the hover-thrust
 *     estimator R(q_n) (m->accel - b_a) + g e_z.
 *   record: nav_position, nav_velocity (the output), nav_attitude (Z), nav_std (the horizon's std of
 *     attitude, velocity, position), nav_bias and nav_bias_std (the horizon's GNSS position bias
 *     N, E, D and baro bias, and their std), nav_gnss_ratio (the largest of the last GNSS fusion's 6
 *     test ratios), nav_status (the filter's status word).
 */
#ifndef TILTRI_TT_VEHICLE_FCS_H
#define TILTRI_TT_VEHICLE_FCS_H

#include "tiltri/tt_params.h"
#include "tiltri/flight/tt_alloc.h"
#include "tiltri/flight/tt_eskf.h"
#include "tiltri/flight/tt_fdi.h"
#include "tiltri/flight/tt_mission.h"
#include "tiltri/flight/tt_posctl.h"
#include "tiltri/sim/tt_sim.h"
#include "tiltri/flight/tt_thrust.h"
#include "tiltri/world/tt_navsensors.h"
#include "tiltri/world/tt_telemetry.h"
#include "tiltri/world/tt_vehicle.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_TABLE_tt_vehicle_fcs_params(PARAM, MEMBER)                                                            \
    MEMBER(S, tt_thrust_params, thrust, 1, 1, "", "collective thrust command of attitude flight")               \
    MEMBER(S, tt_alloc_params, alloc, 1, 1, "", "the allocator's model of the airframe")                        \
    MEMBER(S, int, stack, 1, 1, "", "0: attitude flight; 1: the position flight stack")                          \
    MEMBER(S, double, dt, 1, 1, "s", "controller period (the stack's outer loops)")                              \
    MEMBER(S, tt_posctl_params, posctl, 1, 1, "", "position and velocity control")                               \
    MEMBER(S, tt_mission_params, mission, 1, 1, "", "the mission")                                               \
    MEMBER(S, tt_fdi_params, fdi, 1, 1, "", "fault detection and isolation")                                     \
    MEMBER(S, tt_telemetry_params, telemetry, 1, 1, "", "the actuators' feedback (simulated world)")             \
    PARAM(S, int, active, 1, 1, "-", (0), 0, 1, TT_CLOSED, "",                                                   \
      "0: passive (fault-blind allocation); 1: active (fault_tolerance.allocation)")                             \
    PARAM(S, int, land_on_lost, 1, 1, "-", (1), 0, 1, TT_CLOSED, "fault_tolerance.land_on_lost_axis",           \
      "1: land when the allocator reports an axis it cannot produce")                                            \
    PARAM(S, tt_real, eta_lost, 1, 1, "-", (0.1), 0, 1, TT_CLOSED, "fault_tolerance.effectiveness_lost",        \
      "a faulty rotor whose estimate falls below it is left out (eta 0)")                                        \
    PARAM(S, int, nav, 1, 1, "-", (0), 0, 1, TT_CLOSED, "",                                                       \
      "0: the stack navigates on the truth; 1: on the navigation filter (navigation.filter)")                   \
    PARAM(S, int, nav_decimation, 1, 1, "controller samples", (4), 1, 100, TT_CLOSED,                            \
      "navigation.decimation_samples", "controller samples per filter step N (the IMU is averaged over them)")  \
    PARAM(S, tt_real, nav_att_tau, 1, 1, "s", (0.1), 0, TT_INF, TT_HI_OPEN, "navigation.output_attitude_tau_s",   \
      "time constant with which the law's attitude q_n tracks the filter's output (0: it takes the output at once)") \
    MEMBER(S, tt_eskf_params, eskf, 1, 1, "", "the navigation filter (nav = 1)")                                  \
    MEMBER(S, tt_gnss_params, gnss, 1, 1, "", "the GNSS receiver (simulated world)")                             \
    MEMBER(S, tt_baro_params, baro, 1, 1, "", "the barometer (simulated world)")                                 \
    MEMBER(S, tt_mag_params, mag, 1, 1, "", "the magnetometer (simulated world)")
TT_STRUCT(tt_vehicle_fcs_params);

#define TT_TABLE_tt_vehicle_fcs_state(PARAM, MEMBER)                                               \
    MEMBER(S, tt_alloc_state, alloc, 1, 1, "", "")                                                 \
    MEMBER(S, tt_posctl_state, posctl, 1, 1, "", "")                                               \
    MEMBER(S, tt_mission_state, mission, 1, 1, "", "")                                             \
    MEMBER(S, tt_fdi_state, fdi, 1, 1, "", "")                                                     \
    MEMBER(S, tt_telemetry_state, telemetry, 1, 1, "", "")                                         \
    MEMBER(S, tt_alloc_params, reconfigured, 1, 1, "", "the active allocator's params")            \
    MEMBER(S, tt_fdi_output, fdi_out, 1, 1, "", "the detector's last output")                      \
    MEMBER(S, tt_real, T, 1, 1, "N", "collective thrust the guide set")                            \
    MEMBER(V, tt_real, force_body, 2, 1, "N", "body horizontal force the guide set")               \
    MEMBER(V, tt_real, gyro, 3, 1, "rad/s", "the rate the law read this sample")                   \
    MEMBER(V, tt_real, accel, 3, 1, "m/s^2", "the specific force measured this sample")            \
    MEMBER(V, tt_real, tilt_cmd, 3, 1, "rad", "the tilt command of the last sample")               \
    MEMBER(V, double, position_sp, 3, 1, "m", "the mission's position set-point")                  \
    MEMBER(S, double, hover_thrust, 1, 1, "N", "the position loop's hover-thrust estimate")        \
    MEMBER(S, int, lost, 1, 1, "", "axes the allocator reported lost (tt_alloc.h bits), latched") \
    MEMBER(S, int, started, 1, 1, "", "1 after the first actuation")                              \
    MEMBER(S, tt_eskf_state, eskf, 1, 1, "", "the navigation filter")                              \
    MEMBER(S, tt_gnss_state, gnss, 1, 1, "", "")                                                   \
    MEMBER(S, tt_baro_state, baro, 1, 1, "", "")                                                   \
    MEMBER(S, tt_mag_state, mag, 1, 1, "", "")                                                     \
    MEMBER(S, tt_eskf_output, nav_out, 1, 1, "", "the filter's output after its last call")       \
    MEMBER(V, tt_real, imu_sum, 6, 1, "rad/s; m/s^2", "raw gyro (3) and accel (3) summed since the last filter step") \
    MEMBER(S, int, imu_n, 1, 1, "-", "samples in the sum")                                         \
    MEMBER(V, tt_real, nav_q, 4, 1, "-", "q_n: the attitude the law reads, body to NED")            \
    MEMBER(V, tt_real, nav_Z, 3, 1, "rad", "its Euler angles")                                      \
    MEMBER(V, tt_real, gyro_prev, 3, 1, "rad/s", "the previous sample's raw gyro")                 \
    MEMBER(S, int, nav_started, 1, 1, "", "1 once the filter is aligned (the first guide)")
TT_STRUCT(tt_vehicle_fcs_state);

/* Validate every part (*field names the member, e.g. "thrust.kp", "alloc.yaw", "posctl.vel_p") and reset. */
tt_status tt_vehicle_fcs_init(const tt_vehicle_fcs_params *p, tt_vehicle_fcs_state *s, const char **field);

/* Fill a with the vehicle's flight control over p and s (its guide only with stack = 1). */
void tt_actuation_vehicle(tt_actuation *a, const tt_vehicle_fcs_params *p, tt_vehicle_fcs_state *s);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_VEHICLE_FCS_H */

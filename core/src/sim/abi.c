/* abi.c - the layout of every public struct (size, and offset and size of each member), so that
 * a binding can check its mirrors member by member instead of trusting a matching total size. */
#include <stddef.h>
#include <string.h>

#include "tiltri/tiltri.h"

typedef struct {
    const char *type;
    unsigned long size;
} abi_type;

#define T(t) {#t, sizeof(t)}
static const abi_type types[] = {
    T(tt_outer_params), T(tt_rastc_params), T(tt_rastc_state), T(tt_smc_params), T(tt_smc_state),
    T(tt_meas), T(tt_ref), T(tt_output), T(tt_controller), T(tt_plant_params), T(tt_command),
    T(tt_sim_params), T(tt_log), T(tt_sim_report), T(tt_law_info), T(tt_limit_info), T(tt_plant_info),
    T(tt_plant_model), T(tt_sim_plant), T(tt_actuation), T(tt_actuation_record), T(tt_plant_record), T(tt_attitude_work), T(tt_truth),
    T(tt_sensor3_params), T(tt_heading_params), T(tt_sensors_params), T(tt_lpf_params), T(tt_mahony_params),
    T(tt_sensing_params), T(tt_sensing), T(tt_sensing_state), T(tt_sensing_record),
    T(tt_vehicle_params), T(tt_thrust_params), T(tt_alloc_params), T(tt_alloc_output), T(tt_alloc_model), T(tt_alloc_state),
    T(tt_vehicle_fcs_params), T(tt_vehicle_fcs_state),
    T(tt_pid_params), T(tt_pid_state), T(tt_stsmc_params), T(tt_stsmc_state), T(tt_astsmc_params),
    T(tt_astsmc_state), T(tt_indi_params), T(tt_indi_state),
    T(tt_env_params), T(tt_env_state),
    T(tt_real),
};
#undef T

#define F(t, f) {#t, #f, offsetof(t, f), sizeof(((t *)0)->f)}
static const tt_abi_member fields[] = {
    F(tt_outer_params, J), F(tt_outer_params, k0), F(tt_outer_params, k1), F(tt_outer_params, k2),
    F(tt_outer_params, u_max), F(tt_outer_params, anti_windup),

    F(tt_rastc_params, outer), F(tt_rastc_params, ups1), F(tt_rastc_params, ups2), F(tt_rastc_params, kappa),
    F(tt_rastc_params, eps1), F(tt_rastc_params, gamma_th1), F(tt_rastc_params, th1_0),
    F(tt_rastc_params, n_nodes), F(tt_rastc_params, mu), F(tt_rastc_params, sigma),
    F(tt_rastc_params, Gamma_Theta), F(tt_rastc_params, lambda_Theta), F(tt_rastc_params, Theta0),
    F(tt_rastc_params, gamma0), F(tt_rastc_params, r0), F(tt_rastc_params, cuc),

    F(tt_rastc_state, e0), F(tt_rastc_state, th1_hat), F(tt_rastc_state, zint), F(tt_rastc_state, Theta_hat),
    F(tt_rastc_state, r), F(tt_rastc_state, u_last),

    F(tt_smc_params, outer), F(tt_smc_params, eta),
    F(tt_smc_state, e0), F(tt_smc_state, u_last),

    F(tt_meas, Z), F(tt_meas, Omega),
    F(tt_ref, yd), F(tt_ref, yd_dot), F(tt_ref, yd_ddot),
    F(tt_output, u), F(tt_output, e1), F(tt_output, e2), F(tt_output, v), F(tt_output, th1_hat),
    F(tt_output, th2_hat), F(tt_output, r), F(tt_output, theta_norm),
    F(tt_controller, step), F(tt_controller, params), F(tt_controller, state), F(tt_controller, weights),
    F(tt_controller, n_weights),

    F(tt_plant_params, J), F(tt_plant_params, K_u), F(tt_plant_params, tau_f), F(tt_plant_params, n_faults),
    F(tt_plant_params, fault_t), F(tt_plant_params, fault_K_u), F(tt_plant_params, fault_tau_f),
    F(tt_plant_params, dist_amp), F(tt_plant_params, dist_freq), F(tt_plant_params, dist_phase),
    F(tt_plant_params, dist_offset), F(tt_plant_params, lambda_coef), F(tt_plant_params, lambda_freq),
    F(tt_plant_params, lambda_zeta), F(tt_plant_params, zeta_decay), F(tt_plant_params, zeta_gain),
    F(tt_plant_params, zeta_forcing_amp), F(tt_plant_params, zeta_forcing_freq),

    F(tt_command, n_steps), F(tt_command, t_step), F(tt_command, value), F(tt_command, transition),
    F(tt_command, n_knots), F(tt_command, t_knot), F(tt_command, coef),
    F(tt_sim_params, plant_dt), F(tt_sim_params, substeps), F(tt_sim_params, n_samples),
    F(tt_sim_params, command), F(tt_sim_params, compute_delay),
    F(tt_log, stride), F(tt_log, t), F(tt_log, Z), F(tt_log, Omega), F(tt_log, zeta), F(tt_log, y_d),
    F(tt_log, u), F(tt_log, e1), F(tt_log, e2), F(tt_log, v), F(tt_log, th1_hat), F(tt_log, th2_hat),
    F(tt_log, r), F(tt_log, theta_norm), F(tt_log, weights), F(tt_log, position), F(tt_log, velocity),
    F(tt_log, rotor_speed), F(tt_log, tilt), F(tt_log, thrust), F(tt_log, wrench), F(tt_log, wrench_cmd),
    F(tt_log, alloc_error), F(tt_log, saturated), F(tt_log, gyro), F(tt_log, attitude_estimate),
    F(tt_sim_report, status), F(tt_sim_report, rows), F(tt_sim_report, t_stop), F(tt_sim_report, x_stop),
    F(tt_sim_report, nonfinite),

    F(tt_law_info, name), F(tt_law_info, summary), F(tt_law_info, params_type), F(tt_law_info, state_type),
    F(tt_law_info, params_size), F(tt_law_info, state_size), F(tt_law_info, setup), F(tt_law_info, paper),
    F(tt_pid_params, outer), F(tt_pid_params, att_p), F(tt_pid_params, yaw_weight), F(tt_pid_params, rate_max),
    F(tt_pid_params, rate_p), F(tt_pid_params, rate_i), F(tt_pid_params, rate_d), F(tt_pid_params, rate_ff),
    F(tt_pid_params, int_max), F(tt_pid_params, d_cutoff_hz),
    F(tt_stsmc_params, outer), F(tt_stsmc_params, k1), F(tt_stsmc_params, k2),
    F(tt_astsmc_params, outer), F(tt_astsmc_params, alpha_0), F(tt_astsmc_params, omega1),
    F(tt_astsmc_params, gamma1), F(tt_astsmc_params, mu), F(tt_astsmc_params, alpha_m), F(tt_astsmc_params, eta),
    F(tt_astsmc_params, eps), F(tt_astsmc_params, lambda),
    F(tt_indi_params, outer), F(tt_indi_params, cutoff_hz),
    F(tt_limit_info, name), F(tt_limit_info, value), F(tt_limit_info, what),
    F(tt_plant_info, name), F(tt_plant_info, nx), F(tt_plant_info, state_names), F(tt_plant_info, state_units),
    F(tt_plant_info, model), F(tt_plant_info, params_type),
    F(tt_plant_model, name), F(tt_plant_model, nx), F(tt_plant_model, nu), F(tt_plant_model, work_size),
    F(tt_plant_model, check), F(tt_plant_model, start), F(tt_plant_model, sample), F(tt_plant_model, record),
    F(tt_plant_model, step), F(tt_plant_model, truth), F(tt_truth, Z), F(tt_truth, Omega),
    F(tt_truth, specific_force),
    F(tt_sensor3_params, noise_density), F(tt_sensor3_params, bias), F(tt_sensor3_params, bias_walk),
    F(tt_sensor3_params, scale), F(tt_sensor3_params, period), F(tt_sensor3_params, delay),
    F(tt_sensor3_params, seed), F(tt_sensor3_params, stream),
    F(tt_heading_params, noise_density), F(tt_heading_params, bias), F(tt_heading_params, bias_walk),
    F(tt_heading_params, period), F(tt_heading_params, delay), F(tt_heading_params, seed),
    F(tt_heading_params, stream),
    F(tt_sensors_params, dt), F(tt_sensors_params, gyro), F(tt_sensors_params, accel), F(tt_sensors_params, heading),
    F(tt_lpf_params, cutoff_hz), F(tt_lpf_params, sample_hz),
    F(tt_mahony_params, k_P), F(tt_mahony_params, k_I), F(tt_mahony_params, w_heading), F(tt_mahony_params, g),
    F(tt_mahony_params, accel_band), F(tt_mahony_params, b0),
    F(tt_sensing_params, sensors), F(tt_sensing_params, lpf), F(tt_sensing_params, mahony),
    F(tt_sensing_params, estimator), F(tt_sensing, step), F(tt_sensing, params), F(tt_sensing, state),
    F(tt_sensing_record, gyro), F(tt_sensing_record, attitude_estimate),
    F(tt_sim_plant, model), F(tt_sim_plant, params), F(tt_sim_plant, work),
    F(tt_actuation, step), F(tt_actuation, params), F(tt_actuation, state),
    F(tt_actuation_record, wrench_cmd), F(tt_actuation_record, alloc_error), F(tt_actuation_record, saturated),
    F(tt_plant_record, position), F(tt_plant_record, velocity), F(tt_plant_record, rotor_speed),
    F(tt_plant_record, tilt), F(tt_plant_record, thrust), F(tt_plant_record, wrench),
    F(tt_vehicle_params, att), F(tt_vehicle_params, mass), F(tt_vehicle_params, g), F(tt_vehicle_params, n_rotors),
    F(tt_vehicle_params, pos), F(tt_vehicle_params, axis0), F(tt_vehicle_params, hinge), F(tt_vehicle_params, spin),
    F(tt_vehicle_params, k_f), F(tt_vehicle_params, k_m), F(tt_vehicle_params, w_min), F(tt_vehicle_params, w_max),
    F(tt_vehicle_params, tau_up), F(tt_vehicle_params, tau_down), F(tt_vehicle_params, tilt_min),
    F(tt_vehicle_params, tilt_max), F(tt_vehicle_params, tau_servo), F(tt_vehicle_params, rate_max),
    F(tt_vehicle_params, ideal), F(tt_vehicle_params, n_faults), F(tt_vehicle_params, fault_t),
    F(tt_vehicle_params, fault_eta), F(tt_vehicle_params, fault_servo), F(tt_vehicle_params, fault_servo_value),
    F(tt_thrust_params, mass), F(tt_thrust_params, g), F(tt_thrust_params, kp), F(tt_thrust_params, kd),
    F(tt_thrust_params, z_ref), F(tt_thrust_params, cos_min),
    F(tt_alloc_params, n_rotors), F(tt_alloc_params, pos), F(tt_alloc_params, axis0), F(tt_alloc_params, hinge),
    F(tt_alloc_params, spin), F(tt_alloc_params, k_f), F(tt_alloc_params, k_m), F(tt_alloc_params, w_min),
    F(tt_alloc_params, w_max), F(tt_alloc_params, tilt_min), F(tt_alloc_params, tilt_max), F(tt_alloc_params, ideal),
    F(tt_alloc_output, w_cmd), F(tt_alloc_output, tilt_cmd), F(tt_alloc_output, thrust), F(tt_alloc_output, wrench),
    F(tt_alloc_output, error), F(tt_alloc_output, saturated),
    F(tt_alloc_model, p), F(tt_alloc_model, B), F(tt_alloc_model, P), F(tt_alloc_model, lock), F(tt_alloc_model, tmin),
    F(tt_alloc_model, tmax), F(tt_alloc_model, n), F(tt_alloc_model, col), F(tt_alloc_model, nv), F(tt_alloc_model, m),
    F(tt_alloc_model, valid), F(tt_alloc_state, last), F(tt_alloc_state, model),
    F(tt_vehicle_fcs_params, thrust), F(tt_vehicle_fcs_params, alloc), F(tt_vehicle_fcs_state, alloc),
    F(tt_env_params, sim), F(tt_env_params, plant), F(tt_env_params, act), F(tt_env_params, action),
    F(tt_env_state, k), F(tt_env_state, status), F(tt_env_state, x), F(tt_env_state, input), F(tt_env_state, next)
};
#undef F

#define COUNT(a) ((int)(sizeof(a) / sizeof((a)[0])))

unsigned long tt_abi_sizeof(const char *type)
{
    int i;
    if (!type) return 0;
    for (i = 0; i < COUNT(types); ++i)
        if (strcmp(types[i].type, type) == 0) return types[i].size;
    return 0;
}

int tt_abi_field_count(void) { return COUNT(fields); }

const tt_abi_member *tt_abi_field(int i) { return i >= 0 && i < COUNT(fields) ? &fields[i] : 0; }

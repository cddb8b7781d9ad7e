/* vehicle_fcs.c - the vehicle's actuation stage: thrust command and allocation (tt_vehicle_fcs.h). */
#include "tiltri/sim/tt_vehicle_fcs.h"

#include "tiltri/flight/tt_outer.h" /* tt_reject */

#include "../flight/quat_internal.h"
#include "sim_internal.h" /* tt_actuation_record_idle */

/* names of a part's members, "thrust.kp" or "alloc.yaw": the part's check names the member */
static tt_status prefixed(tt_status st, const char **field, const char *part_field, const char *const names[][2],
                          int n)
{
    int i;
    if (st != TT_ERR_PARAM || !field || !part_field) return st;
    for (i = 0; i < n; ++i) {
        const char *a = names[i][0], *b = part_field;
        while (*a && *a == *b) ++a, ++b;
        if (*a == *b) {
            *field = names[i][1];
            return st;
        }
    }
    *field = part_field;
    return st;
}

/* the filter's delay of a sensor's reading: floor(delay / N + 1/2) filter samples */
static int nav_delay(int delay, int n) { return (2 * delay + n) / (2 * n); }

/* the navigation parts' checks that tie them together (each part's own check runs in its init) */
static tt_status nav_check(const tt_vehicle_fcs_params *p, const char **field)
{
    const int n = p->nav_decimation;
    if (n < 1 || n > 100) return tt_reject(field, "nav_decimation");
    if (tt_eskf_check(&p->eskf, 0) != TT_OK) return tt_reject(field, "eskf");
    if (tt_gnss_check(&p->gnss, 0) != TT_OK) return tt_reject(field, "gnss");
    if (tt_baro_check(&p->baro, 0) != TT_OK) return tt_reject(field, "baro");
    if (tt_mag_check(&p->mag, 0) != TT_OK) return tt_reject(field, "mag");
    /* a reading older than the horizon could never be fused at its time of validity */
    if (nav_delay(p->gnss.delay, n) > p->eskf.delay || nav_delay(p->baro.delay, n) > p->eskf.delay
        || nav_delay(p->mag.delay, n) > p->eskf.delay)
        return tt_reject(field, "eskf.delay");
    return TT_OK;
}

tt_status tt_vehicle_fcs_init(const tt_vehicle_fcs_params *p, tt_vehicle_fcs_state *s, const char **field)
{
    static const char *const thrust_names[][2] = {{"mass", "thrust.mass"}, {"g", "thrust.g"}, {"kp", "thrust.kp"},
                                                  {"kd", "thrust.kd"}, {"z_ref", "thrust.z_ref"},
                                                  {"cos_min", "thrust.cos_min"}};
    static const char *const alloc_names[][2] = {
        {"n_rotors", "alloc.n_rotors"}, {"axis0", "alloc.axis0"}, {"hinge", "alloc.hinge"}, {"spin", "alloc.spin"},
        {"k_f", "alloc.k_f"}, {"k_m", "alloc.k_m"}, {"w_min", "alloc.w_min"}, {"w_max", "alloc.w_max"},
        {"tilt_min", "alloc.tilt_min"}, {"tilt_max", "alloc.tilt_max"}, {"ideal", "alloc.ideal"},
        {"pos", "alloc.pos"}, {"thrust", "alloc.thrust"}, {"roll", "alloc.roll"}, {"pitch", "alloc.pitch"},
        {"yaw", "alloc.yaw"}, {"eta", "alloc.eta"}, {"thrust_lo", "alloc.thrust_lo"},
        {"thrust_hi", "alloc.thrust_hi"}, {"yaw_last", "alloc.yaw_last"}, {"partial", "alloc.partial"},
        {"force_axes", "alloc.force_axes"}, {"Fx", "alloc.Fx"}, {"Fy", "alloc.Fy"}};
    const char *f = 0;
    tt_status st;
    int i;
    if (!p || !s) return TT_ERR_NULL;
    st = tt_thrust_check(&p->thrust, &f);
    if (st != TT_OK) return prefixed(st, field, f, thrust_names, 6);
    st = tt_alloc_check(&p->alloc, &f);
    if (st != TT_OK) return prefixed(st, field, f, alloc_names, 24);
    st = tt_alloc_init(&p->alloc, &s->alloc);
    if (st != TT_OK) return st;
    if (p->stack != 0 && p->stack != 1) return tt_reject(field, "stack");
    if (p->nav != 0 && p->nav != 1) return tt_reject(field, "nav");
    if (!p->stack && !p->nav) return TT_OK;
    if (!(p->dt > 0) || !isfinite(p->dt)) return tt_reject(field, "dt");
    /* the flight stack: a part's check names the part (its members are checked at load, from the
     * same tables) */
    if (p->stack) {
        if (p->active != 0 && p->active != 1) return tt_reject(field, "active");
        if (p->land_on_lost != 0 && p->land_on_lost != 1) return tt_reject(field, "land_on_lost");
        if (!(p->eta_lost >= 0 && p->eta_lost <= 1)) return tt_reject(field, "eta_lost");
        if (tt_posctl_init(&p->posctl, &s->posctl) != TT_OK) return tt_reject(field, "posctl");
        if (tt_mission_init(&p->mission, &s->mission) != TT_OK) return tt_reject(field, "mission");
        if (tt_fdi_init(&p->fdi, &s->fdi) != TT_OK) return tt_reject(field, "fdi");
        if (tt_telemetry_init(&p->telemetry, &s->telemetry) != TT_OK) return tt_reject(field, "telemetry");
    }
    s->nav_started = s->imu_n = 0;
    if (p->nav) {
        st = nav_check(p, field);
        if (st != TT_OK) return st;
        if (tt_eskf_init(&p->eskf, &s->eskf, 0, 0, 0) != TT_OK) return tt_reject(field, "eskf");
        if (tt_gnss_init(&p->gnss, &s->gnss) != TT_OK) return tt_reject(field, "gnss");
        if (tt_baro_init(&p->baro, &s->baro) != TT_OK) return tt_reject(field, "baro");
        if (tt_mag_init(&p->mag, &s->mag) != TT_OK) return tt_reject(field, "mag");
        tt_eskf_output_get(&p->eskf, &s->eskf, &s->nav_out);
    }
    for (i = 0; i < 6; ++i) s->imu_sum[i] = 0;
    for (i = 0; i < 4; ++i) s->nav_q[i] = i == 0;
    s->reconfigured = p->alloc;
    for (i = 0; i < 3; ++i) {
        s->fdi_out.eta_hat[i] = s->fdi_out.eta_rel[i] = 1;
        s->fdi_out.rotor_fault[i] = s->fdi_out.servo_fault[i] = 0;
        s->tilt_cmd[i] = 0;
        s->gyro[i] = s->accel[i] = 0;
        s->nav_Z[i] = s->gyro_prev[i] = 0;
        s->position_sp[i] = p->mission.home[i];
    }
    s->T = p->posctl.mass * p->posctl.g;
    s->force_body[0] = s->force_body[1] = 0;
    s->hover_thrust = (double)s->T;
    s->lost = s->started = 0;
    return TT_OK;
}

/* The rotation body FRD -> NED of Z (ZYX Euler) applied to f. */
static void body_to_ned(const tt_real Z[3], const tt_real f[3], tt_real a[3])
{
    const tt_real cf = tt_cos(Z[0]), sf = tt_sin(Z[0]), ct = tt_cos(Z[1]), st = tt_sin(Z[1]), cp = tt_cos(Z[2]),
                  sp = tt_sin(Z[2]);
    a[0] = ct * cp * f[0] + (sf * st * cp - cf * sp) * f[1] + (cf * st * cp + sf * sp) * f[2];
    a[1] = ct * sp * f[0] + (sf * st * sp + cf * cp) * f[1] + (cf * st * sp - sf * cp) * f[2];
    a[2] = -st * f[0] + sf * ct * f[1] + cf * ct * f[2];
}

/* q <- q (x) q{w dt} (tt_eskf.h's q{theta}), normalised */
static void qpropagate(tt_real q[4], const tt_real w[3], tt_real dt)
{
    const tt_real th[3] = {w[0] * dt, w[1] * dt, w[2] * dt};
    tt_real d[4], r[4];
    int i;
    tt_q_exp(th, d);
    tt_q_mul(q, d, r);
    for (i = 0; i < 4; ++i) q[i] = r[i];
    tt_q_normalize(q);
}

/* q of ZYX Euler angles Z (body to NED) */
static void q_of_euler(const double Z[3], tt_real q[4])
{
    const tt_real cr = tt_cos((tt_real)(0.5 * Z[0])), sr = tt_sin((tt_real)(0.5 * Z[0])),
                  cp = tt_cos((tt_real)(0.5 * Z[1])), sp = tt_sin((tt_real)(0.5 * Z[1])),
                  cy = tt_cos((tt_real)(0.5 * Z[2])), sy = tt_sin((tt_real)(0.5 * Z[2]));
    q[0] = cr * cp * cy + sr * sp * sy;
    q[1] = sr * cp * cy - cr * sp * sy;
    q[2] = cr * sp * cy + sr * cp * sy;
    q[3] = cr * cp * sy - sr * sp * cy;
}

/* R(q) f, body to NED */
static void qrotate(const tt_real q[4], const tt_real f[3], tt_real a[3])
{
    tt_real R[3][3];
    int i;
    tt_q_rot(q, R);
    for (i = 0; i < 3; ++i) a[i] = R[i][0] * f[0] + R[i][1] * f[1] + R[i][2] * f[2];
}

/* the heading of a body field m with roll phi and pitch theta, declination added (tt_vehicle_fcs.h) */
static tt_real mag_heading(const double m[3], const tt_real Z[3], double declination)
{
    const double cf = cos((double)Z[0]), sf = sin((double)Z[0]), ct = cos((double)Z[1]), st = sin((double)Z[1]);
    const double a1 = cf * m[1] - sf * m[2], a2 = sf * m[1] + cf * m[2];
    const double mx = ct * m[0] + st * a2, psi = atan2(-a1, mx) + declination;
    return (tt_real)atan2(sin(psi), cos(psi));
}

/* the filter's output after a call; a change to the output attitude moves q_n by it */
static void nav_output(const tt_vehicle_fcs_params *p, tt_vehicle_fcs_state *s, int stepped)
{
    tt_real old[4], inv[4], d[4], r[4];
    int i;
    for (i = 0; i < 4; ++i) old[i] = s->nav_out.q[i];
    tt_eskf_output_get(&p->eskf, &s->eskf, &s->nav_out);
    if (stepped && p->nav_att_tau > 0) { /* propagated, then q_n <- q_n (x) q{min(1, N dt / tau) e}, e: q_n to the output */
        const tt_real ratio = (tt_real)p->nav_decimation * (tt_real)p->dt / p->nav_att_tau,
                      g = ratio < 1 ? ratio : TT_R(1.0);
        tt_real e[4], w[3];
        for (i = 0; i < 3; ++i) w[i] = s->gyro_prev[i] - s->nav_out.gyro_bias[i]; /* this sample's step, as between */
        qpropagate(s->nav_q, w, (tt_real)p->dt);
        inv[0] = s->nav_q[0];
        for (i = 1; i < 4; ++i) inv[i] = -s->nav_q[i];
        tt_q_mul(inv, s->nav_out.q, e);
        for (i = 0; i < 3; ++i) w[i] = (e[0] >= 0 ? 2 : -2) * e[1 + i] * g; /* the small-angle rotation vector */
        qpropagate(s->nav_q, w, TT_R(1.0));
        return;
    }
    if (stepped) {
        for (i = 0; i < 4; ++i) s->nav_q[i] = s->nav_out.q[i];
        return;
    }
    if (p->nav_att_tau > 0) return; /* a fusion between steps: tracked from the next step */
    if (old[0] == s->nav_out.q[0] && old[1] == s->nav_out.q[1] && old[2] == s->nav_out.q[2]
        && old[3] == s->nav_out.q[3])
        return;
    inv[0] = old[0];
    for (i = 1; i < 4; ++i) inv[i] = -old[i];
    tt_q_mul(s->nav_out.q, inv, d);
    tt_q_mul(d, s->nav_q, r);
    for (i = 0; i < 4; ++i) s->nav_q[i] = r[i];
    tt_q_normalize(s->nav_q);
}

/* One controller sample of navigation (nav = 1, tt_vehicle_fcs.h): the filter, the sensors, and the
 * law's measurement replaced by the filter's attitude and rate. */
static tt_status navigate(const tt_vehicle_fcs_params *p, tt_vehicle_fcs_state *s, double t, const double *x,
                          tt_meas *m)
{
    const int n = p->nav_decimation;
    const tt_real dt = (tt_real)p->dt;
    tt_nav_truth tr;
    tt_gnss_output go;
    tt_baro_output bo;
    tt_mag_output mo;
    tt_status st;
    int i, fused = 0;
    if (!s->nav_started) { /* aligned on the ground: the true state */
        tt_real q0[4], p0[3], v0[3];
        q_of_euler(x, q0);
        for (i = 0; i < 3; ++i) {
            p0[i] = (tt_real)x[7 + i];
            v0[i] = (tt_real)x[10 + i];
        }
        st = tt_eskf_reset(&p->eskf, &s->eskf, q0, p0, v0);
        if (st != TT_OK) return st;
        tt_eskf_output_get(&p->eskf, &s->eskf, &s->nav_out);
        for (i = 0; i < 4; ++i) s->nav_q[i] = s->nav_out.q[i];
        for (i = 0; i < 6; ++i) s->imu_sum[i] = 0;
        s->imu_n = 0;
        s->nav_started = 1;
    } else if (s->imu_n == n) { /* the filter step over samples k - N .. k - 1 */
        tt_real gm[3], am[3];
        for (i = 0; i < 3; ++i) {
            gm[i] = s->imu_sum[i] / (tt_real)n;
            am[i] = s->imu_sum[3 + i] / (tt_real)n;
        }
        st = tt_eskf_predict(&p->eskf, &s->eskf, gm, am, (tt_real)n * dt);
        if (st != TT_OK) return st;
        for (i = 0; i < 6; ++i) s->imu_sum[i] = 0;
        s->imu_n = 0;
        nav_output(p, s, 1);
    } else { /* between steps: the previous sample's bias-corrected gyro */
        tt_real w[3];
        for (i = 0; i < 3; ++i) w[i] = s->gyro_prev[i] - s->nav_out.gyro_bias[i];
        qpropagate(s->nav_q, w, dt);
    }
    for (i = 0; i < 3; ++i) {
        s->imu_sum[i] += m->gyro[i];
        s->imu_sum[3 + i] += m->accel[i];
        s->gyro_prev[i] = m->gyro[i];
        tr.pos[i] = x[7 + i];
        tr.vel[i] = x[10 + i];
        tr.euler[i] = x[i];
    }
    ++s->imu_n;
    tr.t = t;
    tt_q_euler(s->nav_q, s->nav_Z);
    st = tt_gnss_step(&p->gnss, &s->gnss, &tr, &go);
    if (st == TT_OK) st = tt_baro_step(&p->baro, &s->baro, &tr, &bo);
    if (st == TT_OK) st = tt_mag_step(&p->mag, &s->mag, &tr, &mo);
    if (st != TT_OK) return st;
    if (go.valid) {
        tt_real gp[3], gv[3];
        for (i = 0; i < 3; ++i) {
            gp[i] = (tt_real)(go.pos[i] + p->gnss.home[i]);
            gv[i] = (tt_real)go.vel[i];
        }
        st = tt_eskf_fuse_gnss(&p->eskf, &s->eskf, gp, gv, nav_delay(p->gnss.delay, n));
        if (st != TT_OK) return st;
        fused = 1;
    }
    if (bo.valid) {
        st = tt_eskf_fuse_baro(&p->eskf, &s->eskf, (tt_real)bo.alt, nav_delay(p->baro.delay, n));
        if (st != TT_OK) return st;
        fused = 1;
    }
    if (mo.valid) {
        st = tt_eskf_fuse_mag_yaw(&p->eskf, &s->eskf, mag_heading(mo.field, s->nav_Z, p->mag.declination),
                                  nav_delay(p->mag.delay, n));
        if (st != TT_OK) return st;
        fused = 1;
    }
    if (fused) { /* fused at once only while the horizon's buffer fills */
        nav_output(p, s, 0);
        tt_q_euler(s->nav_q, s->nav_Z);
    }
    for (i = 0; i < 3; ++i) {
        m->Z[i] = s->nav_Z[i];
        m->Omega[i] = m->gyro_filtered[i] - s->nav_out.gyro_bias[i];
    }
    return TT_OK;
}

static tt_status vehicle_guide(const void *params, void *state, double t, const double *x, tt_meas *m,
                               tt_ref *ref)
{
    const tt_vehicle_fcs_params *p = (const tt_vehicle_fcs_params *)params;
    tt_vehicle_fcs_state *s = (tt_vehicle_fcs_state *)state;
    const int give_up_yaw = (s->lost & 8) != 0;
    tt_posctl_sp sp;
    tt_posctl_nav nav;
    tt_posctl_output o;
    tt_real pos[3];
    tt_status st;
    int i;
    if (!p->stack) return navigate(p, s, t, x, m); /* attitude flight on the filter: the command stays the reference */
    if (p->nav) {
        tt_real f[3];
        st = navigate(p, s, t, x, m);
        if (st != TT_OK) return st;
        for (i = 0; i < 3; ++i) {
            pos[i] = s->nav_out.pos[i];
            nav.pos[i] = pos[i];
            nav.vel[i] = s->nav_out.vel[i];
            nav.Z[i] = m->Z[i];
            s->gyro[i] = m->Omega[i];
            s->accel[i] = m->accel[i];
            f[i] = m->accel[i] - s->nav_out.accel_bias[i];
        }
        qrotate(s->nav_q, f, nav.acc);
    } else {
        for (i = 0; i < 3; ++i) {
            pos[i] = (tt_real)x[7 + i];
            nav.pos[i] = pos[i];
            nav.vel[i] = (tt_real)x[10 + i];
            nav.Z[i] = m->Z[i];
            s->gyro[i] = m->Omega[i];
            s->accel[i] = m->accel[i];
        }
        body_to_ned(m->Z, m->accel, nav.acc);
    }
    nav.acc[2] += p->posctl.g; /* kinematic acceleration = specific force + gravity */
    nav.T_applied = s->T;
    st = tt_mission_step(&p->mission, &s->mission, (tt_real)t, pos, p->land_on_lost && s->lost != 0, &sp);
    if (st != TT_OK) return st;
    if (give_up_yaw) {
        sp.yaw = m->Z[2];
        sp.yaw_rate = 0;
    }
    st = tt_posctl_step(&p->posctl, &s->posctl, &sp, &nav, (tt_real)p->dt, &o);
    if (st != TT_OK) return st;
    *ref = o.ref;
    if (give_up_yaw) { /* the law holds the yaw it has: no torque is asked of an axis that is gone */
        ref->yd[2] = m->Z[2];
        ref->yd_dot[2] = ref->yd_ddot[2] = 0;
    }
    s->T = o.T;
    s->force_body[0] = o.force_body[0];
    s->force_body[1] = o.force_body[1];
    for (i = 0; i < 3; ++i) s->position_sp[i] = (double)sp.pos[i];
    s->hover_thrust = (double)o.hover_thrust;
    return TT_OK;
}

static void nav_record(const tt_vehicle_fcs_params *p, const tt_vehicle_fcs_state *s, tt_actuation_record *rec)
{
    const tt_eskf_output *o = &s->nav_out;
    double r = 0;
    int i;
    for (i = 0; i < 3; ++i) {
        rec->nav_position[i] = p->nav ? (double)o->pos[i] : 0.0;
        rec->nav_velocity[i] = p->nav ? (double)o->vel[i] : 0.0;
        rec->nav_attitude[i] = p->nav ? (double)s->nav_Z[i] : 0.0;
        if (p->nav && (double)o->ratio_pos[i] > r) r = (double)o->ratio_pos[i];
        if (p->nav && (double)o->ratio_vel[i] > r) r = (double)o->ratio_vel[i];
    }
    for (i = 0; i < 9; ++i) rec->nav_std[i] = p->nav ? (double)o->std[i] : 0.0;
    for (i = 0; i < 4; ++i) { /* the error state's 15-18: db_p, db_b */
        rec->nav_bias[i] = p->nav ? (double)(i < 3 ? o->gnss_bias[i] : o->baro_bias) : 0.0;
        rec->nav_bias_std[i] = p->nav ? (double)o->std[15 + i] : 0.0;
    }
    rec->nav_gnss_ratio = r;
    rec->nav_status = p->nav ? o->status : 0;
    for (i = 0; i < 3; ++i) {
        rec->nav_innov[i] = p->nav ? (double)o->innov_pos[i] : 0.0;
        rec->nav_innov[3 + i] = p->nav ? (double)o->innov_vel[i] : 0.0;
        rec->nav_ratio[i] = p->nav ? (double)o->ratio_pos[i] : 0.0;
        rec->nav_ratio[3 + i] = p->nav ? (double)o->ratio_vel[i] : 0.0;
    }
    rec->nav_innov[6] = p->nav ? (double)o->innov_baro : 0.0;
    rec->nav_innov[7] = p->nav ? (double)o->innov_mag : 0.0;
    rec->nav_ratio[6] = p->nav ? (double)o->ratio_baro : 0.0;
    rec->nav_ratio[7] = p->nav ? (double)o->ratio_mag : 0.0;
}

static tt_status stack_actuate(const tt_vehicle_fcs_params *p, tt_vehicle_fcs_state *s, const double *x,
                               const tt_output *out, double *input, tt_actuation_record *rec)
{
    const int n = p->alloc.n_rotors;
    double tilt_meas[TT_ALLOC_MAX_ROTORS] = {0, 0, 0}, w_meas[TT_ALLOC_MAX_ROTORS] = {0, 0, 0};
    int servo[TT_ALLOC_MAX_ROTORS] = {0, 0, 0};
    tt_real demand[6], tm[TT_ALLOC_MAX_ROTORS];
    tt_fdi_input fin;
    tt_alloc_output a;
    tt_status st;
    int i, flags = 0;
    for (i = 0; i < n; ++i)
        servo[i] = p->alloc.hinge[i][0] != 0 || p->alloc.hinge[i][1] != 0 || p->alloc.hinge[i][2] != 0;
    st = tt_telemetry_step(&p->telemetry, &s->telemetry, n, servo, x + 16, x + 13, tilt_meas, w_meas);
    if (st != TT_OK) return st;
    for (i = 0; i < 3; ++i) {
        fin.gyro[i] = s->gyro[i];
        fin.accel[i] = s->accel[i];
        fin.w[i] = (tt_real)w_meas[i];
        fin.tilt[i] = (tt_real)tilt_meas[i];
        fin.tilt_cmd[i] = s->tilt_cmd[i];
        tm[i] = servo[i] ? (tt_real)tilt_meas[i] : (tt_real)NAN;
    }
    if (s->started) { /* the first sample has no command that acted before it */
        st = tt_fdi_step(&p->fdi, &s->fdi, &fin, (tt_real)p->dt, &s->fdi_out);
        if (st != TT_OK) return st;
    }
    demand[0] = s->T;
    for (i = 0; i < 3; ++i) demand[1 + i] = out->u[i];
    demand[4] = s->force_body[0];
    demand[5] = s->force_body[1];
    if (p->active) {
        tt_fdi_reconfigure(&p->alloc, &s->fdi_out, p->posctl.thrust_min * p->posctl.thrust_total,
                           p->posctl.thrust_max * p->posctl.thrust_total, p->eta_lost, &s->reconfigured);
        st = tt_alloc_step6(&s->reconfigured, &s->alloc, demand, tm, &a);
    } else {
        st = tt_alloc_step6(&p->alloc, &s->alloc, demand, 0, &a);
    }
    if (st != TT_OK) return st;
    s->lost |= a.lost;
    s->started = 1;
    s->T = a.wrench[0]; /* the collective the command makes (forward model): the hover-thrust estimate's input */
    for (i = 0; i < 3; ++i) {
        input[i] = (double)a.w_cmd[i];
        input[3 + i] = (double)a.tilt_cmd[i];
        s->tilt_cmd[i] = a.tilt_cmd[i];
        flags |= (s->fdi_out.rotor_fault[i] ? 1 : 0) << i;
        flags |= (s->fdi_out.servo_fault[i] ? 1 : 0) << (3 + i);
        rec->position_sp[i] = s->position_sp[i];
        rec->eta_hat[i] = (double)s->fdi_out.eta_rel[i];
    }
    for (i = 0; i < 4; ++i) {
        rec->wrench_cmd[i] = (double)demand[i];
        rec->alloc_error[i] = (double)a.error[i];
    }
    rec->saturated = a.saturated;
    rec->fault_flags = flags;
    rec->lost = s->lost;
    rec->hover_thrust = s->hover_thrust;
    nav_record(p, s, rec);
    return TT_OK;
}

static tt_status vehicle_actuate(const void *params, void *state, double t, const double *x, const tt_output *out,
                                 double *input, tt_actuation_record *rec)
{
    const tt_vehicle_fcs_params *p = (const tt_vehicle_fcs_params *)params;
    tt_vehicle_fcs_state *s = (tt_vehicle_fcs_state *)state;
    const tt_real Z[3] = {(tt_real)x[0], (tt_real)x[1], (tt_real)x[2]};
    tt_real demand[4];
    tt_alloc_output a;
    tt_status st;
    int i;
    (void)t;
    if (p->stack) return stack_actuate(p, s, x, out, input, rec);
    st = tt_thrust_cmd(&p->thrust, Z, (tt_real)x[9], (tt_real)x[12], &demand[0]); /* down position, velocity */
    for (i = 0; i < 3; ++i) demand[1 + i] = out->u[i];
    if (st == TT_OK) st = tt_alloc_step(&p->alloc, &s->alloc, demand, &a);
    if (st != TT_OK) return st;
    for (i = 0; i < 3; ++i) {
        input[i] = (double)a.w_cmd[i];
        input[3 + i] = (double)a.tilt_cmd[i];
    }
    tt_actuation_record_idle(rec);
    for (i = 0; i < 4; ++i) {
        rec->wrench_cmd[i] = (double)demand[i];
        rec->alloc_error[i] = (double)a.error[i];
    }
    rec->saturated = a.saturated;
    if (p->nav) nav_record(p, s, rec);
    return TT_OK;
}

void tt_actuation_vehicle(tt_actuation *a, const tt_vehicle_fcs_params *p, tt_vehicle_fcs_state *s)
{
    a->step = vehicle_actuate;
    a->guide = p->stack || p->nav ? vehicle_guide : 0;
    a->params = p;
    a->state = s;
}

/* pid.c - PX4-style attitude P / rate PID cascade on the Euler attitude (tt_pid.h). */
#include "tiltri/flight/tt_pid.h"

#include "tiltri/flight/tt_lpf.h"

#define TT_PID_PI TT_R(3.14159265358979323846)

static int nonneg3(const tt_real v[3])
{
    return tt_all_finite(v, 3) && v[0] >= 0 && v[1] >= 0 && v[2] >= 0;
}

tt_status tt_pid_check(const tt_pid_params *p, const char **field)
{
    const tt_outer_params *o;
    if (!p) return TT_ERR_NULL;
    o = &p->outer;
    if (!tt_all_finite(o->J, 3) || !(o->J[0] > 0) || !(o->J[1] > 0) || !(o->J[2] > 0))
        return tt_reject(field, "outer.J");
    if (!nonneg3(o->u_max)) return tt_reject(field, "outer.u_max");
    if (o->anti_windup != 0 && o->anti_windup != 1) return tt_reject(field, "outer.anti_windup");
    if (!nonneg3(p->att_p)) return tt_reject(field, "att_p");
    if (!tt_isfinite(p->yaw_weight) || !(p->yaw_weight >= 0) || !(p->yaw_weight <= 1))
        return tt_reject(field, "yaw_weight");
    if (!nonneg3(p->rate_max)) return tt_reject(field, "rate_max");
    if (!nonneg3(p->rate_p)) return tt_reject(field, "rate_p");
    if (!nonneg3(p->rate_i)) return tt_reject(field, "rate_i");
    if (!nonneg3(p->rate_d)) return tt_reject(field, "rate_d");
    if (!nonneg3(p->rate_ff)) return tt_reject(field, "rate_ff");
    if (!nonneg3(p->int_max)) return tt_reject(field, "int_max");
    if (!tt_isfinite(p->d_cutoff_hz) || !(p->d_cutoff_hz >= 0)) return tt_reject(field, "d_cutoff_hz");
    return TT_OK;
}

tt_status tt_pid_init(const tt_pid_params *p, tt_pid_state *s)
{
    tt_status st;
    if (!p || !s) return TT_ERR_NULL;
    st = tt_pid_check(p, 0);
    if (st != TT_OK) return st;
    tt_pid_reset(p, s);
    return TT_OK;
}

void tt_pid_reset(const tt_pid_params *p, tt_pid_state *s)
{
    int i;
    (void)p;
    for (i = 0; i < 3; ++i) {
        s->integ[i] = 0;
        s->x1[i] = s->x2[i] = 0;
        s->y1[i] = s->y2[i] = 0;
        s->u_last[i] = 0;
    }
    s->primed = 0;
}

static tt_real clip(tt_real x, tt_real lim)
{
    return x > lim ? lim : (x < -lim ? -lim : x);
}

tt_status tt_pid_step(const tt_pid_params *p, tt_pid_state *s, const tt_meas *m, const tt_ref *ref,
                      tt_real dt, tt_output *out)
{
    const tt_real *Z, *W;
    tt_real b0 = 1, a1 = 0, a2 = 0, sphi, cphi, sth, cth, zsp[3], wsp[3], ew[3];
    tt_real x1[3], x2[3], y1[3], y2[3], yf[3], integn[3];
    int i, sat[3], filt;
    tt_status st;

    if (!p || !s || !m || !ref || !out) return TT_ERR_NULL;
    st = tt_inputs_check(m, ref, dt);
    filt = p->d_cutoff_hz > 0;
    if (st == TT_OK && filt && !(p->d_cutoff_hz * dt < TT_R(0.5))) st = TT_ERR_PARAM; /* at/past Nyquist */
    if (st != TT_OK) {
        tt_hold(s->u_last, out);
        return st;
    }
    Z = m->Z;
    W = m->Omega;

    if (filt) {
        tt_lpf_coefficients(TT_PID_PI * p->d_cutoff_hz * dt, &b0, &a1, &a2); /* argument in (0, pi/2) */
    }

    /* attitude P loop: Euler-rate setpoint, then the body rate through R(Z) of (2) */
    for (i = 0; i < 3; ++i) {
        const tt_real wgt = i == 2 ? p->yaw_weight : TT_R(1.0);
        out->e1[i] = Z[i] - ref->yd[i];
        zsp[i] = ref->yd_dot[i] - wgt * p->att_p[i] * out->e1[i];
    }
    sphi = tt_sin(Z[0]);
    cphi = tt_cos(Z[0]);
    sth = tt_sin(Z[1]);
    cth = tt_cos(Z[1]);
    wsp[0] = zsp[0] - sth * zsp[2];
    wsp[1] = cphi * zsp[1] + cth * sphi * zsp[2];
    wsp[2] = -sphi * zsp[1] + cth * cphi * zsp[2];

    for (i = 0; i < 3; ++i) {
        tt_real dterm;
        if (p->rate_max[i] > 0) wsp[i] = clip(wsp[i], p->rate_max[i]);
        ew[i] = wsp[i] - W[i];
        /* filter delays: primed at rest at the current rate on the first step */
        if (s->primed != 0) {
            x1[i] = s->x1[i]; x2[i] = s->x2[i]; y1[i] = s->y1[i]; y2[i] = s->y2[i];
        } else {
            x1[i] = x2[i] = y1[i] = y2[i] = W[i];
        }
        yf[i] = filt ? b0 * (W[i] + TT_R(2.0) * x1[i] + x2[i]) - a1 * y1[i] - a2 * y2[i] : W[i];
        dterm = (yf[i] - y1[i]) / dt;
        out->e2[i] = W[i] - wsp[i];
        out->v[i] = p->rate_p[i] * ew[i] + s->integ[i] - p->rate_d[i] * dterm + p->rate_ff[i] * wsp[i];
        out->u[i] = p->outer.J[i] * out->v[i];
        integn[i] = clip(s->integ[i] + dt * p->rate_i[i] * ew[i], p->int_max[i]);
    }
    out->th1_hat = 0;
    out->th2_hat = 0;
    out->r = 0;
    out->theta_norm = 0;

    /* torque limit; anti-windup: du_i/dI_i = J_i > 0, so the sign of the change is I's own */
    if (tt_saturate(&p->outer, out->u, sat) && p->outer.anti_windup)
        for (i = 0; i < 3; ++i)
            if (tt_winds_up(sat, i, integn[i] - s->integ[i])) integn[i] = s->integ[i];

    if (!tt_all_finite(out->u, 3) || !tt_all_finite(integn, 3) || !tt_all_finite(yf, 3)
        || !tt_all_finite(out->v, 3)) {
        tt_hold(s->u_last, out);
        return TT_ERR_OUTPUT_NONFINITE;
    }
    for (i = 0; i < 3; ++i) {
        s->integ[i] = integn[i];
        s->x2[i] = x1[i];
        s->x1[i] = W[i];
        s->y2[i] = y1[i];
        s->y1[i] = yf[i];
        s->u_last[i] = out->u[i];
    }
    s->primed = 1;
    return TT_OK;
}

/*
 * indi.c - incremental nonlinear dynamic inversion (Smeur, Chu, de Croon, JGCD 2016) on the
 * paper's outer loop, with synchronised Butterworth filters on the rate and the applied torque.
 */
#include "tiltri/flight/tt_indi.h"

#include "tiltri/flight/tt_lpf.h"

#define TT_INDI_PI TT_R(3.14159265358979323846)

tt_status tt_indi_check(const tt_indi_params *p, const char **field)
{
    tt_status st;
    if (!p) return TT_ERR_NULL;
    st = tt_outer_params_check(&p->outer, field);
    if (st != TT_OK) return st;
    if (!tt_isfinite(p->cutoff_hz) || !(p->cutoff_hz >= 0)) return tt_reject(field, "cutoff_hz");
    return TT_OK;
}

tt_status tt_indi_init(const tt_indi_params *p, tt_indi_state *s)
{
    tt_status st;
    if (!p || !s) return TT_ERR_NULL;
    st = tt_indi_check(p, 0);
    if (st != TT_OK) return st;
    tt_indi_reset(p, s);
    return TT_OK;
}

void tt_indi_reset(const tt_indi_params *p, tt_indi_state *s)
{
    int i;
    (void)p;
    for (i = 0; i < 3; ++i) {
        s->e0[i] = 0;
        s->om_w1[i] = s->om_w2[i] = 0;
        s->u_w1[i] = s->u_w2[i] = 0;
        s->om_f_prev[i] = 0;
        s->u_last[i] = 0;
    }
    s->primed = 0;
}

tt_status tt_indi_step(const tt_indi_params *p, tt_indi_state *s, const tt_meas *m, const tt_ref *ref,
                       tt_real dt, tt_output *out)
{
    tt_outer_terms o;
    tt_real e0n[3], ow1[3], ow2[3], uw1[3], uw2[3], omf[3], uf[3], omdf[3];
    tt_real b0 = 0, a1 = 0, a2 = 0, dc = 1;
    tt_status st;
    int i, sat[3], filt;

    if (!p || !s || !m || !ref || !out) return TT_ERR_NULL;
    st = tt_inputs_check(m, ref, dt);
    if (st == TT_OK) st = tt_outer_eval(&p->outer, s->e0, m, ref, &o);
    if (st != TT_OK) {
        tt_hold(s->u_last, out);
        return st;
    }

    /* Filter design at the sample rate 1/dt; at or above Nyquist (or cutoff 0): pass-through. */
    filt = p->cutoff_hz > 0 && p->cutoff_hz * dt < TT_R(0.5);
    if (filt) {
        tt_lpf_coefficients(TT_INDI_PI * p->cutoff_hz * dt, &b0, &a1, &a2);
        dc = TT_R(4.0) * b0; /* 1 + a1 + a2: w at rest at x is x / dc */
    }

    for (i = 0; i < 3; ++i) {
        tt_real w1o = s->om_w1[i], w2o = s->om_w2[i], w1u = s->u_w1[i], w2u = s->u_w2[i];
        if (filt && !(s->primed > 0)) { /* first sample: both filters at rest */
            w1o = w2o = m->Omega[i] / dc;
            w1u = w2u = s->u_last[i] / dc;
        }
        if (filt) {
            omf[i] = tt_lpf_biquad(b0, a1, a2, m->Omega[i], w1o, w2o, &ow1[i], &ow2[i]);
            uf[i] = tt_lpf_biquad(b0, a1, a2, s->u_last[i], w1u, w2u, &uw1[i], &uw2[i]);
        } else {
            omf[i] = m->Omega[i];
            uf[i] = s->u_last[i];
            ow1[i] = w1o; ow2[i] = w2o;
            uw1[i] = w1u; uw2[i] = w2u;
        }
        omdf[i] = s->primed > 0 ? (omf[i] - s->om_f_prev[i]) / dt : TT_R(0.0);
    }

    for (i = 0; i < 3; ++i) {
        const tt_real J = p->outer.J[i];
        const tt_real nu = o.x2c_dot[i] - p->outer.k2[i] * o.e2[i] - o.RinvT_e1[i];
        out->e1[i] = o.e1[i];
        out->e2[i] = o.e2[i];
        out->v[i] = omdf[i] - uf[i] / J;
        out->u[i] = uf[i] + J * (nu - omdf[i]); /* the increment on the applied torque */
        e0n[i] = s->e0[i] + dt * o.e1[i];
    }
    out->th1_hat = 0;
    out->th2_hat = 0;
    out->r = 0;
    out->theta_norm = 0;

    if (tt_saturate(&p->outer, out->u, sat) && p->outer.anti_windup)
        for (i = 0; i < 3; ++i)
            if (tt_winds_up(sat, i, -o.e1[i])) e0n[i] = s->e0[i]; /* du_i/de0_i < 0 */

    /* Commit only a finite new state: otherwise hold and report. */
    if (!tt_all_finite(out->u, 3) || !tt_all_finite(out->v, 3) || !tt_all_finite(e0n, 3)
        || !tt_all_finite(ow1, 3) || !tt_all_finite(ow2, 3) || !tt_all_finite(uw1, 3)
        || !tt_all_finite(uw2, 3) || !tt_all_finite(omf, 3)) {
        tt_hold(s->u_last, out);
        return TT_ERR_OUTPUT_NONFINITE;
    }
    for (i = 0; i < 3; ++i) {
        s->e0[i] = e0n[i];
        s->om_w1[i] = ow1[i];
        s->om_w2[i] = ow2[i];
        s->u_w1[i] = uw1[i];
        s->u_w2[i] = uw2[i];
        s->om_f_prev[i] = omf[i];
        s->u_last[i] = out->u[i];
    }
    s->primed = 1;
    return TT_OK;
}

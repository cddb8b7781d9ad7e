/* lpf.c - second-order Butterworth low-pass filter, bilinear transform with prewarping (tt_lpf.h). */
#include "tiltri/flight/tt_lpf.h"

#include "tiltri/flight/tt_outer.h"

#define LPF_PI TT_R(3.14159265358979323846)

typedef struct {
    int pass;          /* 1: cutoff <= 0, output = input */
    tt_real b0, a1, a2; /* H(z) = b0 (1 + 2 z^-1 + z^-2) / (1 + a1 z^-1 + a2 z^-2) */
} lpf_coef;

tt_status tt_lpf_check(const tt_lpf_params *p, const char **field)
{
    if (!p) return TT_ERR_NULL;
    if (!(p->sample_hz > 0) || !tt_isfinite(p->sample_hz)) return tt_reject(field, "sample_hz");
    if (!tt_isfinite(p->cutoff_hz) || !(p->cutoff_hz < TT_R(0.5) * p->sample_hz))
        return tt_reject(field, "cutoff_hz");
    return TT_OK;
}

/* The coefficients of p (valid params assumed, see tt_lpf_check). */
static void design(const tt_lpf_params *p, lpf_coef *c)
{
    c->pass = !(p->cutoff_hz > 0);
    if (c->pass) {
        c->b0 = 1;
        c->a1 = 0;
        c->a2 = 0;
        return;
    }
    tt_lpf_coefficients(LPF_PI * p->cutoff_hz / p->sample_hz, &c->b0, &c->a1, &c->a2);
}

/* The coefficients of p: those the state keeps when they were formed from the same params. */
static void coef(const tt_lpf_params *p, const tt_lpf_state *s, lpf_coef *c)
{
    if (s->design_hz[0] == p->cutoff_hz && s->design_hz[1] == p->sample_hz) {
        c->pass = !(p->cutoff_hz > 0);
        c->b0 = s->b0;
        c->a1 = s->a1;
        c->a2 = s->a2;
        return;
    }
    design(p, c);
}

static void keep(const tt_lpf_params *p, const lpf_coef *c, tt_lpf_state *s)
{
    s->design_hz[0] = p->cutoff_hz;
    s->design_hz[1] = p->sample_hz;
    s->b0 = c->b0;
    s->a1 = c->a1;
    s->a2 = c->a2;
}

tt_status tt_lpf_init(const tt_lpf_params *p, tt_lpf_state *s, const tt_real x0[3])
{
    return tt_lpf_reset(p, s, x0);
}

tt_status tt_lpf_reset(const tt_lpf_params *p, tt_lpf_state *s, const tt_real x0[3])
{
    lpf_coef c;
    tt_real x[3], w[3];
    tt_status st;
    int i;
    if (!p || !s) return TT_ERR_NULL;
    st = tt_lpf_check(p, 0);
    if (st != TT_OK) return st;
    for (i = 0; i < 3; ++i) x[i] = x0 ? x0[i] : 0;
    if (!tt_all_finite(x, 3)) return TT_ERR_INPUT_NONFINITE;
    design(p, &c);
    /* steady state of w = x - (a1 + a2) w: w = x/(1 + a1 + a2) = x/(b0 + b1 + b2) */
    for (i = 0; i < 3; ++i) w[i] = c.pass ? x[i] : x[i] / (TT_R(4.0) * c.b0);
    if (!tt_all_finite(w, 3)) return TT_ERR_OUTPUT_NONFINITE;
    for (i = 0; i < 3; ++i) {
        s->w1[i] = w[i];
        s->w2[i] = w[i];
        s->y[i] = x[i];
    }
    keep(p, &c, s);
    return TT_OK;
}

tt_status tt_lpf_step(const tt_lpf_params *p, tt_lpf_state *s, const tt_real in[3], tt_real out[3])
{
    lpf_coef c;
    tt_real w0[3], w1[3], y[3]; /* the new delay elements and the output */
    tt_status st;
    int i;
    if (!p || !s || !in || !out) return TT_ERR_NULL;
    st = tt_lpf_check(p, 0);
    if (st == TT_OK && !tt_all_finite(in, 3)) st = TT_ERR_INPUT_NONFINITE;
    if (st == TT_OK) {
        coef(p, s, &c);
        for (i = 0; i < 3; ++i) {
            if (c.pass) {
                w0[i] = w1[i] = y[i] = in[i];
            } else {
                y[i] = tt_lpf_biquad(c.b0, c.a1, c.a2, in[i], s->w1[i], s->w2[i], &w0[i], &w1[i]);
            }
        }
        if (!tt_all_finite(w0, 3) || !tt_all_finite(y, 3)) st = TT_ERR_OUTPUT_NONFINITE;
    }
    if (st != TT_OK) {
        for (i = 0; i < 3; ++i) out[i] = s->y[i];
        return st;
    }
    for (i = 0; i < 3; ++i) {
        s->w2[i] = w1[i];
        s->w1[i] = w0[i];
        s->y[i] = y[i];
        out[i] = y[i];
    }
    keep(p, &c, s);
    return TT_OK;
}

/*
 * tt_lpf.h - second-order Butterworth low-pass filter on three axes (flight software), the
 * filter a flight stack runs on the gyro before the attitude law (the design of PX4's
 * IMU_GYRO_CUTOFF, LowPassFilter2p).
 *
 * Design: the analog Butterworth prototype H(s) = 1 / (s^2/wa^2 + sqrt(2) s/wa + 1) mapped by
 * the bilinear transform s = (2/T) (1 - z^-1)/(1 + z^-1), T = 1/f_s, with the analog cutoff
 * prewarped, wa = (2/T) tan(pi f_c/f_s), so that the discrete filter has its -3 dB point at
 * exactly f_c. With W = tan(pi f_c/f_s) and c = 1 + sqrt(2) W + W^2:
 *
 *   H(z) = b0 (1 + 2 z^-1 + z^-2) / (1 + a1 z^-1 + a2 z^-2),
 *   b0 = W^2/c,  a1 = 2 (W^2 - 1)/c,  a2 = (1 - sqrt(2) W + W^2)/c,
 *
 * run in direct form II per axis: w[n] = x[n] - a1 w[n-1] - a2 w[n-2],
 * y[n] = b0 (w[n] + 2 w[n-1] + w[n-2]). Its response at frequency f is, with
 * r = tan(pi f/f_s)/W,
 *
 *   |H| = 1/sqrt(1 + r^4),  arg H = -atan2(sqrt(2) r, 1 - r^2)   (so |H(f_c)| = 1/sqrt(2), -90 deg),
 *
 * and its DC gain is 1 (b0 + b1 + b2 = 1 + a1 + a2 = 4 W^2/c).
 *
 * The coefficients are formed from the params (one tan and one division for the three axes);
 * the state keeps them with the f_c and f_s they were formed from and a step forms them again
 * when the params differ, so the params are the only source of truth. Besides them the state is
 * the two delay elements per axis and the last valid output. A change of f_c between steps acts
 * at once; reset for a start without transient.
 *
 * Precision: 1 + a1 + a2 = 4 W^2/c shrinks as (pi f_c/f_s)^2, so the feedback loses digits as
 * f_c/f_s falls. In float (TT_SINGLE_PRECISION) the DC gain is within 1e-4 of 1 down to
 * f_c/f_s = 0.01 (measured by test_estimation: 2e-6 at 0.05, 2e-5 at 0.01, 8e-4 at 0.002, growing
 * as (f_s/f_c)^2); in double within 1e-12 over that range.
 */
#ifndef TILTRI_TT_LPF_H
#define TILTRI_TT_LPF_H

#include "tiltri/tt_params.h"
#include "tiltri/tt_config.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_TABLE_tt_lpf_params(PARAM, MEMBER)                                                          \
    PARAM(S, tt_real, cutoff_hz, 1, 1, "Hz", (0), 0, TT_INF, TT_HI_OPEN, "sensors.gyro_cutoff_hz",     \
      "-3 dB frequency f_c of the gyro's Butterworth low-pass, < sample_hz/2; 0: none "                 \
      "(output = input, bit for bit; so is any cutoff <= 0)")                                          \
    PARAM(S, tt_real, sample_hz, 1, 1, "Hz", (1000), 0, TT_INF, TT_OPEN, "",                           \
      "sample frequency f_s: 1 / simulation.controller_period_s")
TT_STRUCT(tt_lpf_params);

typedef struct {
    /* [in]: the unit of the filtered signal, e.g. rad/s for a gyro */
    tt_real w1[3]; /* delay element w[n-1] per axis; x/(1 + a1 + a2) at rest at x    [in] */
    tt_real w2[3]; /* delay element w[n-2] per axis                                  [in] */
    tt_real y[3];  /* last valid output, held by a failed step                      [in] */
    tt_real design_hz[2]; /* cutoff_hz, sample_hz the coefficients were formed from [Hz] */
    tt_real b0, a1, a2;   /* those coefficients of H(z) (cutoff <= 0: 1, 0, 0)        [-]  */
} tt_lpf_state;

/* Validate: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member: "sample_hz"
 * (not > 0 or not finite), "cutoff_hz" (not finite, or >= sample_hz/2: no discrete Butterworth
 * filter exists there, and a cutoff past Nyquist is rejected rather than silently passed through). */
tt_status tt_lpf_check(const tt_lpf_params *p, const char **field);

/* The design above at a = pi f_c / f_s in (0, pi/2): b0, a1, a2 of H(z). Shared by every filter of
 * this design in the flight software (the gyro low-pass, PID's D term, INDI's filters). */
static inline void tt_lpf_coefficients(tt_real a, tt_real *b0, tt_real *a1, tt_real *a2)
{
    const tt_real sqrt2 = TT_R(1.41421356237309504880);
    const tt_real w = tt_sin(a) / tt_cos(a), w2 = w * w; /* W = tan(a); cos(a) > 0 */
    const tt_real inv = TT_R(1.0) / (TT_R(1.0) + sqrt2 * w + w2);
    *b0 = w2 * inv;
    *a1 = TT_R(2.0) * (w2 - TT_R(1.0)) * inv;
    *a2 = (TT_R(1.0) - sqrt2 * w + w2) * inv;
}

/* One direct-form-II sample of that H(z): w = x - a1 w1 - a2 w2, returns y = b0 (w + 2 w1 + w2) and
 * writes the new delay elements w (to *n1) and w1 (to *n2). Shared by the gyro low-pass and INDI. */
static inline tt_real tt_lpf_biquad(tt_real b0, tt_real a1, tt_real a2, tt_real x, tt_real w1, tt_real w2,
                                    tt_real *n1, tt_real *n2)
{
    const tt_real w = x - a1 * w1 - a2 * w2;
    *n1 = w;
    *n2 = w1;
    return b0 * (w + TT_R(2.0) * w1 + w2);
}

/* Validate p and reset to x0. */
tt_status tt_lpf_init(const tt_lpf_params *p, tt_lpf_state *s, const tt_real x0[3]);

/* Set the state to the filter's steady state at the constant input x0 (NULL: zero), so that a
 * step with input x0 returns x0 with no start transient; the held output is x0.
 * TT_ERR_PARAM for invalid p, TT_ERR_INPUT_NONFINITE for NaN/Inf in x0; on error s is untouched. */
tt_status tt_lpf_reset(const tt_lpf_params *p, tt_lpf_state *s, const tt_real x0[3]);

/* One sample on the three axes, in[3] -> out[3] (out may alias in). On error (TT_ERR_PARAM for
 * params made invalid since init, TT_ERR_INPUT_NONFINITE for NaN/Inf on any axis,
 * TT_ERR_OUTPUT_NONFINITE on overflow) the state is untouched and out holds the last valid
 * output, all three axes. */
tt_status tt_lpf_step(const tt_lpf_params *p, tt_lpf_state *s, const tt_real in[3], tt_real out[3]);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_LPF_H */

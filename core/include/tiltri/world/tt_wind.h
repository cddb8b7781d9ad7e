/*
 * tt_wind.h - the wind at the vehicle (simulated world, double): a mean wind, Dryden turbulence
 * and discrete 1-cosine gusts, sampled at each plant step and held over it.
 *
 *   w(t_k) = mean + T_nh [u_k, v_k, w_k] + sum_j g_j(t_k)          (NED, the air's velocity [m/s])
 *
 * Turbulence: the Dryden forms of MIL-F-8785C / MIL-HDBK-1797 at low altitude (h < 1000 ft, h
 * in feet below; lengths converted to metres):
 *   L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2
 *   sigma_w = 0.1 W20,  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4
 *   H_u(s) ~ 1 / (1 + tau_u s),  H_v(s) ~ (1 + sqrt(3) tau_v s) / (1 + tau_v s)^2  (w as v),
 *   tau_* = L_* / V,
 * each scaled so that its stationary standard deviation is sigma_*, with the autocorrelations
 * R_u(xi) = sigma_u^2 exp(-xi / L_u) and R_v(xi) = sigma_v^2 (1 - xi / (2 L_v)) exp(-xi / L_v)
 * of the frozen field carried past at the speed V (for a hovering vehicle: the mean wind's speed;
 * Taylor's hypothesis). W20 is the wind speed at 20 ft: light 15 kt (7.7 m/s), moderate 30 kt
 * (15.4 m/s), severe 45 kt (23.2 m/s). u lies along the mean wind's horizontal direction (north
 * without one), v horizontal to its right, w down.
 *
 * Discretisation, exact at the plant step h: u_{k+1} = e^{-h/tau} u_k + sigma_u sqrt(1 -
 * e^{-2h/tau}) n_{k+1}; v and w from the two-state realisation x' = A x + B n, A = [-a 1; 0 -a],
 * B = [0; 1], a = 1/tau, y = C x: x_{k+1} = e^{Ah} x_k + chol(Q_h) n_{k+1}, Q_h = int_0^h e^{As} B B'
 * e^{A's} ds (series for a h < 1, closed form above). The state starts from the stationary
 * distribution (counter 0), so the turbulence is stationary from t = 0. The normals are the
 * counter-based ones (tt_rng.h) of the wind's seed, stream 0 for u, 1 and 2 for v, 3 and 4 for w,
 * counter k: a seed gives the same wind whatever else changes.
 *
 * Gust j: g_j(t) = peak_j (1 - cos(2 pi (t - start_j) / duration_j)) / 2 for start_j <= t <=
 * start_j + duration_j, else 0 (the full 1-cosine of MIL-F-8785C's discrete gust, in time).
 */
#ifndef TILTRI_TT_WIND_H
#define TILTRI_TT_WIND_H

#include <stdint.h>

#include "tiltri/tt_params.h"
#include "tiltri/tt_config.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_WIND_MAX_GUSTS 4

#define TT_TABLE_tt_wind_params(PARAM, MEMBER)                                                                   \
    PARAM(V, double, mean, 3, 1, "m/s", (0), -TT_INF, TT_INF, TT_OPEN, "world.wind.mean_ned_m_s",                \
          "mean wind, NED: the velocity of the air")                                                             \
    PARAM(S, double, w20, 1, 1, "m/s", (0), 0, TT_INF, TT_HI_OPEN, "world.wind.turbulence_w20_m_s",              \
          "W20, the wind speed at 20 ft that sets the Dryden intensity; 0: no turbulence")                       \
    PARAM(S, double, altitude, 1, 1, "m", (10), 3.048, 304.8, TT_CLOSED, "world.wind.turbulence_altitude_m",     \
          "altitude of the low-altitude scale lengths (10 to 1000 ft)")                                          \
    PARAM(S, double, speed, 1, 1, "m/s", (5), 0, TT_INF, TT_OPEN, "world.wind.turbulence_speed_m_s",             \
          "V, the speed the frozen turbulence field passes the vehicle at (hover: the mean wind speed)")         \
    PARAM(S, uint64_t, seed, 1, 1, "-", (0), 0, TT_INF, TT_CLOSED, "world.wind.seed", "seed of the turbulence")  \
    MEMBER(S, int, n_gusts, 1, 1, "-", "0..TT_WIND_MAX_GUSTS: the number of world.wind.gusts")                   \
    PARAM(V, double, gust_start, TT_WIND_MAX_GUSTS, 1, "s", (0), 0, TT_INF, TT_HI_OPEN,                          \
          "world.wind.gusts[].start_s", "start of the gust")                                                     \
    PARAM(V, double, gust_duration, TT_WIND_MAX_GUSTS, 1, "s", (1), 0, TT_INF, TT_OPEN,                          \
          "world.wind.gusts[].duration_s", "its length: up and down again")                                      \
    PARAM(A, double, gust_peak, TT_WIND_MAX_GUSTS, 3, "m/s", (0), -TT_INF, TT_INF, TT_OPEN,                      \
          "world.wind.gusts[].peak_ned_m_s", "its largest velocity, NED, at mid-gust")
TT_STRUCT(tt_wind_params);

typedef struct {
    uint64_t k;            /* plant steps since reset                                  [-]   */
    double h;              /* the plant step                                           [s]   */
    int turbulent;         /* 1: W20 > 0                                               [-]   */
    double dir[3][3];      /* NED directions of u, v and w                             [-]   */
    double sigma[3];       /* sigma_u, sigma_v, sigma_w                                [m/s] */
    double phi_u, q_u;     /* u: e^{-h/tau_u}, sigma_u sqrt(1 - e^{-2h/tau_u})         [-], [m/s] */
    double phi[2][2];      /* v, w: e^{-a h} and h e^{-a h} (the entries of e^{Ah})    [-], [s] */
    double chol[2][3];     /* v, w: chol(Q_h): L11, L21, L22                           [s^(1/2)...] */
    double c[2][2];        /* v, w: C = [c1 c2], scaled for sigma                      */
    uint64_t key[5];       /* tt_rng_key of streams 0..4                               [-]   */
    double u;              /* u_k                                                      [m/s] */
    double x[2][2];        /* v, w: their two states                                   */
} tt_wind_state;

/* Check params: TT_OK, or TT_ERR_PARAM with *field (when not NULL) naming the member. */
tt_status tt_wind_check(const tt_wind_params *p, const char **field);

/* Back to t = 0 with plant step h [s]: the turbulence drawn from its stationary distribution. */
void tt_wind_reset(const tt_wind_params *p, double h, tt_wind_state *s);

/* The wind at the current step's start t = k h, NED [m/s]. */
void tt_wind_now(const tt_wind_params *p, const tt_wind_state *s, double w[3]);

/* Advance to the next step. */
void tt_wind_advance(const tt_wind_params *p, tt_wind_state *s);

/* The Dryden scale lengths L_u, L_v, L_w [m] and intensities sigma_u, sigma_v, sigma_w [m/s]. */
void tt_wind_dryden(const tt_wind_params *p, double L[3], double sigma[3]);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_WIND_H */

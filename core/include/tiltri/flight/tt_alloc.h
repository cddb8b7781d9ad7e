/*
 * tt_alloc.h - control allocation of a tilt tri-rotor: from the demand
 * d = [T; tau_x; tau_y; tau_z] of the attitude and altitude loops to rotor speeds and tilts.
 *
 * Airframe. Rotor i (i < n_rotors <= TT_ALLOC_MAX_ROTORS) sits at r_i (body FRD, about the
 * centre of gravity) and pushes along a_i(alpha_i) = cos(alpha_i) a0_i + sin(alpha_i) (h_i x a0_i),
 * where a0_i is its unit thrust axis at tilt 0 and h_i the unit hinge of its tilt servo
 * (h_i = 0: no servo, a_i = a0_i). Thrust T_i = k_f w_i |w_i|; the reaction torque is
 * -s_i k_m w_i |w_i| a_i = -s_i (k_m / k_f) T_i a_i (s_i = +1: the rotor turns positively about
 * a_i). Body wrench: F = sum T_i a_i, M = sum T_i (r_i x a_i) - s_i (k_m / k_f) T_i a_i.
 * The demand is T = -F_z (thrust along body -z) and tau = M; the lateral forces F_x, F_y are
 * not controlled: they are whatever the tilts give.
 *
 * Exact allocation. In the virtual inputs v_i = (T_i cos alpha_i, T_i sin alpha_i) of a rotor
 * with servo, and v_i = T_i of a rotor without, the demand is linear: d = B v with B (4 x m,
 * m <= 6) constant. The allocator takes the minimum-norm solution v = B^+ d, B^+ = B^T (B B^T)^-1
 * (formed once, by Gauss-Jordan elimination on B B^T, and kept in the state while the params stay
 * the same: a step is one m x 4 product), then
 * T_i = sqrt(v_i1^2 + v_i2^2), alpha_i = atan2(v_i2, v_i1),
 * w_i = sqrt(T_i / k_f). When these respect every limit, the demand is met to rounding.
 * A servo whose range is a single angle (tilt_min = tilt_max, ideal = 0) is a fixed rotor at it.
 *
 * Ideal mode (ideal = 1): no speed, tilt or sign limits; a tilt takes the branch |alpha| <= 90 deg
 * with T_i of the sign of v_i1, and w_i = sign(T_i) sqrt(|T_i| / k_f): every demand is exact.
 *
 * Saturation (ideal = 0), priority: roll and pitch torque first, then yaw torque, then thrust.
 * Limits: T_i in [k_f w_min^2, k_f w_max^2], alpha_i in [tilt_min_i, tilt_max_i]. When the
 * minimum-norm command breaks a limit, a sequential desaturation (in the spirit of PX4's
 * ControlAllocationSequentialDesaturation) searches along the columns of B^+:
 *   1. the largest q in [0, 1] for which some thrust t makes B^+ [t, q tau_x, q tau_y, 0]
 *      feasible (roll and pitch scaled together: their direction is kept; thrust is free);
 *   2. with that q, the largest y in [0, 1] for which some t makes
 *      B^+ [t, q tau_x, q tau_y, y tau_z] feasible (thrust still free);
 *   3. with q and y, the feasible t nearest the demanded thrust.
 * Each search is a bisection (TT_ALLOC_BISECT steps) on a set that is convex: the feasible
 * (T_i, alpha_i) of a rotor with servo is replaced by the convex part of it that lies beyond the
 * tangent to the inner circle T_i = T_min at the middle of the tilt range (the same set when
 * T_min = 0; elsewhere it gives up the thrusts between T_min and T_min / cos(alpha_i - mid-range),
 * a sliver next to the inner circle). The null space of B is not used. The priority is
 * lexicographic: an axis is given up only as far as a higher one needs; a lower axis that costs
 * a higher one nothing is kept (while roll and pitch saturate, a tail servo's yaw, say). What the searches leave outside a limit (rounding, or an airframe for
 * which no thrust-only command is feasible) is clipped: with ideal = 0 the commands always
 * respect the limits. The demand is first bounded to twice what the rotors can produce at all,
 * which changes no result and keeps every intermediate finite.
 *
 * Use: tt_alloc_init() once (validates params, sets the idle command), tt_alloc_step() each
 * sample, tt_alloc_reset() to go back to the idle command.
 */
#ifndef TILTRI_TT_ALLOC_H
#define TILTRI_TT_ALLOC_H

#include "tiltri/tt_params.h"
#include "tiltri/tt_config.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_ALLOC_MAX_ROTORS 3 /* capacity: rotors of one airframe                        */
#define TT_ALLOC_MAX_INPUTS 6 /* virtual inputs: 2 per rotor with servo, 1 per fixed rotor */

/* An axis counts as missing (tt_alloc_check) when its row of B, with its projection on the rows
 * of the axes before it (thrust, roll, pitch, yaw) removed, keeps less than this share of its
 * norm: the sine of its angle to the span of those rows.                                    [-] */
#define TT_ALLOC_RANK_TOL TT_R(1e-3)
/* |a0_i| and |h_i| must be 1, and h_i . a0_i 0, to within this.                             [-] */
#define TT_ALLOC_UNIT_TOL TT_R(1e-5)
/* bisection steps of each desaturation search: resolution 2^-TT_ALLOC_BISECT of the scale */
#ifdef TT_SINGLE_PRECISION
#define TT_ALLOC_BISECT 24
#else
#define TT_ALLOC_BISECT 40
#endif

#define TT_TABLE_tt_alloc_params(PARAM, MEMBER)                                                                          \
    MEMBER(S, int, n_rotors, 1, 1, "-", "rotors in use, 1..TT_ALLOC_MAX_ROTORS")                                         \
    /* the allocator's model of the airframe: the keys of the vehicle's (tt_vehicle.h) */                                \
    PARAM(A, tt_real, pos, TT_ALLOC_MAX_ROTORS, 3, "m", (TT_REQUIRED), -TT_INF, TT_INF, TT_OPEN,                         \
          "vehicle.airframe.rotors[].position_m", "r_i, hub about the CG, body FRD")                                     \
    PARAM(A, tt_real, axis0, TT_ALLOC_MAX_ROTORS, 3, "-", (0, 0, -1), -TT_INF, TT_INF, TT_OPEN,                          \
          "vehicle.airframe.rotors[].axis", "a0_i, unit thrust axis at tilt 0")                                          \
    PARAM(A, tt_real, hinge, TT_ALLOC_MAX_ROTORS, 3, "-", (0), -TT_INF, TT_INF, TT_OPEN,                                 \
          "vehicle.airframe.rotors[].hinge", "h_i, unit servo hinge, h_i . a0_i = 0; (0, 0, 0): the rotor has no servo") \
    PARAM(V, int, spin, TT_ALLOC_MAX_ROTORS, 1, "-", (TT_REQUIRED), -1, 1, TT_CLOSED,                                    \
          "vehicle.airframe.rotors[].spin", "s_i, +1 or -1")                                                             \
    PARAM(S, tt_real, k_f, 1, 1, "N s^2", (TT_REQUIRED), 0, TT_INF, TT_OPEN, "vehicle.airframe.k_f_n_s2",                \
          "thrust coefficient")                                                                                          \
    PARAM(S, tt_real, k_m, 1, 1, "N m s^2", (TT_REQUIRED), 0, TT_INF, TT_HI_OPEN,                                        \
          "vehicle.airframe.k_m_n_m_s2", "reaction-torque coefficient")                                                  \
    PARAM(S, tt_real, w_min, 1, 1, "rad/s", (TT_REQUIRED), 0, TT_INF, TT_HI_OPEN,                                        \
          "vehicle.airframe.rotor_speed_min_rad_s", "lowest rotor speed, 0 <= w_min < w_max")                            \
    PARAM(S, tt_real, w_max, 1, 1, "rad/s", (TT_REQUIRED), 0, TT_INF, TT_OPEN,                                           \
          "vehicle.airframe.rotor_speed_max_rad_s", "highest rotor speed")                                               \
    PARAM(V, tt_real, tilt_min, TT_ALLOC_MAX_ROTORS, 1, "rad", (0), -TT_INF, TT_INF, TT_OPEN,                            \
          "vehicle.airframe.rotors[].tilt_min_deg", "lowest servo tilt, -pi <= tilt_min_i <= tilt_max_i")                \
    PARAM(V, tt_real, tilt_max, TT_ALLOC_MAX_ROTORS, 1, "rad", (0), -TT_INF, TT_INF, TT_OPEN,                            \
          "vehicle.airframe.rotors[].tilt_max_deg", "highest servo tilt, <= pi, spanning at most pi")                    \
    PARAM(S, int, ideal, 1, 1, "-", (0), 0, 1, TT_CLOSED, "vehicle.actuators.ideal",                                     \
          "1: no speed, tilt or sign limits; 0: limits")
TT_STRUCT(tt_alloc_params);

/* What one step commands; entries of rotors i >= n_rotors are 0. */
#define TT_TABLE_tt_alloc_output(PARAM, MEMBER)                                                        \
    MEMBER(V, tt_real, w_cmd, TT_ALLOC_MAX_ROTORS, 1, "rad/s", "rotor speed command w_i")              \
    MEMBER(V, tt_real, tilt_cmd, TT_ALLOC_MAX_ROTORS, 1, "rad", "servo tilt alpha_i; 0 without servo") \
    MEMBER(V, tt_real, thrust, TT_ALLOC_MAX_ROTORS, 1, "N", "T_i = k_f w_i |w_i| of the command")      \
    MEMBER(V, tt_real, wrench, 4, 1, "N; N m", "achieved [T; tau] of the command (forward model)")     \
    MEMBER(V, tt_real, error, 4, 1, "N; N m", "wrench - demand; 0 after reset")                        \
    MEMBER(S, int, saturated, 1, 1, "-", "1 when a limit was active and the demand was desaturated")
TT_STRUCT(tt_alloc_output);

/* What the allocator derives from its params alone: B, its pseudo-inverse and the convex
 * limit sets of the desaturation. tt_alloc_reset derives it; tt_alloc_step derives it again
 * only when its params differ, byte by byte, from those it was derived from (so a step never
 * uses a model of other params, and the model costs nothing in the steps between). */
#define TT_TABLE_tt_alloc_model(PARAM, MEMBER)                                                                                                           \
    MEMBER(S, tt_alloc_params, p, 1, 1, "", "the params it was derived from")                                                                            \
    MEMBER(A, tt_real, B, 4, TT_ALLOC_MAX_INPUTS, "-; m", "[T; tau] per unit virtual input")                                                             \
    MEMBER(A, tt_real, P, TT_ALLOC_MAX_INPUTS, 4, "-; 1/m", "B^+ = B^T (B B^T)^-1")                                                                      \
    MEMBER(V, tt_real, lock, TT_ALLOC_MAX_ROTORS, 1, "rad", "tilt of a fixed axis (0 or the locked servo)")                                              \
    MEMBER(S, tt_real, tmin, 1, 1, "N", "thrust range k_f w_min^2, k_f w_max^2")                                                                         \
    MEMBER(S, tt_real, tmax, 1, 1, "N", "thrust range k_f w_min^2, k_f w_max^2")                                                                         \
    MEMBER(A, tt_real2, n, TT_ALLOC_MAX_ROTORS, 3, "-",                                                                                                  \
      "normals of a rotor's convex set: tilt >= tilt_min, tilt <= tilt_max, beyond the tangent to T = tmin at mid-range (rotors with 2 virtual inputs)") \
    MEMBER(V, int, col, TT_ALLOC_MAX_ROTORS, 1, "-", "first column of rotor i in B")                                                                     \
    MEMBER(V, int, nv, TT_ALLOC_MAX_ROTORS, 1, "-", "2: tilt free, 1: fixed axis")                                                                       \
    MEMBER(S, int, m, 1, 1, "-", "number of virtual inputs")                                                                                             \
    MEMBER(S, int, valid, 1, 1, "-", "1: derived from p, B of full row rank")
TT_STRUCT(tt_alloc_model);

#define TT_TABLE_tt_alloc_state(PARAM, MEMBER)                           \
    MEMBER(S, tt_alloc_output, last, 1, 1, "",                           \
      "output of the last valid step (idle after reset), held on error") \
    MEMBER(S, tt_alloc_model, model, 1, 1, "", "derived from the params (see tt_alloc_model)")
TT_STRUCT(tt_alloc_state);

/* Validate params: TT_OK, or TT_ERR_PARAM with *field (when field is not NULL) naming the first
 * rejected member: "n_rotors", then rotor by rotor "pos", "axis0", "hinge", "spin", "tilt_min",
 * "tilt_max", then "k_f", "k_m", "w_min", "w_max", "ideal"; or, when the airframe cannot produce
 * every axis of the demand, the first missing axis: "thrust", "roll", "pitch" or "yaw" (rank of
 * B, which does not depend on the operating point; see TT_ALLOC_RANK_TOL). Members of rotors
 * i >= n_rotors are not read. */
tt_status tt_alloc_check(const tt_alloc_params *p, const char **field);

/* Validate params (tt_alloc_check); on success set *s to the idle command (tt_alloc_reset). */
tt_status tt_alloc_init(const tt_alloc_params *p, tt_alloc_state *s);

/* Back to the idle command: w_i = w_min (0 when ideal), tilts at 0 moved into their range,
 * its wrench, error 0, saturated 0; the model derived from p (p assumed validated by
 * tt_alloc_init). */
void tt_alloc_reset(const tt_alloc_params *p, tt_alloc_state *s);

/* Allocate demand = [T [N]; tau_x, tau_y, tau_z [N m]]. On error the state is left untouched
 * and *out is the last valid output: TT_ERR_INPUT_NONFINITE for NaN/Inf in the demand,
 * TT_ERR_OUTPUT_NONFINITE when the command would not be finite, TT_ERR_PARAM when B lacks
 * an axis (rank below 4: params not validated). */
tt_status tt_alloc_step(const tt_alloc_params *p, tt_alloc_state *s, const tt_real demand[4],
                        tt_alloc_output *out);

/* Forward model: wrench6 = [F [N]; M [N m]] in body FRD of rotor speeds w [rad/s] and tilts
 * [rad] (ignored for rotors without servo), each rotor's thrust and reaction torque scaled by
 * its effectiveness eta_i [-] (1 = healthy, 0 = lost). tilt NULL: all 0; eta NULL: all 1.
 * Writes nothing when p, w or wrench6 is NULL. */
void tt_alloc_wrench(const tt_alloc_params *p, const tt_real w[TT_ALLOC_MAX_ROTORS],
                     const tt_real tilt[TT_ALLOC_MAX_ROTORS], const tt_real eta[TT_ALLOC_MAX_ROTORS],
                     tt_real wrench6[6]);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_ALLOC_H */

/*
 * tt_config.h - precision selection, math wrappers and status codes.
 *
 * The controllers compute in `tt_real`: double by default, float when the
 * core is compiled with TT_SINGLE_PRECISION (the embedded build). The plant
 * and the simulation loop always integrate in double: they model the
 * vehicle, not the flight computer.
 */
#ifndef TILTRI_TT_CONFIG_H
#define TILTRI_TT_CONFIG_H

#include <float.h>
#include <math.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifdef TT_SINGLE_PRECISION
typedef float tt_real;
#define TT_REAL_MAX FLT_MAX
#define TT_R(x) (x##f)
#define tt_sqrt sqrtf
#define tt_exp expf
#define tt_sin sinf
#define tt_cos cosf
#define tt_fabs fabsf
#else
typedef double tt_real;
#define TT_REAL_MAX DBL_MAX
#define TT_R(x) (x)
#define tt_sqrt sqrt
#define tt_exp exp
#define tt_sin sin
#define tt_cos cos
#define tt_fabs fabs
#endif

/* Finite check that survives -ffinite-math-only is not attempted: the core is
 * never compiled with fast-math (see CMakeLists.txt). */
#define tt_isfinite(x) isfinite(x)

/* |cos(theta)| below this is treated as gimbal lock: R(Z) of (2) is singular. */
#define TT_GIMBAL_COS_MIN TT_R(1e-6)

/* Every step returns one of these. 0 is success; the rest say what went wrong. */
typedef enum {
    TT_OK = 0,
    TT_ERR_NULL = 1,             /* a required pointer was NULL */
    TT_ERR_PARAM = 2,            /* a parameter is outside its valid range */
    TT_ERR_DT = 3,               /* dt <= 0 or not finite */
    TT_ERR_INPUT_NONFINITE = 4,  /* measurement or reference holds NaN/Inf */
    TT_ERR_SINGULAR = 5,         /* attitude at gimbal lock, |cos(theta)| tiny */
    TT_ERR_OUTPUT_NONFINITE = 6, /* the law produced NaN/Inf; state not committed */
    TT_ERR_PLANT_NONFINITE = 7,  /* the simulated plant state became NaN/Inf */
    TT_ERR_CALLBACK = 8,         /* a controller supplied from outside the core failed */
    TT_ERR_ENVELOPE = 9,         /* the plant left its stated envelope (|pitch| at its bound) */
    TT_STOP_LANDED = 10,         /* the vehicle touched the ground slowly and level: the run ends */
    TT_STOP_CRASHED = 11,        /* it touched the ground otherwise */
    TT_STATUS_COUNT = 12         /* number of codes above (not a status)              */
} tt_status;

/* Human-readable meaning of a status code (static string, never NULL). */
const char *tt_status_str(int status);

/* The enum name of a status code ("TT_ERR_PARAM"), or NULL outside 0..TT_STATUS_COUNT-1:
 * bindings read the codes from here instead of re-typing them. */
const char *tt_status_name(int status);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_CONFIG_H */

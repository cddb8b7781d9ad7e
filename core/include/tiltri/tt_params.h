/*
 * tt_params.h - one table per struct: each public struct of the core is declared once, as an
 * X-macro table of its members beside the code that uses it, and expanded here into the C
 * struct and, in the registry (sim/params.c), into the table a binding reads at load: each
 * member's C type and count, offset and size, unit, default, allowed range, scenario key and
 * a one-line meaning. The Python structures, the scenario's checks of each block, the key
 * tables of docs/scenarios.md and the ABI check are all built from that one table.
 *
 * The table of a struct is the macro TT_TABLE_ followed by the struct's name (the registry
 * finds it by that name) of two row macros, PARAM for a parameter a scenario sets and MEMBER for
 * any other member (a state, a telemetry signal, a pointer):
 *
 *   #define TT_TABLE_tt_stsmc_params(PARAM, MEMBER)                                           \
 *       MEMBER(S, tt_outer_params, outer, 1, 1, "", "J, k0, k1, k2, u_max, anti_windup")     \
 *       PARAM(V, tt_real, k1, 3, 1, "rad^(1/2)/s^(3/2)", (8, 8, 8), 0, TT_INF, TT_OPEN,      \
 *             "control.stsmc.k1", "gain on |e2|^(1/2) sign(e2)")
 *   TT_STRUCT(tt_stsmc_params);
 *
 *   PARAM(shape, type, name, n0, n1, unit, default, lo, hi, ends, key, meaning)
 *   MEMBER(shape, type, name, n0, n1, unit, meaning)
 *
 * shape   S: one value (n0 = n1 = 1), V: an array [n0] (n1 = 1), A: an array [n0][n1]
 * type    the C type of one element: tt_real (double, or float in the flight build), double,
 *         int, long, uint64_t, a pointer, or a struct of the core (then its own table applies)
 * unit    SI unit of the member ("-": dimensionless; "": none, e.g. a pointer or a struct)
 * default (v) or (v0, v1, ...): one value for every element, or one per element; (TT_REQUIRED):
 *         none, the scenario must give it
 * lo, hi  the allowed range of every element, TT_INF for no bound
 * ends    TT_CLOSED [lo, hi], TT_OPEN (lo, hi), TT_LO_OPEN (lo, hi], TT_HI_OPEN [lo, hi)
 * key     where a scenario sets it: "control.stsmc.k1"; a key with a unit of its own
 *         ("vehicle.airframe.rotors[].tilt_min_deg") is converted by the binding; "" when the
 *         binding derives the member (a count, a schedule)
 *
 * The flight build expands a table into its struct only: the metadata costs nothing there.
 */
#ifndef TILTRI_TT_PARAMS_H
#define TILTRI_TT_PARAMS_H

#include "tiltri/tt_config.h"

#define TT_INF 1e308 /* "no bound" in a table's range (the tables hold doubles) */
/* the default of a parameter a scenario must give (it has none) */
#define TT_REQUIRED NAN

/* which ends of [lo, hi] are open */
enum { TT_CLOSED = 0, TT_LO_OPEN = 1, TT_HI_OPEN = 2, TT_OPEN = 3 };

/* the shape of a member */
enum { TT_SHAPE_S = 0, TT_SHAPE_V = 1, TT_SHAPE_A = 2 };

#define TT_DECL_S(type, name, n0, n1) type name;
#define TT_DECL_V(type, name, n0, n1) type name[n0];
#define TT_DECL_A(type, name, n0, n1) type name[n0][n1];
#define TT_DECL_P(shape, type, name, n0, n1, unit, def, lo, hi, ends, key, doc) TT_DECL_##shape(type, name, n0, n1)
#define TT_DECL_M(shape, type, name, n0, n1, unit, doc) TT_DECL_##shape(type, name, n0, n1)

/* typedef struct { the members of its table } name */
#define TT_STRUCT(name) typedef struct { TT_TABLE_##name(TT_DECL_P, TT_DECL_M) } name

/* a pair of reals, the element of an array of pairs (a table's type is one token) */
typedef tt_real tt_real2[2];

/* the elements of a parenthesised list: TT_LIST((1, 2, 3)) is 1, 2, 3 */
#define TT_LIST(...) __VA_ARGS__

#endif /* TILTRI_TT_PARAMS_H */

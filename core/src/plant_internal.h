/* plant_internal.h - the attitude dynamics (1)-(5) as pieces, shared by the plants of the core
 * (plant.c, vehicle.c) so that the rotor-level vehicle integrates its attitude block with the
 * very operations of the paper's plant. Not part of the public API. */
#ifndef TILTRI_PLANT_INTERNAL_H
#define TILTRI_PLANT_INTERNAL_H

#include "tiltri/tt_plant.h"

/* sin and cos of roll and pitch: the only transcendental functions of the attitude state. */
typedef struct {
    double sphi, cphi, sth, cth;
} att_trig;

/* sin, cos of a + d from s = sin a, c = cos a: the addition formulas with Taylor polynomials of
 * sin d and cos d for |d| <= 2^-7 (error under half an ulp), libm at a_plus_d otherwise */
void tt_shift_trig(double s, double c, double a_plus_d, double d, double *s_out, double *c_out);

/* trig of the attitude block x[0..1] by libm */
void tt_att_trig(const double x[TT_PLANT_NX], att_trig *tr);
/* trig of an RK4 stage state xs from the trig t0 of the step's start state x (addition formulas) */
void tt_att_trig_stage(const double x[TT_PLANT_NX], const att_trig *t0, const double xs[TT_PLANT_NX], att_trig *tr);
/* d/dt of the attitude block [Z, Omega, zeta] under the body torque tau [N m], (1)-(5), (67)-(68) */
void tt_att_deriv(const tt_plant_params *p, const double Jinv[3], const tt_plant_exo *e, const double x[TT_PLANT_NX],
                  const att_trig *tr, const double tau[3], double dx[TT_PLANT_NX]);

#endif /* TILTRI_PLANT_INTERNAL_H */

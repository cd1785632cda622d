/* Compliant ground contact of one point (ground.c). */
#ifndef GROUND_H
#define GROUND_H

#include "plant.h"

typedef struct {
    double depth, fn, ft, du, stick_margin;
    double stored, diss_normal, absorbed_tangential;
    int sticking;
} GroundContact;

/* mu F_n/sqrt(d) - |f_stick|/sqrt(d): >= 0 sticking (the stick/slip event indicator) */
double ground_stick_margin(const PlantParams *p, double y, double xdot, double ydot, double u);
void ground_contact(const PlantParams *p, double y, double xdot, double ydot, double u, GroundContact *c);

#endif

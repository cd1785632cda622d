/*
 * Plant FMU: ModelState is plain data (copied byte for byte into FMU states). The continuous states
 * themselves live in the variable array (q.*, qd.*, ...); ModelState holds what is derived at
 * initialization and the discrete state of the model.
 */
#ifndef MODEL_H
#define MODEL_H

#include "plant.h"

typedef struct ModelState {
    PlantParams params;  /* final parameters, read at exit of initialization */
    int initialized;
    double energy_initial; /* kinetic + potential + stored at the start */
    int fall_reported;     /* the fall was logged and reported */
} ModelState;

#endif

/* Variable-damping knee controller: internal state (plain data, part of every FMU state). */
#ifndef DAMPING_KNEE_MODEL_H
#define DAMPING_KNEE_MODEL_H

#include "knee_signals.h"

#define MODEL_WITHOUT_WORKSPACE /* the glue supplies the lifecycle hooks */

typedef struct ModelState {
    int fsm_state;             /* 1..5 */
    FilteredRate angle;        /* filtered knee angle and its filtered rate */
    DurationTimer below_t12;   /* knee angle below t12_angle */
    DurationTimer below_t23;   /* knee angle below t23_angle */
    DurationTimer unloaded;    /* tube force below t34_force (early or mid stance: the stance exit) */
} ModelState;

#endif

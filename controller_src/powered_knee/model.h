/* Powered knee FSM-impedance controller: internal state (plain data, part of every FMU state). */
#ifndef POWERED_KNEE_MODEL_H
#define POWERED_KNEE_MODEL_H

#include "knee_signals.h"

#define MODEL_WITHOUT_WORKSPACE /* the glue supplies the lifecycle hooks */

typedef struct ModelState {
    int fsm_state;       /* 1..5 */
    FilteredRate angle;  /* filtered knee angle and its rate */
    FilteredRate moment; /* filtered normalized tube moment and its rate */
} ModelState;

#endif

/* The hybrid biped: its internal state (plain data, part of every FMU state). The phase origin is not here: it is
 * the continuous state phase_origin (model.yaml), so that fmi2SetContinuousStates sets all the flow depends on. */
#ifndef BIPED_MODEL_H
#define BIPED_MODEL_H

#include "control.h"

#define MODEL_WITH_ME_CVODE /* fmu_common/me_cvode.c supplies the lifecycle hooks */

typedef struct ModelState {
    BipedConfig config;       /* parameters in use (the subject's values where none was set) */
    int domain;               /* BIPED_HU or BIPED_PR */
    int step_count;
    int fallen, fall_cause;
    double blend[BIPED_N_BLEND]; /* the output offsets at the step's start (faded over human.blend_phase) */
    double stance_foot_x;
    double last_impact_time;
    double step_time, step_length, step_speed;
    BipedEval eval;           /* the last evaluation */
} ModelState;

#endif

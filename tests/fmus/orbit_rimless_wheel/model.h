/* Rimless wheel on a slope, for the generic CVODE Co-Simulation driver (fmu_common/me_cvode.c). */
#ifndef ORBIT_RIMLESS_WHEEL_MODEL_H
#define ORBIT_RIMLESS_WHEEL_MODEL_H

/* no MODEL_WITHOUT_WORKSPACE: the driver owns inst->workspace */

#define MODEL_WITH_ME_CVODE /* fmu_common/me_cvode.c supplies the lifecycle hooks */

/* Everything lives in the variable table (states, step_count, last_impact, omega_after_impact). */
typedef struct ModelState {
    int unused;
} ModelState;

#endif

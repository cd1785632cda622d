/*
 * Plant FMU: ModelState is plain data (copied byte for byte into FMU states). The continuous states
 * themselves live in the variable array (q.*, qd.*, ..., the human controller's human.*, its per-stride values
 * among them); ModelState holds what is derived at initialization and the discrete state of the model.
 */
#ifndef MODEL_H
#define MODEL_H

#include "plant.h"

/* Co-Simulation: the inputs that enter the right-hand side (knee_damping_cmd, knee_current_cmd,
   trunk_force_x/y_ext, torque_ext.*, qdd_ref.*) */
#define CS_N_INPUTS (4 + 2 * NJ)

typedef struct ModelState {
    PlantParams params;  /* final parameters, read at exit of initialization */
    int initialized;
    double energy_initial; /* kinetic + potential + stored at the start */
    int fall_reported;     /* the fall was logged and reported */
    double cs_last_step;   /* Co-Simulation: CVODE's last internal step, the next doStep's first */
    int cs_jac_n;          /* Co-Simulation: size of the Jacobian kept from the last doStep (0: none) */
    unsigned long long cs_jac_signature; /* which states it is for (bit k: state k) */
    int cs_jac_age;        /* communication steps since it was computed */
    double cs_jac[NX * NX]; /* its entries, column-major: reused for the first Newton setup of a doStep */
    int cs_restart;        /* Co-Simulation: the next doStep restarts CVODE (cs_cvode.c says when) */
    double cs_inputs[CS_N_INPUTS]; /* Co-Simulation: those inputs at the last doStep */
    HumanWalkState human;   /* the human controller's discrete state (human.enabled; its states: x + X_H) */
    double human_next_event; /* its next time event (s; huge: none) */
} ModelState;

#endif

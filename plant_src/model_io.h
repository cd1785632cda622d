/* Shared between model.c and cs_cvode.c: access to the plant's variables in the FMU instance. */
#ifndef MODEL_IO_H
#define MODEL_IO_H

#include "fmu_glue.h"

void plant_read_inputs(const FmuInstance *inst, PlantInputs *u);
void plant_read_states(const FmuInstance *inst, double x[NX]);
void plant_write_states(FmuInstance *inst, const double x[NX]);
int plant_evaluate_at(FmuInstance *inst, double t, const double x[NX], double dx[NX], PlantOutputs *o);
fmi2Status plant_check_fall(FmuInstance *inst, const PlantOutputs *o, int *terminate);
fmi2Status plant_update_outputs(FmuInstance *inst);
void plant_cs_free(FmuInstance *inst);
/* Co-Simulation: what the integrator kept from the last doStep (history, outputs) no longer describes the
   instance (reset, initialization, a restored FMU state). */
void plant_cs_forget(FmuInstance *inst);
/* The human controller's transitions at the instance's time and state x, repeated until none applies, with
   their resets of the controller's per-stride states in x (x + X_H, in place: the caller writes them back);
   updates inst->s.m.human_next_event. Returns the number of transitions, or -1 on error. */
int plant_human_update(FmuInstance *inst, double x[NX]);
/* The same from the outputs o of the right-hand side at x (its kinematics and foot forces). */
int plant_human_update_from(FmuInstance *inst, const PlantOutputs *o, double x[NX]);
/* Evaluates the outputs at the instance's time and states into the variable array (no longer stale);
   o receives those of the right-hand side. Returns 0, or -1 (not finite: the outputs stay stale). */
int plant_outputs_now(FmuInstance *inst, PlantOutputs *o);
/* The human controller's discrete state, or NULL when human.enabled is false. */
const HumanWalkState *plant_human(const FmuInstance *inst);

#endif

/* u = K*(r - y) from the input at the start of each step (held over the step by the master). */
#include "fmu_glue.h"

fmi2Status model_exit_initialization(FmuInstance *inst) { (void)inst; return fmi2OK; }
fmi2Status model_evaluate(FmuInstance *inst) { (void)inst; return fmi2OK; }

fmi2Status model_do_step(FmuInstance *inst, fmi2Real t, fmi2Real h) {
    fmi2Real *r = inst->s.r;
    r[VR_u] = r[VR_K] * (r[VR_r] - r[VR_y]);
    inst->s.i[VR_steps] += 1;
    inst->s.time = t + h;
    return fmi2OK;
}

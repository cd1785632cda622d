/* Copies inputs to outputs at each step; only its ports matter to the tests. */
#include "fmu_glue.h"

fmi2Status model_exit_initialization(FmuInstance *inst) { (void)inst; return fmi2OK; }
fmi2Status model_evaluate(FmuInstance *inst) { (void)inst; return fmi2OK; }

fmi2Status model_do_step(FmuInstance *inst, fmi2Real t, fmi2Real h) {
    inst->s.b[VR_out_bool] = inst->s.b[VR_in_bool];
    inst->s.i[VR_out_int] = inst->s.i[VR_in_int];
    inst->s.r[VR_out_torque] = inst->s.r[VR_gain] * inst->s.r[VR_in_energy];
    inst->s.i[VR_steps] += 1;
    inst->s.time = t + h;
    return fmi2OK;
}

/* u = -K*y; doStep fails from fail_time on, with the status given by fail_status. */
#include "fmu_glue.h"

fmi2Status model_exit_initialization(FmuInstance *inst) { (void)inst; return fmi2OK; }
fmi2Status model_evaluate(FmuInstance *inst) { (void)inst; return fmi2OK; }

fmi2Status model_do_step(FmuInstance *inst, fmi2Real t, fmi2Real h) {
    fmi2Real *r = inst->s.r;
    if (t >= r[VR_fail_time] - 1e-12) {
        if (inst->s.i[VR_fail_status] == 2) {
            fmu_log(inst, fmi2Discard, NULL, "deliberate discard at t = %g", t);
            return fmi2Discard;
        }
        return fmu_error(inst, "deliberate failure at t = %g", t);
    }
    r[VR_u] = -r[VR_K] * r[VR_y];
    inst->s.time = t + h;
    return fmi2OK;
}

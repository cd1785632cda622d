/* z = u - level: a crossing caused by an input change at a communication point must reach event mode. */
#include "fmu_glue.h"


fmi2Status model_exit_initialization(FmuInstance *inst) {
    inst->s.m.was_armed = inst->s.b[VR_armed] ? 1 : 0;
    inst->s.b[VR_above] = inst->s.r[VR_u] > inst->s.r[VR_level];
    return model_evaluate(inst);
}


fmi2Status model_evaluate(FmuInstance *inst) {
    inst->s.r[VR_der_x_] = 1.0;
    return fmi2OK;
}

fmi2Status model_event_indicators(FmuInstance *inst, fmi2Real z[]) {
    z[0] = inst->s.r[VR_u] - inst->s.r[VR_level];
    return fmi2OK;
}

fmi2Status model_event_update(FmuInstance *inst, fmi2EventInfo *info) {
    const fmi2Boolean above = inst->s.r[VR_u] > inst->s.r[VR_level];
    const int armed = inst->s.b[VR_armed] ? 1 : 0;
    (void)info; /* nothing to report: it arrives zeroed */
    if (inst->s.m.step_event_pending) {
        inst->s.m.step_event_pending = 0;
        inst->s.m.step_event_done = 1;
        inst->s.r[VR_step_event_time] = inst->s.time;
    }
    if (armed != inst->s.m.was_armed) {
        inst->s.m.was_armed = armed;
        inst->s.r[VR_armed_at] = inst->s.time;
    }
    if (above != inst->s.b[VR_above]) {
        inst->s.b[VR_above] = above;
        if (armed) {
            inst->s.i[VR_crossings] += 1;
            inst->s.r[VR_last_crossing] = inst->s.time;
        }
    }
    return model_evaluate(inst);
}

fmi2Status model_completed_step(FmuInstance *inst, fmi2Boolean *enter_event_mode, fmi2Boolean *terminate) {
    *enter_event_mode = fmi2False;
    if (!inst->s.m.step_event_done && inst->s.time >= inst->s.r[VR_step_event_after]) {
        inst->s.m.step_event_pending = 1;
        *enter_event_mode = fmi2True;
    }
    *terminate = fmi2False;
    return fmi2OK;
}

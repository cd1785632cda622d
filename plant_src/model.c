/*
 * FMI hooks of the plant (fmu_glue.h): parameters from the variable table into PlantParams, the
 * right-hand side and outputs into the variable array, event indicators and falls (Model Exchange). The event
 * update resets the human controller's per-stride states (K_thrust, x~_cyc, the accelerate force, its floor
 * points) where its transitions set them, with valuesOfContinuousStatesChanged.
 * Co-Simulation's doStep is in cs_cvode.c.
 */
#include <math.h>
#include <string.h>

#include "fmu_glue.h"
#include "human_walk.h"
#include "model_io.h"

/* the state layout of plant.h must be the table order of model.yaml */
typedef char check_state_count[(FMU_N_STATES == NX) ? 1 : -1];
typedef char check_indicator_count[(FMU_N_EVENT_INDICATORS == NZ) ? 1 : -1];

static const char *const POINT_NAME[NC] = {"heel", "ball", "ankle", "knee", "hip", "top of the trunk"};

/* Reads the parameters, inputs and outputs model.yaml maps to members (its "field" key: fmu_variables.h). */
#define READ_REAL(field, vr) p->field = r[vr];
#define READ_INTEGER(field, vr) p->field = iv[vr];
#define READ_BOOLEAN(field, vr) p->field = bv[vr] ? 1 : 0;
#define INPUT_REAL(field, vr) u->field = r[vr];
#define INPUT_BOOLEAN(field, vr) u->field = inst->s.b[vr] ? 1 : 0;
#define NO_INPUT(field, vr)
#define WRITE_REAL(field, vr) r[vr] = o->field;
#define WRITE_INTEGER(field, vr) inst->s.i[vr] = o->field;
#define NO_OUTPUT(field, vr)

static void read_params(const FmuInstance *inst, PlantParams *p) {
    const fmi2Real *r = inst->s.r;
    const fmi2Integer *iv = inst->s.i;
    const fmi2Boolean *bv = inst->s.b;
    memset(p, 0, sizeof *p);
    FMU_PARAMETER_FIELDS(READ_REAL, READ_INTEGER, READ_BOOLEAN)
    if (!p->socket_enabled) p->mode[J_SOCKET_Y] = p->mode[J_SOCKET_ROT] = MODE_LOCKED;
    p->total_mass = p->mass[B_TRUNK] + p->mass[B_THIGH] + p->mass[B_CALF] + p->mass[B_FOOT];
    p->human.body_mass = p->total_mass;
    p->human.trunk_mass = p->mass[B_TRUNK];
    p->human.gravity = p->gravity;
    p->human.trunk_inverse = p->mode[J_TRUNK_ROT] == MODE_INVERSE;
}

void plant_read_inputs(const FmuInstance *inst, PlantInputs *u) {
    const fmi2Real *r = inst->s.r;
    FMU_INPUT_FIELDS(INPUT_REAL, NO_INPUT, INPUT_BOOLEAN)
    u->human = inst->s.m.params.human_enabled ? &inst->s.m.human : NULL;
}

void plant_read_states(const FmuInstance *inst, double x[NX]) {
    int k;
    for (k = 0; k < NX; k++) x[k] = inst->s.r[fmu_state_vr[k]];
}

void plant_write_states(FmuInstance *inst, const double x[NX]) {
    int k;
    for (k = 0; k < NX; k++) inst->s.r[fmu_state_vr[k]] = x[k];
}

static void write_outputs(FmuInstance *inst, const double dx[NX], const PlantOutputs *o) {
    fmi2Real *r = inst->s.r;
    const ModelState *m = &inst->s.m;
    double absorbed = 0.0, sources = 0.0;
    int k;
    for (k = 0; k < NX; k++) r[fmu_derivative_vr[k]] = dx[k];
    FMU_OUTPUT_FIELDS(WRITE_REAL, WRITE_INTEGER, NO_OUTPUT)
    r[VR_knee_angle] = -o->q[J_KNEE];
    r[VR_knee_velocity] = -o->qd[J_KNEE];
    r[VR_ankle_angle] = -o->q[J_ANKLE];
    r[VR_hip_angle] = o->q[J_TRUNK_ROT] + o->q[J_HIP];
    r[VR_tube_force] = -o->tau[J_TUBE_Y];
    r[VR_tube_moment] = -o->tau[J_TUBE_ROT];
    /* the human controller's per-stride values are states (model.yaml human.*): these outputs show them in the
       paper's terms (the stand-in: 0) */
    r[VR_slip_foot_x] = m->params.human_enabled ? o->q[J_TRUNK_X] + r[VR_human_intact_foot_offset] : 0.0;
    r[VR_stride_length] = m->human.stride_length;
    r[VR_stride_time] = m->human.stride_time;
    r[VR_v_cyc] = m->human.cycle_speed;
    r[VR_k_thrust] = r[VR_human_thrust_gain];
    r[VR_cycle_time_estimate] = m->params.human_enabled ? r[VR_human_stride_estimate] / m->human.cycle_time_speed : 0.0;
    r[VR_speed_target] = m->human.speed_target;
    r[VR_energy_device_elastic] = o->stored - o->ground_elastic;
    r[VR_energy_initial] = m->energy_initial;
    absorbed = r[VR_energy_ground_normal] + r[VR_energy_ground_tangential] + r[VR_energy_knee_dissipated] +
               r[VR_energy_ankle_dissipated] + r[VR_energy_socket_dissipated];
    sources = r[VR_energy_motor_work] + r[VR_energy_human_work] + r[VR_energy_external_work] +
              r[VR_energy_prescribed_work];
    r[VR_energy_residual] = o->kinetic + o->potential + o->stored - m->energy_initial + absorbed - sources;
}

int plant_evaluate_at(FmuInstance *inst, double t, const double x[NX], double dx[NX], PlantOutputs *o) {
    PlantInputs u;
    plant_read_inputs(inst, &u);
    return plant_rhs(&inst->s.m.params, &u, t, x, dx, o);
}

fmi2Status model_instantiate(FmuInstance *inst) {
    inst->workspace = NULL;
    return fmi2OK;
}

void model_free(FmuInstance *inst) {
    plant_cs_free(inst);
}

fmi2Status model_reset(FmuInstance *inst) {
    memset(&inst->s.m, 0, sizeof inst->s.m);
    plant_cs_forget(inst);
    return fmi2OK;
}

static fmi2Status check_params(const FmuInstance *inst, const PlantParams *p) {
    int j;
    for (j = 0; j < NJ; j++)
        if (p->mode[j] < 0 || p->mode[j] > 2) return fmu_error(inst, "joint mode %d of joint %d is not 0, 1 or 2", p->mode[j], j);
    if (p->human_enabled && (p->mode[J_TRUNK_X] != MODE_FORWARD || p->mode[J_TRUNK_Y] != MODE_FORWARD ||
                             p->mode[J_HIP] != MODE_FORWARD))
        return fmu_error(inst, "human.enabled = true needs forward trunk_x, trunk_y and hip joints (the human drives "
                               "them with forces); set joint.*.mode = 0 or human.enabled = false");
    if (p->mode[J_KNEE] != MODE_FORWARD && p->mode[J_ANKLE] != MODE_FORWARD && p->mode[J_TRUNK_X] != MODE_FORWARD &&
        p->mode[J_TRUNK_Y] != MODE_FORWARD && p->mode[J_HIP] != MODE_FORWARD)
        fmu_log(inst, fmi2OK, "logAll", "no forward joint among trunk_x, trunk_y, hip, knee, ankle");
    return fmi2OK;
}

fmi2Status model_exit_initialization(FmuInstance *inst) {
    ModelState *m = &inst->s.m;
    PlantInputs u;
    double q0[NJ], qd0[NJ], x[NX], dx[NX];
    PlantOutputs o;
    char msg[256];
    fmi2Status status;
    int j;
    read_params(inst, &m->params);
    status = check_params(inst, &m->params);
    if (status != fmi2OK) return status;
    for (j = 0; j < NJ; j++) {
        q0[j] = m->params.init_q[j];
        qd0[j] = m->params.init_qd[j];
    }
    plant_read_inputs(inst, &u);
    if (m->params.human_enabled) {
        /* the standing solve sees the human standing, with zero references (x[X_H...] = 0) */
        ResidualFoot nowhere = {0.0, 0.0, 0.0};
        double xh[NXH];
        human_walk_start(&m->params.human, &m->human, inst->s.time, 0, u.speed_cmd, q0, &nowhere, xh);
    }
    m->human_next_event = HUGE_VAL;
    if (plant_initial_state(&m->params, &u, inst->s.i[VR_init_mode], inst->s.r[VR_init_speed], q0, qd0, x, msg,
                            (int)sizeof msg) != 0)
        return fmu_error(inst, "%s", msg);
    if (m->params.human_enabled) {
        int walking = inst->s.i[VR_init_mode] == 2;
        ResidualFoot foot;
        if (plant_rhs(&m->params, &u, inst->s.time, x, dx, &o) != 0)
            return fmu_error(inst, "the right-hand side is not finite at the initial state");
        foot.lowest_y = fmin(o.pt[C_HEEL][1], o.pt[C_BALL][1]);
        foot.heel_x = o.pt[C_HEEL][0];
        foot.heel_force = o.fn[C_HEEL];
        human_walk_start(&m->params.human, &m->human, inst->s.time, walking,
                         walking ? inst->s.r[VR_init_speed] : u.speed_cmd, x + X_Q, &foot, x + X_H);
    }
    plant_write_states(inst, x);
    if (plant_rhs(&m->params, &u, inst->s.time, x, dx, &o) != 0)
        return fmu_error(inst, "the right-hand side is not finite at the initial state");
    m->energy_initial = o.kinetic + o.potential + o.stored;
    m->initialized = 1;
    m->fall_reported = 0;
    m->cs_last_step = 0.0;
    m->cs_jac_n = 0;
    m->cs_restart = 1;
    plant_cs_forget(inst);
    inst->s.b[VR_fallen] = fmi2False;
    inst->s.i[VR_fall_cause] = FallCause_none;
    write_outputs(inst, dx, &o);
    return plant_check_fall(inst, &o, NULL);
}

const HumanWalkState *plant_human(const FmuInstance *inst) {
    return inst->s.m.params.human_enabled ? &inst->s.m.human : NULL;
}

static void log_human(void *context, const char *message) {
    fmu_log((const FmuInstance *)context, fmi2OK, "logEvents", "%s", message);
}

int plant_human_update(FmuInstance *inst, double x[NX]) {
    double dx[NX];
    PlantOutputs o;
    inst->s.m.human_next_event = HUGE_VAL;
    if (!inst->s.m.params.human_enabled) return 0;
    if (plant_evaluate_at(inst, inst->s.time, x, dx, &o) != 0) return -1;
    return plant_human_update_from(inst, &o, x);
}

int plant_human_update_from(FmuInstance *inst, const PlantOutputs *o, double x[NX]) {
    ModelState *m = &inst->s.m;
    double next = HUGE_VAL;
    ResidualFoot foot;
    int transitions = 0;
    m->human_next_event = HUGE_VAL;
    if (!m->params.human_enabled) return 0;
    foot.lowest_y = fmin(o->pt[C_HEEL][1], o->pt[C_BALL][1]);
    foot.heel_x = o->pt[C_HEEL][0];
    foot.heel_force = o->fn[C_HEEL];
    /* transitions reset only the human controller's own states (x + X_H), not the chain's: the same kinematics
       serve every round */
    while (transitions < 8 && human_walk_event(&m->params.human, &m->human, inst->s.time, inst->s.b[VR_walk] != fmi2False,
                                               inst->s.r[VR_speed_cmd], o->q, o->qd, &foot, x + X_H, &next, log_human,
                                               inst))
        transitions++;
    m->human_next_event = next;
    return transitions;
}

/* Sets `fallen` (and `fall_cause`, the first cause) when a fall point is on or below the ground, the hip has
   sunk below fall.hip_height or the human controller's gait has stalled; asks to terminate if stop_on_fall. */
static void set_fall_cause(FmuInstance *inst, int cause) {
    inst->s.b[VR_fallen] = fmi2True;
    if (inst->s.i[VR_fall_cause] == FallCause_none) inst->s.i[VR_fall_cause] = cause;
}

fmi2Status plant_check_fall(FmuInstance *inst, const PlantOutputs *o, int *terminate) {
    int c;
    if (terminate) *terminate = 0;
    if (inst->s.m.params.human_enabled && inst->s.m.human.stalled) {
        set_fall_cause(inst, FallCause_stalled);
        if (!inst->s.m.fall_reported) {
            fmu_log(inst, fmi2OK, "logEvents", "fall at t = %.6g s: walking stalled, no residual heel strike for %g s "
                    "(human.stall_time)", inst->s.time, inst->s.m.params.human.stall_time);
            inst->s.m.fall_reported = 1;
        }
    }
    if (o->hip[1] <= inst->s.m.params.collapse_hip_height) {
        set_fall_cause(inst, FallCause_hip_low);
        if (!inst->s.m.fall_reported) {
            fmu_log(inst, fmi2OK, "logEvents", "fall at t = %.6g s: the hip sank to %.3g m (fall.hip_height)",
                    inst->s.time, o->hip[1]);
            inst->s.m.fall_reported = 1;
        }
    }
    for (c = NC_FOOT; c < NC; c++) {
        if (o->pt[c][1] <= 0.0) {
            set_fall_cause(inst, FallCause_point_on_ground);
            if (!inst->s.m.fall_reported) {
                fmu_log(inst, fmi2OK, "logEvents", "fall at t = %.6g s: the %s touched the ground", inst->s.time,
                        POINT_NAME[c]);
                inst->s.m.fall_reported = 1;
            }
        }
    }
    if (terminate && inst->s.b[VR_fallen] && inst->s.b[VR_stop_on_fall]) *terminate = 1;
    return fmi2OK;
}

fmi2Status model_evaluate(FmuInstance *inst) {
    double x[NX], dx[NX];
    PlantOutputs o;
    if (!inst->s.m.initialized) return fmi2OK; /* initialization mode: outputs are not computed yet */
    plant_read_states(inst, x);
    if (plant_evaluate_at(inst, inst->s.time, x, dx, &o) != 0)
        return fmu_error(inst, "the right-hand side is not finite at t = %g (check the inputs and the state)",
                         inst->s.time);
    write_outputs(inst, dx, &o);
    return fmi2OK;
}

fmi2Status plant_update_outputs(FmuInstance *inst) { return model_evaluate(inst); }

int plant_outputs_now(FmuInstance *inst, PlantOutputs *o) {
    double x[NX], dx[NX];
    plant_read_states(inst, x);
    if (plant_evaluate_at(inst, inst->s.time, x, dx, o) != 0) return -1;
    write_outputs(inst, dx, o);
    inst->s.outputs_stale = 0;
    return 0;
}

/* Co-Simulation's integrator history is not part of an FMU state: a restored state, and the instance a
   state was taken from, restart it, so that every continuation from the state starts the same way. */
fmi2Status model_state_restored(FmuInstance *inst) {
    inst->s.m.cs_restart = 1;
    plant_cs_forget(inst);
    return fmi2OK;
}

void model_state_saving(FmuInstance *inst) { inst->s.m.cs_restart = 1; }

#if FMU_HAS_MODEL_EXCHANGE
fmi2Status model_event_indicators(FmuInstance *inst, fmi2Real z[]) {
    double x[NX], zz[NZ];
    int k;
    if (!inst->s.m.initialized) {
        for (k = 0; k < NZ; k++) z[k] = 1.0;
        return fmi2OK;
    }
    plant_read_states(inst, x);
    plant_event_indicators_of_state(&inst->s.m.params, plant_human(inst), x, zz);
    for (k = 0; k < NZ; k++) z[k] = zz[k];
    return fmi2OK;
}

fmi2Status model_event_update(FmuInstance *inst, fmi2EventInfo *info) {
    double x[NX], before[NX], dx[NX];
    PlantOutputs o;
    int terminate = 0;
    plant_read_states(inst, x);
    if (plant_evaluate_at(inst, inst->s.time, x, dx, &o) != 0)
        return fmu_error(inst, "the right-hand side is not finite at t = %g", inst->s.time);
    plant_check_fall(inst, &o, &terminate);
    memcpy(before, x, sizeof before);
    if (plant_human_update_from(inst, &o, x) < 0)
        return fmu_error(inst, "the right-hand side is not finite at t = %g", inst->s.time);
    if (memcmp(before, x, sizeof before) != 0) { /* the human controller reset its per-stride states */
        plant_write_states(inst, x);
        info->valuesOfContinuousStatesChanged = fmi2True;
    }
    if (!terminate && inst->s.m.human.stalled) plant_check_fall(inst, &o, &terminate); /* stalled just now */
    /* newDiscreteStatesNeeded stays false: plant_human_update iterates to the end itself */
    info->terminateSimulation = terminate ? fmi2True : fmi2False;
    info->nextEventTimeDefined = inst->s.m.human_next_event < HUGE_VAL ? fmi2True : fmi2False;
    info->nextEventTime = inst->s.m.human_next_event;
    return fmi2OK;
}

#endif

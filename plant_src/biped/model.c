/* FMI hooks of the hybrid biped (Sinnet, Zhao & Ames 2011; docs/biped.md).
 *
 * Model Exchange: the states are the shape coordinates, their rates and the phase origin phase_origin (the hip's
 * x relative to the stance foot at the step's start: derivative 0, set at initialization and reset at each impact,
 * a state so that a perturbation of the continuous states also moves the origin of the phase); two event
 * indicators:
 *   0  the guard: the swing foot's height h(q) plus GUARD_SLOPE times how far the foot still is behind the point
 *      guard.arm_distance ahead of the stance foot (nothing once it is past): h = 0 with dh/dt < 0 (eq. 3) where
 *      a step can end; a foot brushing the ground behind that point, or the old stance foot just after an
 *      impact, is no step (one indicator and one event per step, not a separate arming event);
 *   1  the hip height above fall.hip_height: a fall.
 * The event update applies the reset map (impact and relabelling, eq. 6-7, and the new phase origin) with
 * valuesOfContinuousStatesChanged, switches the domain (HU <-> PR with the prosthesis), and reports falls;
 * fall.step_timeout after the last impact is a time event.
 * Co-Simulation: fmu_common/me_cvode.c integrates the same hooks with CVODE. */
#include <math.h>
#include <string.h>

#include "fmu_glue.h"
#include "me_cvode.h"

#define R(name) (inst->s.r[VR_##name])
#define I(name) (inst->s.i[VR_##name])
#define B(name) (inst->s.b[VR_##name])

static const int STATE_VR[8] = {VR_q0, VR_q_stk, VR_q_hip, VR_q_swk, VR_qd0, VR_qd_stk, VR_qd_hip, VR_qd_swk};
static const int PHYSICAL_VR[BIPED_N_PHYSICAL] = {VR_hip_mass, VR_thigh_mass, VR_calf_mass, VR_thigh_length,
                                                  VR_calf_length, VR_thigh_com, VR_calf_com, VR_gravity};
/* the Table I coefficients are consecutive in model.yaml */
typedef char coefficients_are_consecutive[(VR_human_theta_swk_a4 - VR_human_p_hip_a1 == BIPED_N_COEFFS - 1) ? 1 : -1];
#define GROUND_TOLERANCE 1e-3 /* m: Fig. 5(a)'s three-decimal states put the swing foot up to 2 mm off the ground */
#define CONTACT_TOLERANCE 1e-9

static void load_state(const FmuInstance *inst, double q[4], double qd[4]) {
    int k;
    for (k = 0; k < 4; k++) {
        q[k] = inst->s.r[STATE_VR[k]];
        qd[k] = inst->s.r[STATE_VR[4 + k]];
    }
}

static void write_outputs(FmuInstance *inst) {
    const ModelState *m = &inst->s.m;
    const BipedEval *e = &m->eval;
    int joint = biped_prosthesis_joint(m->domain);
    double x0 = m->stance_foot_x;
    R(phase) = e->phase;
    R(phase_rate) = e->phase_rate;
    R(prosthesis_knee_angle) = inst->s.r[STATE_VR[joint]];
    R(prosthesis_knee_velocity) = inst->s.r[STATE_VR[4 + joint]];
    R(prosthesis_knee_torque) = e->prosthesis_torque;
    R(ankle_torque) = e->torque[0];
    R(stance_knee_torque) = e->torque[1];
    R(hip_torque) = e->torque[2];
    R(swing_knee_torque) = e->torque[3];
    R(stance_knee_x) = x0 + e->points[0];
    R(stance_knee_y) = e->points[1];
    R(hip_x) = x0 + e->points[2];
    R(hip_y) = e->points[3];
    R(swing_knee_x) = x0 + e->points[4];
    R(swing_knee_y) = e->points[5];
    R(swing_foot_x) = x0 + e->points[6];
    R(swing_foot_y) = e->points[7];
    R(hip_velocity_x) = e->velocities[0];
    R(stance_foot_x) = x0;
    R(energy_kinetic) = e->kinetic;
    R(energy_potential) = e->potential;
    R(energy_total) = e->kinetic + e->potential;
    R(step_time) = m->step_time;
    R(step_length) = m->step_length;
    R(step_speed) = m->step_speed;
    I(domain) = m->domain;
    I(step_count) = m->step_count;
    I(fall_cause) = m->fall_cause;
    B(fallen) = m->fallen ? fmi2True : fmi2False;
}

fmi2Status model_evaluate(FmuInstance *inst) {
    ModelState *m = &inst->s.m;
    double q[4], qd[4];
    const char *message = "";
    int k;
    if (inst->s.mode == FMU_MODE_INSTANTIATED || inst->s.mode == FMU_MODE_INITIALIZATION) {
        /* before exit of initialization the parameters are not final: outputs follow the start values */
        return fmi2OK;
    }
    load_state(inst, q, qd);
    if (biped_evaluate(&m->config, m->domain, R(phase_origin), m->blend, q, qd, R(knee_torque_cmd), &m->eval,
                       &message) != 0)
        return fmu_error(inst, "t = %.6f s: %s (q0 %g, q_stk %g, q_hip %g, q_swk %g)", inst->s.time, message, q[0],
                         q[1], q[2], q[3]);
    for (k = 0; k < 4; k++) {
        if (!isfinite(m->eval.qdd[k]))
            return fmu_error(inst, "t = %.6f s: the accelerations are not finite", inst->s.time);
        inst->s.r[fmu_derivative_vr[k]] = qd[k];
        inst->s.r[fmu_derivative_vr[4 + k]] = m->eval.qdd[k];
    }
    R(der_phase_origin_) = 0.0;
    write_outputs(inst);
    return fmi2OK;
}

/* A subject-dependent Real takes the subject's value unless fmi2SetReal gave it one. */
static void subject_default(FmuInstance *inst, int vr, double value) {
    if (!fmu_real_was_set(inst, vr)) inst->s.r[vr] = value;
}

fmi2Status model_exit_initialization(FmuInstance *inst) {
    ModelState *m = &inst->s.m;
    BipedConfig *c = &m->config;
    const BipedSubject *subject = &biped_subjects[I(subject) - 1];
    const double *fixed;
    double q[4], qd[4];
    int k;
    memset(m, 0, sizeof *m);
    if (fmu_real_was_set(inst, VR_phase_origin))
        return fmu_error(inst, "fmi2ExitInitializationMode: phase_origin is calculated here (the hip's x relative to "
                         "the stance foot in the initial state) and cannot be set before; after initialization, "
                         "fmi2SetContinuousStates sets it");
    subject_default(inst, VR_hip_mass, subject->hip_mass);
    subject_default(inst, VR_thigh_mass, subject->thigh_mass);
    subject_default(inst, VR_calf_mass, subject->calf_mass);
    subject_default(inst, VR_thigh_length, subject->thigh_length);
    subject_default(inst, VR_calf_length, subject->calf_length);
    for (k = 0; k < BIPED_N_COEFFS; k++) subject_default(inst, VR_human_p_hip_a1 + k, subject->coeffs[k]);
    fixed = B(prosthesis_enabled) ? subject->prosthesis_fixed_point : subject->healthy_fixed_point;
    for (k = 0; k < 8; k++) subject_default(inst, STATE_VR[k], fixed[k]);
    if (!(R(human_p_hip_a6) > 0.0))
        return fmu_error(inst, "fmi2ExitInitializationMode: human.p_hip.a6 = %g: the mean hip speed vbar (the phase "
                         "variable's scale, eq. 9) must be positive", R(human_p_hip_a6));
    if (R(human_theta_swk_a3) == 0.0)
        return fmu_error(inst, "fmi2ExitInitializationMode: human.theta_swk.a3 = 0: the Gaussian's width must not be 0");
    if (!B(prosthesis_enabled) && I(init_domain) != BIPED_HU)
        return fmu_error(inst, "fmi2ExitInitializationMode: init.domain = 2 (PR) needs prosthesis.enabled = true");
    for (k = 0; k < BIPED_N_PHYSICAL; k++) c->physical[k] = inst->s.r[PHYSICAL_VR[k]];
    for (k = 0; k < BIPED_N_COEFFS; k++) c->coeffs[k] = inst->s.r[VR_human_p_hip_a1 + k];
    c->epsilon = R(human_epsilon);
    c->blend_phase = R(human_blend_phase);
    c->human_enabled = B(human_enabled) != fmi2False;
    c->prosthesis_enabled = B(prosthesis_enabled) != fmi2False;
    c->internal_pd = I(prosthesis_control) == 2;
    c->kp[0] = R(pd_kp_hu);
    c->kd[0] = R(pd_kd_hu);
    c->kp[1] = R(pd_kp_pr);
    c->kd[1] = R(pd_kd_pr);
    m->domain = I(init_domain);
    m->stance_foot_x = R(init_stance_foot_x);
    m->last_impact_time = inst->s.time;
    load_state(inst, q, qd);
    biped_kinematics_at(c, q, qd, &m->eval);
    {
        const char *point[4] = {"stance knee", "hip", "swing knee", "swing foot"};
        for (k = 0; k < 4; k++)
            if (m->eval.points[2 * k + 1] < -GROUND_TOLERANCE)
                return fmu_error(inst, "fmi2ExitInitializationMode: the initial state puts the %s %.1f mm below the "
                                 "ground (q0 %g, q_stk %g, q_hip %g, q_swk %g)", point[k],
                                 -1000.0 * m->eval.points[2 * k + 1], q[0], q[1], q[2], q[3]);
    }
    R(phase_origin) = m->eval.points[2];
    biped_blend_offsets_at(c, R(phase_origin), q, qd, m->blend);
    me_cvode_forget(inst);
    return model_evaluate(inst);
}

/* The guard's indicator and its rate from the points and velocities of an evaluation. GUARD_SLOPE: behind the
 * arming point the foot would have to be this many times deeper below the ground than its distance to the
 * point for the indicator to reach 0 (a scuffing swing foot goes a few cm below the ground, not decimetres). */
#define GUARD_SLOPE 10.0
static void guard_of(const FmuInstance *inst, const BipedEval *e, double *value, double *rate) {
    double behind = R(guard_arm_distance) - e->points[6];
    *value = e->points[7] + (behind > 0.0 ? GUARD_SLOPE * behind : 0.0);
    *rate = e->velocities[3] - (behind > 0.0 ? GUARD_SLOPE * e->velocities[2] : 0.0);
}

/* From the states alone (model.yaml: event_indicators_from_states): the kinematics, not a full evaluation. */
fmi2Status model_event_indicators(FmuInstance *inst, fmi2Real z[]) {
    double q[4], qd[4], rate;
    BipedEval e;
    load_state(inst, q, qd);
    biped_kinematics_at(&inst->s.m.config, q, qd, &e);
    guard_of(inst, &e, &z[0], &rate);
    z[1] = e.points[3] - R(fall_hip_height);
    return fmi2OK;
}

static void fall(FmuInstance *inst, int cause, const char *why) {
    ModelState *m = &inst->s.m;
    if (m->fallen) return;
    m->fallen = 1;
    m->fall_cause = cause;
    fmu_log(inst, fmi2OK, "logEvents", "t = %.6f s: fallen (%s)", inst->s.time, why);
}

fmi2Status model_event_update(FmuInstance *inst, fmi2EventInfo *info) {
    ModelState *m = &inst->s.m;
    double q[4], qd[4], guard, guard_rate;
    int k;
    load_state(inst, q, qd);
    biped_kinematics_at(&m->config, q, qd, &m->eval);
    guard_of(inst, &m->eval, &guard, &guard_rate);
    if (!m->fallen && guard <= CONTACT_TOLERANCE && guard_rate < 0.0) {
        double q_plus[4], qd_plus[4], length = m->eval.points[6];
        if (biped_reset(&m->config, q, qd, q_plus, qd_plus) != 0)
            return fmu_error(inst, "t = %.6f s: the impact map is singular", inst->s.time);
        for (k = 0; k < 4; k++) {
            inst->s.r[STATE_VR[k]] = q_plus[k];
            inst->s.r[STATE_VR[4 + k]] = qd_plus[k];
        }
        m->step_count++;
        m->step_time = inst->s.time - m->last_impact_time;
        m->step_length = length;
        m->step_speed = m->step_time > 0.0 ? length / m->step_time : 0.0;
        m->stance_foot_x += length;
        m->last_impact_time = inst->s.time;
        if (m->config.prosthesis_enabled) m->domain = m->domain == BIPED_HU ? BIPED_PR : BIPED_HU;
        biped_kinematics_at(&m->config, q_plus, qd_plus, &m->eval);
        R(phase_origin) = m->eval.points[2];
        biped_blend_offsets_at(&m->config, R(phase_origin), q_plus, qd_plus, m->blend);
        info->valuesOfContinuousStatesChanged = fmi2True;
        fmu_log(inst, fmi2OK, "logEvents", "t = %.6f s: impact %d, step %.4f m in %.4f s, now %s", inst->s.time,
                m->step_count, length, m->step_time, m->domain == BIPED_HU ? "HU" : "PR");
    }
    if (m->eval.points[3] < R(fall_hip_height)) fall(inst, FallCause_hip_low, "the hip below fall.hip_height");
    if (R(fall_step_timeout) > 0.0 && inst->s.time >= m->last_impact_time + R(fall_step_timeout) - 1e-9)
        fall(inst, FallCause_no_impact, "no impact for fall.step_timeout");
    if (m->fallen && B(stop_on_fall)) info->terminateSimulation = fmi2True;
    if (!m->fallen && R(fall_step_timeout) > 0.0) {
        info->nextEventTimeDefined = fmi2True;
        info->nextEventTime = m->last_impact_time + R(fall_step_timeout);
    }
    return model_evaluate(inst);
}

fmi2Status model_do_step(FmuInstance *inst, fmi2Real t, fmi2Real h) {
    MeCvodeOptions options;
    options.rel_tol = inst->tolerance_defined ? inst->tolerance : R(cs_rel_tol);
    options.abs_tol = R(cs_abs_tol);
    options.max_step = 0.0;
    return me_cvode_do_step(inst, t, h, &options);
}

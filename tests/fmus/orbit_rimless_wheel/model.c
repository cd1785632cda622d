/* Rimless wheel (McGeer 1990; Coleman, Chatterjee & Ruina 1997) rolling down a slope of angle gamma.
 *
 * A point mass m at the hub, massless spokes of length l, 2 alpha between neighbouring spokes. theta is the
 * stance spoke's angle from the vertical, positive in the walking (downhill) direction; omega = theta'.
 * Stance is an inverted pendulum about the foot:
 *     theta' = omega,   omega' = (g / l) sin(theta).
 * The next spoke touches the slope when theta = gamma + alpha (event indicator z = gamma + alpha - theta,
 * crossing from > 0 to <= 0). The impact is plastic and conserves the angular momentum about the new
 * contact point: theta -> gamma - alpha (the new stance spoke), omega -> cos(2 alpha) omega.
 *
 * Closed form (the ground truth of tests/test_orbit_rimless_wheel.py). Energy over a stance phase,
 * omega^2 / 2 - (g / l) (1 - cos(theta)) constant, takes omega_n (just after impact n, at theta = gamma - alpha)
 * to omega^2 = omega_n^2 + c just before the next impact, with
 *     c = (2 g / l) (cos(gamma - alpha) - cos(gamma + alpha))  (= (4 g / l) sin(gamma) sin(alpha)),
 * so the step map on the Poincare section "just after an impact" (theta = gamma - alpha always: the map is
 * one-dimensional) is
 *     omega_{n+1}^2 = cos^2(2 alpha) (omega_n^2 + c),
 * affine in omega^2, with the fixed point
 *     omega*^2 = cos^2(2 alpha) c / (1 - cos^2(2 alpha))
 * and the multiplier of omega -> omega_{n+1} = cos(2 alpha) sqrt(omega^2 + c) at omega*, exactly
 *     d omega_{n+1} / d omega_n = cos^2(2 alpha) omega* / omega* = cos^2(2 alpha).
 * Defaults (g 9.81, l 1, alpha 0.4, gamma 0.08): c = 1.2211585, omega* = 1.0732508 rad/s, multiplier
 * 0.48540024, step time at the fixed point 1.1856 s. The wheel walks while every post-impact omega carries the
 * hub over the vertical: omega_n > sqrt((2 g / l) (1 - cos(gamma - alpha))) (0.9980 rad/s by default); a wheel
 * that rolls back is outside this model (its rear spoke would pass through the slope).
 *
 * doStep: the generic CVODE driver (me_cvode.c).
 */
#include <math.h>

#include "fmu_glue.h"
#include "me_cvode.h"

#define R(name) (inst->s.r[VR_##name])

/* The event indicator, computed in one place so that the event update tests the very value the solver saw. */
static double next_spoke_indicator(const FmuInstance *inst) { return R(gamma) + R(alpha) - R(theta); }

fmi2Status model_exit_initialization(FmuInstance *inst) {
    me_cvode_forget(inst);
    /* theta's default is the post-impact angle of the parameters in use (the start value is the default's) */
    if (!fmu_real_was_set(inst, VR_theta)) R(theta) = R(gamma) - R(alpha);
    return model_evaluate(inst);
}

fmi2Status model_evaluate(FmuInstance *inst) {
    R(der_theta_) = R(omega);
    R(der_omega_) = R(g) / R(l) * sin(R(theta));
    R(energy) = R(m) * (0.5 * R(l) * R(l) * R(omega) * R(omega) + R(g) * R(l) * cos(R(theta)));
    return fmi2OK;
}

fmi2Status model_event_indicators(FmuInstance *inst, fmi2Real z[]) {
    z[0] = next_spoke_indicator(inst);
    return fmi2OK;
}

fmi2Status model_event_update(FmuInstance *inst, fmi2EventInfo *info) {
    if (next_spoke_indicator(inst) <= 0.0 && R(omega) > 0.0) {
        R(theta) = R(gamma) - R(alpha); /* z = 2 alpha > 0: back in the domain */
        R(omega) = cos(2.0 * R(alpha)) * R(omega);
        inst->s.i[VR_step_count] += 1;
        R(last_impact) = inst->s.time;
        R(omega_after_impact) = R(omega);
        info->valuesOfContinuousStatesChanged = fmi2True;
        fmu_log(inst, fmi2OK, "logEvents", "t = %.9g: impact %d, omega -> %.12g", inst->s.time,
                (int)inst->s.i[VR_step_count], R(omega));
    }
    return model_evaluate(inst);
}

fmi2Status model_do_step(FmuInstance *inst, fmi2Real t, fmi2Real h) {
    MeCvodeOptions options;
    options.rel_tol = R(rel_tol);
    options.abs_tol = R(abs_tol);
    options.max_step = 0.0;
    return me_cvode_do_step(inst, t, h, &options);
}

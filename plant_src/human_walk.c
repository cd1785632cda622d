/*
 * Human controller (section 4 of the reduced-order paper); see human_walk.h.
 * Sign of the SLIP force: F_p = k_p (l_p0 - l_p) - c_p dl_p/dt is positive while the leg is compressed
 * and pushes the trunk away from the foot; lift-off is F_p < 0 (the leg would have to pull).
 */
#include "human_walk.h"

#include <math.h>
#include <stdio.h>

static const double PI = 3.14159265358979323846;
static const double DEG = 3.14159265358979323846 / 180.0;
static const double NO_EVENT = 1e300;

/* Rough hip templates, theta_h in degrees over time normalized by t~_cyc (Fig. 4; knots of [S]). The stop
 * step holds the swing at 25 deg until 0.8 and places the foot under the hip at 1.05, where [S] returns
 * to 0 deg at 0.75: with the passive knee of this model the earlier return lands the foot with the knee
 * still flexed from the swing, and the knee then collapses under the standing load. */
typedef struct {
    int n;
    double s[6], hip_deg[6];
} Template;

static const Template TEMPLATES[] = {
    {1, {0.0}, {0.0}},                                                     /* stand */
    {5, {0.0, 0.25, 0.5, 0.51, 1.0}, {0.0, -15.0, -15.0, 25.0, 25.0}},     /* start */
    {5, {0.0, 0.25, 0.5, 0.51, 1.0}, {25.0, -10.0, -10.0, 25.0, 25.0}},    /* cycle */
    {6, {0.0, 0.25, 0.5, 0.51, 0.8, 1.05}, {25.0, -10.0, -10.0, 25.0, 25.0, 0.0}},    /* stop */
};

double human_touchdown_height(const HumanParams *hp) { return hp->leg_length * cos(hp->attack_angle); }

double human_cycle_time(const HumanWalkState *s, const double xh[NXH]) {
    return xh[XH_STRIDE_ESTIMATE] / s->cycle_time_speed;
}

double human_rough_hip(const HumanWalkState *s, const double xh[NXH], double t) {
    const Template *tp = &TEMPLATES[s->hip_template];
    double u;
    int k;
    if (tp->n == 1) return tp->hip_deg[0] * DEG; /* constant (standing): no cycle time needed */
    u = (t - s->template_start) / human_cycle_time(s, xh);
    if (u <= tp->s[0]) return tp->hip_deg[0] * DEG;
    for (k = 1; k < tp->n; k++) {
        if (u < tp->s[k]) {
            double w = (u - tp->s[k - 1]) / (tp->s[k] - tp->s[k - 1]);
            return ((1.0 - w) * tp->hip_deg[k - 1] + w * tp->hip_deg[k]) * DEG;
        }
    }
    return tp->hip_deg[tp->n - 1] * DEG;
}

double human_rough_trunk(const HumanParams *hp, const HumanWalkState *s) {
    return s->top == HUMAN_WALK ? hp->trunk_lean_walk : 0.0;
}

int human_state_code(const HumanWalkState *s) {
    return s->top == HUMAN_STAND ? 0 : 100 + 10 * s->residual + s->intact;
}

/* SLIP stiffness k_p and damping c_p from the estimated contact time (a fraction of t~_cyc). */
static void slip_gains(const HumanParams *hp, const HumanWalkState *s, const double xh[NXH], double *k_slip,
                       double *c_slip) {
    double contact = hp->slip_contact_fraction * human_cycle_time(s, xh);
    double omega = 2.0 * PI / (contact * sqrt(1.0 - hp->slip_zeta * hp->slip_zeta));
    *k_slip = hp->trunk_mass * omega * omega;
    *c_slip = 2.0 * hp->slip_zeta * sqrt(*k_slip * hp->trunk_mass);
}

static void start_template(HumanWalkState *s, int template_id, double t) {
    s->hip_template = template_id;
    s->template_start = t;
}

void human_walk_start(const HumanParams *hp, HumanWalkState *s, double t, int walking, double speed,
                      const double q[NJ], const ResidualFoot *foot, double xh[NXH]) {
    double v = speed > 0.1 ? speed : 0.1;
    xh[XH_STRIDE_ESTIMATE] = hp->stride_initial;
    s->cycle_time_speed = v;
    s->slowing_strides = 0;
    s->start_strides_left = 0;
    xh[XH_THRUST_GAIN] = hp->k_thrust_initial;
    xh[XH_ACCEL_FORCE] = 0.0;
    s->speed_at_last_strike = s->speed_target = s->speed_target_previous = walking ? speed : 0.0;
    s->top_entry = s->residual_entry = s->intact_entry = t;
    s->residual_strikes = walking ? 1 : 0;
    s->last_strike_time = t;
    xh[XH_STRIKE] = foot->heel_x - q[J_TRUNK_X];
    s->stride_length = s->stride_time = s->cycle_speed = 0.0;
    s->intact_touchdowns = 0;
    s->stalled = 0;
    s->last_touchdown_time = t;
    s->last_touchdown_x = q[J_TRUNK_X];
    s->foot_airborne = 0;
    if (walking) {
        /* The cyclic start of section 5.1: the residual heel has just struck, the intact leg trails. */
        double y = q[J_TRUNK_Y] < hp->leg_length ? q[J_TRUNK_Y] : hp->leg_length;
        s->top = HUMAN_WALK;
        s->residual = RESIDUAL_CYCLE;
        s->intact = INTACT_DOUBLE_SUPPORT;
        xh[XH_INTACT_FOOT] = -sqrt(hp->leg_length * hp->leg_length - y * y);
        start_template(s, TEMPLATE_CYCLE, t);
    } else {
        s->top = HUMAN_STAND;
        s->residual = s->intact = 0;
        xh[XH_INTACT_FOOT] = 0.0;
        start_template(s, TEMPLATE_STAND, t);
    }
    /* walking: the references start where the body is; standing: at the (zero) standing references */
    xh[XH_TRUNK] = walking ? q[J_TRUNK_ROT] : 0.0;
    xh[XH_TRUNK_RATE] = 0.0;
    xh[XH_HIP] = walking ? q[J_TRUNK_ROT] + q[J_HIP] : 0.0;
    xh[XH_HIP_RATE] = 0.0;
}

/* SLIP geometry and force along the leg (positive when compressed); k_slip (may be NULL) receives k_p. The trunk's
   x relative to the foot, q.trunk_x - x_p0, is minus the state XH_INTACT_FOOT. */
static double slip_force(const HumanParams *hp, const HumanWalkState *s, const double q[NJ], const double qd[NJ],
                         const double xh[NXH], double *xp, double *yp, double *lp, double *k_slip) {
    double rate, k, c;
    slip_gains(hp, s, xh, &k, &c);
    if (k_slip) *k_slip = k;
    *xp = -xh[XH_INTACT_FOOT];
    *yp = q[J_TRUNK_Y];
    *lp = sqrt(*xp * *xp + *yp * *yp);
    rate = (*xp * qd[J_TRUNK_X] + *yp * qd[J_TRUNK_Y]) / *lp;
    return k * (hp->leg_length - *lp) - c * rate;
}

static int intact_in_stance(const HumanWalkState *s) {
    return s->top == HUMAN_WALK && (s->intact == INTACT_STANCE || s->intact == INTACT_DOUBLE_SUPPORT);
}

void human_walk_action(const HumanParams *hp, const HumanWalkState *s, double t, const double q[NJ],
                       const double qd[NJ], const double xh[NXH], HumanAction *a, double dxh[NXH],
                       double *slip_force_out) {
    double delay, gain, cycle_time, fx = 0.0, fy = 0.0, fp = 0.0;
    double trunk_ref, trunk_rate, trunk_acc, hip_rel, hip_rel_rate, stiffness;
    int j;
    for (j = 0; j < NJ; j++) a->tau[j] = a->qdd_ref[j] = 0.0;

    /* eq. 1: 4 zeta^2 q_rr = qdd_r t_d^2 + 4 zeta^2 qd_r t_d + 4 zeta^2 q_r */
    cycle_time = s->top == HUMAN_WALK ? human_cycle_time(s, xh) : 0.0;
    delay = s->top == HUMAN_WALK ? hp->reference_delay_fraction * cycle_time : hp->reference_delay_stand;
    /* the passive knee's swing takes about the same time at any cadence: at short cycles the hip swings
       (and the knee extends) earlier in the cycle, so that the knee is straight before the heel strikes */
    if (s->top == HUMAN_WALK && cycle_time < hp->reference_delay_cycle_ref)
        delay *= cycle_time / hp->reference_delay_cycle_ref;
    gain = 4.0 * hp->reference_zeta * hp->reference_zeta / (delay * delay);
    dxh[XH_TRUNK] = xh[XH_TRUNK_RATE];
    dxh[XH_TRUNK_RATE] = gain * (human_rough_trunk(hp, s) - xh[XH_TRUNK] - delay * xh[XH_TRUNK_RATE]);
    dxh[XH_HIP] = xh[XH_HIP_RATE];
    dxh[XH_HIP_RATE] = gain * (human_rough_hip(s, xh, t) - xh[XH_HIP] - delay * xh[XH_HIP_RATE]);
    /* held between events; the floor points stay where they are while the trunk moves */
    dxh[XH_THRUST_GAIN] = dxh[XH_STRIDE_ESTIMATE] = dxh[XH_ACCEL_FORCE] = 0.0;
    dxh[XH_INTACT_FOOT] = dxh[XH_STRIKE] = -qd[J_TRUNK_X];

    trunk_ref = xh[XH_TRUNK];
    trunk_rate = xh[XH_TRUNK_RATE];
    trunk_acc = dxh[XH_TRUNK_RATE];
    if (hp->trunk_inverse) {
        /* the reference's acceleration, with a tracking term that is zero while the trunk is on it */
        a->qdd_ref[J_TRUNK_ROT] = trunk_acc + 400.0 * (trunk_ref - q[J_TRUNK_ROT]) + 40.0 * (trunk_rate - qd[J_TRUNK_ROT]);
    } else {
        double kt = s->top == HUMAN_WALK ? hp->trunk_stiffness_walk : hp->trunk_stiffness_stand;
        double dt = s->top == HUMAN_WALK ? hp->trunk_damping_walk : hp->trunk_damping_stand;
        a->tau[J_TRUNK_ROT] = -kt * (q[J_TRUNK_ROT] - trunk_ref) - dt * (qd[J_TRUNK_ROT] - trunk_rate);
    }
    /* hip impedance about q4r = theta_hr - q3r (theta_h = q3 + q4 is measured from the vertical) */
    hip_rel = xh[XH_HIP] - trunk_ref;
    hip_rel_rate = xh[XH_HIP_RATE] - trunk_rate;
    stiffness = s->top == HUMAN_WALK ? hp->hip_stiffness_walk : hp->hip_stiffness_stand;
    a->tau[J_HIP] = -stiffness * (q[J_HIP] - hip_rel) - hp->hip_damping * (qd[J_HIP] - hip_rel_rate);

    if (s->top == HUMAN_STAND) {
        fy = 0.5 * hp->body_mass * hp->gravity;
        fx = -hp->stand_brake * qd[J_TRUNK_X];
    } else if (intact_in_stance(s)) {
        double xp, yp, lp, lift_deficit, k_slip;
        fp = slip_force(hp, s, q, qd, xh, &xp, &yp, &lp, &k_slip);
        if (fp > 0.0) {
            fx = fp * xp / lp;
            fy = fp * yp / lp;
        }
        if (s->residual == RESIDUAL_STOP) {
            fx -= hp->stand_brake * qd[J_TRUNK_X]; /* the additional brake of the stop step */
        } else {
            fx += xh[XH_THRUST_GAIN] * s->speed_target * s->speed_target + xh[XH_ACCEL_FORCE];
        }
        lift_deficit = hp->lift_speed - s->speed_target + (s->residual == RESIDUAL_STOP ? hp->stop_lift_speed : 0.0);
        if (lift_deficit > 0.0) {
            double angle = atan2(xp, yp);
            double shape = cos(PI * angle / (2.0 * hp->attack_angle));
            if (shape > 0.0 && fabs(angle) < hp->attack_angle) fy += hp->lift_gain * k_slip * lift_deficit * shape;
        }
    }
    a->tau[J_TRUNK_X] = fx;
    a->tau[J_TRUNK_Y] = fy;
    a->trunk_force[0] = fx;
    a->trunk_force[1] = fy;
    a->state = human_state_code(s);
    if (slip_force_out) *slip_force_out = fp;
}

void human_walk_indicators(const HumanParams *hp, const HumanWalkState *s, const double q[NJ],
                           const double qd[NJ], const double xh[NXH], const ResidualFoot *foot, double z[NZH]) {
    z[ZH_TOUCHDOWN] = q[J_TRUNK_Y] - human_touchdown_height(hp);
    if (intact_in_stance(s)) {
        double xp, yp, lp;
        z[ZH_LIFTOFF] = slip_force(hp, s, q, qd, xh, &xp, &yp, &lp, NULL);
    } else {
        z[ZH_LIFTOFF] = 1.0;
    }
    z[ZH_FOOT_CLEAR] = foot->lowest_y - hp->foot_clearance;
    z[ZH_FOOT_STRIKE] = foot->heel_force - hp->strike_force;
}

static void report(void (*log)(void *, const char *), void *context, double t, const char *what,
                   const HumanWalkState *s) {
    char message[200];
    if (!log) return;
    snprintf(message, sizeof message, "t = %.4f s: human %s (state %d)", t, what, human_state_code(s));
    log(context, message);
}

/* Residual heel strike: stride bookkeeping, thrust update (eq. 2), next step's estimates. heel is the heel's x
   relative to the trunk's, and so is the last strike's x, XH_STRIKE: their difference is the stride. */
static void residual_heel_strike(const HumanParams *hp, HumanWalkState *s, double xh[NXH], double t, double speed,
                                 double heel) {
    double stride = heel - xh[XH_STRIKE], period = t - s->last_strike_time;
    if (s->residual == RESIDUAL_CYCLE && period > 0.0 && stride > 0.0) {
        double v_target, v_x, delta_energy;
        s->stride_length = stride;
        s->stride_time = period;
        s->cycle_speed = stride / period;
        v_x = s->cycle_speed;
        v_target = 0.5 * (speed + s->speed_at_last_strike);
        s->speed_target_previous = s->speed_target;
        s->speed_target = v_target;
        if (v_target > 0.05) {
            /* eq. 2 against the target the last stride was given while the target rises: the accelerate force
               below supplies the rise, which eq. 2 against the new target would add to K_thrust as well */
            double v_tracked = hp->accelerate_once && v_target > s->speed_target_previous &&
                                       s->speed_target_previous > 0.05 ? s->speed_target_previous : v_target;
            delta_energy = 0.5 * hp->body_mass * (v_tracked * v_tracked - v_x * v_x);
            xh[XH_THRUST_GAIN] += hp->k_thrust_adaptation * delta_energy /
                                  (0.5 * xh[XH_STRIDE_ESTIMATE] * v_target * v_target);
            if (xh[XH_THRUST_GAIN] < 0.0) xh[XH_THRUST_GAIN] = 0.0;
            if (xh[XH_THRUST_GAIN] > hp->k_thrust_max) xh[XH_THRUST_GAIN] = hp->k_thrust_max;
        }
        /* accelerate or brake when the target changes: the work of one intact stance */
        xh[XH_ACCEL_FORCE] = 0.5 * hp->body_mass *
                             (v_target * v_target - s->speed_target_previous * s->speed_target_previous) /
                             (0.5 * xh[XH_STRIDE_ESTIMATE]);
        xh[XH_STRIDE_ESTIMATE] += hp->stride_adaptation * (stride - xh[XH_STRIDE_ESTIMATE]);
    } else {
        xh[XH_ACCEL_FORCE] = 0.0;
        if (s->speed_target <= 0.0) s->speed_target = s->speed_target_previous = speed;
    }
    s->speed_at_last_strike = speed;
    s->last_strike_time = t;
    xh[XH_STRIKE] = heel;
    s->residual_strikes++;
    /* t~_cyc from v_target, the mean intended speed of the last two strikes (as for eq. 2): a step of v_i
       then shortens the template, the filter and the SLIP period over two strides instead of at once,
       while the body speed follows only over several strides. t~_cyc = x~_cyc / cycle_time_speed (and the
       SLIP's stiffness and damping from it) is computed from the state x~_cyc where it is used. */
    s->cycle_time_speed = s->speed_target > 0.1 ? s->speed_target : (speed > 0.1 ? speed : 0.1);
}

static double earliest_future(double t, double candidate, double current) {
    return candidate > t + 1e-12 && candidate < current ? candidate : current;
}

int human_walk_event(const HumanParams *hp, HumanWalkState *s, double t, int walk, double speed,
                     const double q[NJ], const double qd[NJ], const ResidualFoot *foot, double xh[NXH],
                     double *next_event, void (*log)(void *context, const char *message), void *log_context) {
    int changed = 0, k;
    double guard = hp->min_state_time - 1e-12;
    if (foot->lowest_y > hp->foot_clearance - 1e-9) s->foot_airborne = 1;
    if (s->top == HUMAN_STAND && walk) s->start_strides_left = hp->start_strides;
    /* a start from standing: the first strides at no less than start_min_speed */
    if (walk && s->start_strides_left > 0 && speed < hp->start_min_speed) speed = hp->start_min_speed;

    if (s->top == HUMAN_STAND) {
        if (walk) {
            s->top = HUMAN_WALK;
            s->top_entry = s->residual_entry = s->intact_entry = t;
            s->residual = RESIDUAL_START;
            s->intact = INTACT_SWING; /* the intact leg makes the first step */
            s->speed_at_last_strike = s->speed_target = s->speed_target_previous = speed;
            s->cycle_time_speed = speed > 0.1 ? speed : 0.1;
            s->last_strike_time = t;
            xh[XH_STRIKE] = foot->heel_x - q[J_TRUNK_X];
            s->foot_airborne = 0;
            start_template(s, TEMPLATE_START, t);
            report(log, log_context, t, "starts walking", s);
            changed = 1;
        }
    } else {
        /* a heel strike loads the heel: a toe brushing the ground in swing is not one */
        int strike = s->foot_airborne && foot->heel_force >= hp->strike_force;
        if (strike && t - s->residual_entry >= guard) {
            int previous = s->residual, stopping;
            /* walk ended at an intended speed above stop_max_speed: slow down first (the intended speed capped
               at stop_slow_speed) until a stride is no faster than stop_max_speed, for at most
               stop_slowing_strides strides; then the stop step */
            int slow_down = !walk && hp->stop_max_speed > 0.0 && speed > hp->stop_max_speed;
            residual_heel_strike(hp, s, xh, t, slow_down ? fmin(speed, hp->stop_slow_speed) : speed,
                                 foot->heel_x - q[J_TRUNK_X]);
            if (s->start_strides_left > 0) s->start_strides_left--;
            stopping = !walk && (!slow_down || previous != RESIDUAL_CYCLE || s->cycle_speed <= hp->stop_max_speed ||
                                 s->slowing_strides >= hp->stop_slowing_strides);
            s->slowing_strides = !walk && !stopping ? s->slowing_strides + 1 : 0;
            s->foot_airborne = 0;
            s->residual_entry = t;
            if (previous == RESIDUAL_STOP && !walk) {
                s->top = HUMAN_STAND;
                s->top_entry = t;
                s->residual = s->intact = 0;
                start_template(s, TEMPLATE_STAND, t);
                report(log, log_context, t, "stops: residual heel strike after the stop step", s);
                changed = 1;
            } else {
                s->residual = stopping ? RESIDUAL_STOP : RESIDUAL_CYCLE;
                start_template(s, stopping ? TEMPLATE_STOP : TEMPLATE_CYCLE, t);
                if (s->intact == INTACT_STANCE) s->intact = INTACT_DOUBLE_SUPPORT; /* lift-off guard runs on */
                report(log, log_context, t, walk ? "residual heel strike, next cycle" :
                       stopping ? "residual heel strike, stop step" : "residual heel strike, slowing down to stop", s);
                changed = 1;
            }
        }
        /* touchdown and lift-off on the domain their indicators enter (FMI 2.0: z <= 0): at the event the
           root finder hands over a state with z = 0 exactly as often as not, and a strict test would defer
           the transition to the next unrelated event */
        if (s->top == HUMAN_WALK && t - s->intact_entry >= guard) {
            if (s->intact == INTACT_SWING && q[J_TRUNK_Y] <= human_touchdown_height(hp)) {
                double y = q[J_TRUNK_Y], ahead = sqrt(hp->leg_length * hp->leg_length - y * y);
                double foot_x = q[J_TRUNK_X] + ahead; /* absolute: the v_cyc output's bookkeeping only */
                s->intact = INTACT_STANCE;
                s->intact_entry = t;
                xh[XH_INTACT_FOOT] = ahead; /* x_p0 - q.trunk_x */
                if (s->intact_touchdowns > 0 && t > s->last_touchdown_time) {
                    s->cycle_speed = (foot_x - s->last_touchdown_x) / (t - s->last_touchdown_time);
                }
                s->intact_touchdowns++;
                s->last_touchdown_time = t;
                s->last_touchdown_x = foot_x;
                report(log, log_context, t, "intact touchdown", s);
                changed = 1;
            } else if (intact_in_stance(s)) {
                double xp, yp, lp;
                if (slip_force(hp, s, q, qd, xh, &xp, &yp, &lp, NULL) <= 0.0) {
                    s->intact = INTACT_SWING;
                    s->intact_entry = t;
                    report(log, log_context, t, "intact lift-off", s);
                    changed = 1;
                }
            }
        }
    }

    /* a walker frozen in a split stance or upright never falls by height: it is a failed gait all the same */
    if (s->top == HUMAN_WALK && hp->stall_time > 0.0 && !s->stalled &&
        t >= s->last_strike_time + hp->stall_time - 1e-9) {
        s->stalled = 1;
        report(log, log_context, t, "stalled: no residual heel strike for human.stall_time while walking", s);
        changed = 1;
    }
    *next_event = NO_EVENT;
    if (s->top == HUMAN_WALK && hp->stall_time > 0.0 && !s->stalled)
        *next_event = earliest_future(t, s->last_strike_time + hp->stall_time, *next_event);
    *next_event = earliest_future(t, s->residual_entry + hp->min_state_time, *next_event);
    *next_event = earliest_future(t, s->intact_entry + hp->min_state_time, *next_event);
    {
        const Template *tp = &TEMPLATES[s->hip_template];
        double cycle_time = human_cycle_time(s, xh);
        for (k = 0; k < tp->n; k++) {
            *next_event = earliest_future(t, s->template_start + tp->s[k] * cycle_time, *next_event);
        }
    }
    return changed;
}

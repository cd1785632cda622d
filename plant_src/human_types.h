/* Data of the human controller (human_walk.c): plain structs, part of PlantParams and of the FMU state, and the
   layout of its continuous states. */
#ifndef HUMAN_TYPES_H
#define HUMAN_TYPES_H

/* Continuous states (model.yaml human.*): the eq. 1 filters of the trunk angle theta_t and the absolute hip
   angle theta_h; then what the controller carries from stride to stride, set at its events from the state there
   (a Poincare map perturbs the continuous states: these must be among them, or they ride along unperturbed):
   the thrust gain K_thrust (eq. 2) and the stride estimate x~_cyc (reset at each residual heel strike), the
   accelerate/brake force of the step (reset there too), all with derivative 0; and two floor points relative
   to the trunk's x (q.trunk_x), so that they return along a steady walk: the intact SLIP foot x_p0 (reset at
   each intact touchdown) and the last residual heel strike (reset at each), derivative -qd.trunk_x (a point
   fixed on the floor). */
enum { XH_TRUNK, XH_TRUNK_RATE, XH_HIP, XH_HIP_RATE, XH_THRUST_GAIN, XH_STRIDE_ESTIMATE, XH_ACCEL_FORCE,
       XH_INTACT_FOOT, XH_STRIKE, NXH };
/* The first of them held constant between events (derivative 0), and the first floor point. */
#define XH_FIRST_HELD XH_THRUST_GAIN
#define XH_FIRST_FLOOR XH_INTACT_FOOT
/* Event indicators: intact touchdown, SLIP lift-off, residual foot clearance and strike. */
enum { ZH_TOUCHDOWN, ZH_LIFTOFF, ZH_FOOT_CLEAR, ZH_FOOT_STRIKE, NZH };

typedef struct {
    double body_mass, trunk_mass, gravity, leg_length;
    double min_state_time;        /* the t_0.2 guards of Fig. 3 (s) */
    double attack_angle;          /* alpha_p: touchdown height y_p0 = l_p0 cos(alpha_p) */
    double slip_zeta;             /* damping ratio of the SLIP */
    double slip_contact_fraction; /* estimated contact time t_p = fraction * t_cyc */
    double stride_initial;        /* initial stride-length estimate (m) */
    double k_thrust_initial;      /* initial thrust gain (N s^2/m^2) */
    double k_thrust_max;          /* bound of the thrust gain update (N s^2/m^2) */
    double k_thrust_adaptation;   /* fraction of the eq. 2 update applied per stride (1: the paper) */
    double stride_adaptation;     /* fraction of the new stride taken into the estimate (1: the paper) */
    double lift_gain, lift_speed; /* F_lift = gain k_p (lift_speed - v_target) cos(...) */
    double stop_lift_speed;       /* extra lift during the stop step, as a speed deficit (m/s) */
    double stand_brake;           /* F_x = -stand_brake qd1 when standing and stopping (N s/m) */
    double stop_max_speed;        /* walk ends above this intended speed: slow down before the stop step (m/s; 0: never) */
    int accelerate_once;          /* eq. 2 against the last stride's target while the target rises */
    double stop_slow_speed;       /* the intended speed while slowing down to stop (m/s) */
    int stop_slowing_strides;     /* at most this many strides of slowing down before the stop step */
    double start_min_speed;       /* a walk started from standing below this intended speed starts at it (m/s; 0: off) */
    int start_strides;            /* for this many residual strides after the start */
    double hip_stiffness_walk, hip_stiffness_stand, hip_damping;
    double trunk_lean_walk;       /* theta_t reference while walking (rad) */
    double trunk_stiffness_walk, trunk_stiffness_stand, trunk_damping_walk, trunk_damping_stand;
    double reference_zeta, reference_delay_fraction, reference_delay_stand;
    double reference_delay_cycle_ref; /* cycle time below which t_d shrinks faster than t_cyc (0: off) */
    double foot_clearance;        /* height the residual foot must clear before a new heel strike (m) */
    double strike_force;          /* residual ground force that makes a heel strike (N) */
    double stall_time;            /* walking with no residual heel strike for this long has stalled (s; 0: off) */
    int trunk_inverse;            /* trunk rotation joint follows its reference (inverse mode) */
} HumanParams;

/* The discrete state: the state machine, the times its guards and templates count from, the intent's samples,
   counters, flags and the outputs' bookkeeping. What is set from the continuous state and carried into the next
   stride's dynamics is not here but in the states above (docs/plant.md, The human controller's states). */
typedef struct {
    int top, residual, intact;
    double top_entry, residual_entry, intact_entry; /* entry times (s) */
    int hip_template;
    double template_start;        /* time the current hip template started (s) */
    double cycle_time_speed;      /* t~_cyc = x~_cyc / this: the intended speed where t~_cyc was last set (m/s) */
    int slowing_strides;          /* strides of slowing down since walk ended */
    int start_strides_left;       /* residual strides left at human.start.min_speed after a start from standing */
    double speed_at_last_strike;  /* v_i at the previous residual heel strike */
    double speed_target, speed_target_previous;
    int foot_airborne;            /* the residual foot cleared the ground since its last strike */
    int residual_strikes;
    double last_strike_time;      /* the last residual heel strike (its x: the state XH_STRIKE) */
    double stride_length, stride_time, cycle_speed;
    int intact_touchdowns;
    int stalled;                  /* walking, no residual heel strike for stall_time: the gait has failed */
    double last_touchdown_time, last_touchdown_x; /* the last intact touchdown (absolute x: for v_cyc only) */
} HumanWalkState;

#endif

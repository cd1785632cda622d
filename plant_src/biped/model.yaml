# Variable table of the hybrid biped FMU (Sinnet, Zhao & Ames 2011): the single source of truth for its
# variables. Value references, modelDescription.xml and docs/fmus/biped.md are generated from it; the
# subject-dependent defaults are subject 1's (subjects.yaml; tests/test_biped_model.py checks them).
identifier: biped
description: 'Hybrid biped of Sinnet, Zhao & Ames (2011): five point masses, point feet, plastic impacts; human-inspired
  feedback-linearizing control, a transfemoral prosthesis knee driven by knee_torque_cmd (or by its own PD law)'
co_simulation: {}
model_exchange: {completed_integrator_step_not_needed: true, event_indicators_from_states: true}
default_experiment: {start: 0, stop: 25, step: 0.005, tolerance: 1.0e-8}
event_indicators: 2
sources: [model.c, control.c, biped_gen.c, functions/human_functions.c, functions/biped_subjects.c, ../../fmu_common/me_cvode.c]
cflags: []
link:
- /usr/lib/x86_64-linux-gnu/libsundials_cvodes.a
- /usr/lib/x86_64-linux-gnu/libsundials_sunmatrixdense.a
- /usr/lib/x86_64-linux-gnu/libsundials_sunlinsoldense.a
- /usr/lib/x86_64-linux-gnu/libsundials_nvecserial.a
enumerations:
  FallCause:
    - {name: none, value: 0, description: not fallen}
    - {name: hip_low, value: 1, description: the hip sank below fall.hip_height}
    - {name: no_impact, value: 2, description: no impact for fall.step_timeout}
variables:
  # continuous states: the paper's shape coordinates and their rates (docs/biped.md has their origins and
  # signs; left at their start values, they take the subject's Fig. 5(a) fixed point, P with the prosthesis,
  # H without), then the phase origin (constant between impacts, reset at each; a state so that
  # fmi2SetContinuousStates sets everything the flow depends on).
  - {name: q0, causality: output, unit: rad, start: -0.366, initial: exact, description: "stance calf angle from the vertical, positive with the knee ahead of the foot (start: H1)"}
  - {name: der(q0), causality: local, unit: rad/s, derivative: q0, description: derivative of q0}
  - {name: q_stk, causality: output, unit: rad, start: -0.006, initial: exact, description: "stance knee angle, 0 straight, negative in flexion (start: H1)"}
  - {name: der(q_stk), causality: local, unit: rad/s, derivative: q_stk, description: derivative of q_stk}
  - {name: q_hip, causality: output, unit: rad, start: -2.54, initial: exact, description: "swing thigh angle from the stance thigh's continuation through the hip (-pi: thighs in line) (start: H1)"}
  - {name: der(q_hip), causality: local, unit: rad/s, derivative: q_hip, description: derivative of q_hip}
  - {name: q_swk, causality: output, unit: rad, start: -0.247, initial: exact, description: "swing knee angle, 0 straight, negative in flexion (start: H1)"}
  - {name: der(q_swk), causality: local, unit: rad/s, derivative: q_swk, description: derivative of q_swk}
  - {name: qd0, causality: output, unit: rad/s, start: 3.961, initial: exact, description: "rate of q0 (start: H1)"}
  - {name: der(qd0), causality: local, unit: rad/s2, derivative: qd0, description: derivative of qd0}
  - {name: qd_stk, causality: output, unit: rad/s, start: -3.99, initial: exact, description: "rate of q_stk (start: H1)"}
  - {name: der(qd_stk), causality: local, unit: rad/s2, derivative: qd_stk, description: derivative of qd_stk}
  - {name: qd_hip, causality: output, unit: rad/s, start: 0.329, initial: exact, description: "rate of q_hip (start: H1)"}
  - {name: der(qd_hip), causality: local, unit: rad/s2, derivative: qd_hip, description: derivative of qd_hip}
  - {name: qd_swk, causality: output, unit: rad/s, start: -0.654, initial: exact, description: "rate of q_swk (start: H1)"}
  - {name: der(qd_swk), causality: local, unit: rad/s2, derivative: qd_swk, description: derivative of qd_swk}
  - {name: phase_origin, causality: output, unit: m, initial: calculated, description: "hip x relative to the stance foot at the step's start (the origin of phase): a state with derivative 0, set at initialization and reset at each impact from the state there"}
  - {name: der(phase_origin), causality: local, unit: m/s, derivative: phase_origin, description: "derivative of phase_origin: 0 (it changes only at impacts)"}
  # input
  - {name: knee_torque_cmd, causality: input, unit: N.m, start: 0,
     description: "prosthetic knee torque command (prosthesis.control = 1), acting on the prosthetic knee's angle (positive extends)"}
  # outputs
  - {name: domain, type: Integer, causality: output, variability: discrete, description: "1 HU (standing on the human leg), 2 PR (standing on the prosthesis); 1 throughout without the prosthesis"}
  - {name: step_count, type: Integer, causality: output, variability: discrete, description: impacts so far}
  - {name: fallen, type: Boolean, causality: output, variability: discrete, description: "the hip sank below fall.hip_height or no impact came for fall.step_timeout"}
  - {name: fall_cause, type: Enumeration, declared_type: FallCause, causality: output, variability: discrete, description: "why fallen is true, the first cause"}
  - {name: phase, causality: output, unit: s, description: "phase variable sigma = (hip x - hip x at the step's start) / vbar (eq. 9), the human functions' time"}
  - {name: phase_rate, causality: output, unit: "1", description: d(phase)/dt}
  - {name: prosthesis_knee_angle, causality: output, unit: rad, description: "the prosthetic knee's angle (q_swk in HU, q_stk in PR; negative in flexion)"}
  - {name: prosthesis_knee_velocity, causality: output, unit: rad/s, description: its rate}
  - {name: prosthesis_knee_torque, causality: output, unit: N.m, description: torque applied at the prosthetic knee}
  - {name: ankle_torque, causality: output, unit: N.m, description: torque on q0 (the human's stance ankle; 0 on the prosthesis)}
  - {name: stance_knee_torque, causality: output, unit: N.m, description: torque on q_stk}
  - {name: hip_torque, causality: output, unit: N.m, description: torque on q_hip}
  - {name: swing_knee_torque, causality: output, unit: N.m, description: torque on q_swk}
  - {name: hip_x, causality: output, unit: m, description: hip position x (ground frame)}
  - {name: hip_y, causality: output, unit: m, description: hip height}
  - {name: hip_velocity_x, causality: output, unit: m/s, description: hip velocity x}
  - {name: stance_foot_x, causality: output, variability: discrete, unit: m, description: stance foot position x}
  - {name: stance_knee_x, causality: output, unit: m, description: stance knee position x}
  - {name: stance_knee_y, causality: output, unit: m, description: stance knee height}
  - {name: swing_knee_x, causality: output, unit: m, description: swing knee position x}
  - {name: swing_knee_y, causality: output, unit: m, description: swing knee height}
  - {name: swing_foot_x, causality: output, unit: m, description: swing foot position x}
  - {name: swing_foot_y, causality: output, unit: m, description: "swing foot height h(q), the unilateral constraint (eq. 2)"}
  - {name: energy.kinetic, causality: output, unit: J, description: kinetic energy}
  - {name: energy.potential, causality: output, unit: J, description: potential energy (ground at 0)}
  - {name: energy.total, causality: output, unit: J, description: kinetic + potential}
  - {name: step_time, causality: output, variability: discrete, unit: s, description: duration of the last completed step (0 before the first)}
  - {name: step_length, causality: output, variability: discrete, unit: m, description: stance-to-swing foot distance at the last impact}
  - {name: step_speed, causality: output, variability: discrete, unit: m/s, description: step_length / step_time of the last step}
  # parameters: the subject and the body (Fig. 2b; left at their defaults they take the subject's values)
  - {name: subject, type: Integer, causality: parameter, variability: fixed, start: 1, min: 1, max: 4,
     description: "test subject 1-4 of Fig. 2(b) and Table I: the defaults of the body, the human functions and the initial state"}
  - {name: hip_mass, causality: parameter, variability: fixed, unit: kg, start: 61.5, min: 1.0e-3, description: "hip mass m_h (carries the upper body) (subject's value unless set)"}
  - {name: thigh_mass, causality: parameter, variability: fixed, unit: kg, start: 9.1, min: 1.0e-3, description: "thigh mass m_t (subject's value unless set)"}
  - {name: calf_mass, causality: parameter, variability: fixed, unit: kg, start: 5.5, min: 1.0e-3, description: "calf mass m_c (calf and foot) (subject's value unless set)"}
  - {name: thigh_length, causality: parameter, variability: fixed, unit: m, start: 0.401, min: 1.0e-3, description: "thigh length L_t (hip to knee) (subject's value unless set)"}
  - {name: calf_length, causality: parameter, variability: fixed, unit: m, start: 0.386, min: 1.0e-3, description: "calf length L_c (knee to foot); subject 1: 38.6 cm (Fig. 2b prints 13.6, docs/biped.md) (subject's value unless set)"}
  - {name: thigh_com, causality: parameter, variability: fixed, start: 0.433, min: 0, max: 1, description: "thigh mass position from the hip as a fraction of L_t (Winter: thigh, 0.433 from the proximal end)"}
  - {name: calf_com, causality: parameter, variability: fixed, start: 0.606, min: 0, max: 1, description: "calf mass position from the knee as a fraction of L_c (Winter: leg and foot, 0.606 from the proximal end)"}
  - {name: gravity, causality: parameter, variability: fixed, unit: m/s2, start: 9.81, min: 0, description: gravitational acceleration}
  # the human controller (section III)
  - {name: human.enabled, type: Boolean, causality: parameter, variability: fixed, start: true, description: "false: no human torques (the passive biped, for the energy audit)"}
  - {name: human.epsilon, causality: parameter, variability: fixed, unit: 1/s, start: 20, min: 1.0e-3, description: "control gain epsilon of the feedback linearization (eq. 11): outputs converge like exp(-epsilon t)"}
  - {name: human.p_hip.a1, causality: parameter, variability: fixed, start: 0.0, description: "Table I, hip x position, a1 (subject's value unless set)"}
  - {name: human.p_hip.a2, causality: parameter, variability: fixed, start: 0.0, description: "Table I, hip x position, a2 (subject's value unless set)"}
  - {name: human.p_hip.a3, causality: parameter, variability: fixed, start: 0.0, description: "Table I, hip x position, a3 (subject's value unless set)"}
  - {name: human.p_hip.a4, causality: parameter, variability: fixed, start: 0.0, description: "Table I, hip x position, a4 (subject's value unless set)"}
  - {name: human.p_hip.a5, causality: parameter, variability: fixed, start: 0.0, description: "Table I, hip x position, a5 (subject's value unless set)"}
  - {name: human.p_hip.a6, causality: parameter, variability: fixed, start: 1.177, description: "Table I, hip x position, a6 (subject's value unless set)"}
  - {name: human.p_hip.a7, causality: parameter, variability: fixed, start: 0.705, description: "Table I, hip x position, a7 (subject's value unless set)"}
  - {name: human.m_swl.a1, causality: parameter, variability: fixed, start: 0.0, description: "Table I, swing-leg slope, a1 (subject's value unless set)"}
  - {name: human.m_swl.a2, causality: parameter, variability: fixed, start: 7.461, description: "Table I, swing-leg slope, a2 (subject's value unless set)"}
  - {name: human.m_swl.a3, causality: parameter, variability: fixed, start: -2.453, description: "Table I, swing-leg slope, a3 (subject's value unless set)"}
  - {name: human.m_swl.a4, causality: parameter, variability: fixed, start: -0.405, description: "Table I, swing-leg slope, a4 (subject's value unless set)"}
  - {name: human.m_swl.a5, causality: parameter, variability: fixed, start: 0.0, description: "Table I, swing-leg slope, a5 (subject's value unless set)"}
  - {name: human.m_swl.a6, causality: parameter, variability: fixed, start: 0.0, description: "Table I, swing-leg slope, a6 (subject's value unless set)"}
  - {name: human.m_swl.a7, causality: parameter, variability: fixed, start: -0.119, description: "Table I, swing-leg slope, a7 (subject's value unless set)"}
  - {name: human.theta_stk.a1, causality: parameter, variability: fixed, start: 0.083, description: "Table I, stance knee angle, a1 (subject's value unless set)"}
  - {name: human.theta_stk.a2, causality: parameter, variability: fixed, start: 13.326, description: "Table I, stance knee angle, a2 (subject's value unless set)"}
  - {name: human.theta_stk.a3, causality: parameter, variability: fixed, start: 0.0, description: "Table I, stance knee angle, a3 (subject's value unless set)"}
  - {name: human.theta_stk.a4, causality: parameter, variability: fixed, start: 2.503, description: "Table I, stance knee angle, a4 (subject's value unless set)"}
  - {name: human.theta_stk.a5, causality: parameter, variability: fixed, start: 4.155, description: "Table I, stance knee angle, a5 (subject's value unless set)"}
  - {name: human.theta_stk.a6, causality: parameter, variability: fixed, start: 0.0, description: "Table I, stance knee angle, a6 (subject's value unless set)"}
  - {name: human.theta_stk.a7, causality: parameter, variability: fixed, start: -0.257, description: "Table I, stance knee angle, a7 (subject's value unless set)"}
  - {name: human.theta_swk.a1, causality: parameter, variability: fixed, start: -1.015, description: "Table I, swing knee angle, a1 (subject's value unless set)"}
  - {name: human.theta_swk.a2, causality: parameter, variability: fixed, start: 0.243, description: "Table I, swing knee angle, a2 (subject's value unless set)"}
  - {name: human.theta_swk.a3, causality: parameter, variability: fixed, start: 0.119, description: "Table I, swing knee angle, a3 (subject's value unless set)"}
  - {name: human.theta_swk.a4, causality: parameter, variability: fixed, start: -0.149, description: "Table I, swing knee angle, a4 (subject's value unless set)"}
  - {name: human.blend_phase, causality: parameter, variability: fixed, unit: s, start: 0, min: 0, description: "the outputs' offsets at a step's start (the impact leaves the state off the human functions) fade out over this phase with quintic Hermite weights, so the outputs start at zero (0: the paper's literal restart from the post-impact error)"}
  # the prosthesis (section IV)
  - {name: prosthesis.enabled, type: Boolean, causality: parameter, variability: fixed, start: false, description: "true: transfemoral prosthesis with an unactuated ankle, two domains HU/PR; false: the healthy model (one domain)"}
  - {name: prosthesis.control, type: Integer, causality: parameter, variability: fixed, start: 1, min: 1, max: 2, description: "1: the knee torque is the input knee_torque_cmd (a controller FMU); 2: the PD law of section IV evaluated continuously inside the plant (the paper's idealization)"}
  - {name: pd.kp_hu, causality: parameter, variability: fixed, unit: N.m/rad, start: 300, min: 0, description: "prosthesis.control = 2: proportional gain in HU (the prosthesis swinging)"}
  - {name: pd.kd_hu, causality: parameter, variability: fixed, unit: N.m.s/rad, start: 30, min: 0, description: "prosthesis.control = 2: derivative gain in HU"}
  - {name: pd.kp_pr, causality: parameter, variability: fixed, unit: N.m/rad, start: 1000, min: 0, description: "prosthesis.control = 2: proportional gain in PR (standing on the prosthesis)"}
  - {name: pd.kd_pr, causality: parameter, variability: fixed, unit: N.m.s/rad, start: 300, min: 0, description: "prosthesis.control = 2: derivative gain in PR"}
  # the hybrid system
  - {name: guard.arm_distance, causality: parameter, variability: fixed, unit: m, start: 0.05, min: 0, description: "a step ends where the swing foot reaches the ground this far or more ahead of the stance foot: behind that point the guard's indicator adds the distance still to go (a foot brushing the ground behind it is no step)"}
  - {name: init.domain, type: Integer, causality: parameter, variability: fixed, start: 1, min: 1, max: 2, description: "domain at the start (2 only with the prosthesis)"}
  - {name: init.stance_foot_x, causality: parameter, variability: fixed, unit: m, start: 0, description: stance foot position x at the start}
  - {name: fall.hip_height, causality: parameter, variability: fixed, unit: m, start: 0.4, min: 0, description: "a fall: the hip below this height"}
  - {name: fall.step_timeout, causality: parameter, variability: fixed, unit: s, start: 2, min: 0, description: "a fall: no impact for this long (0: never)"}
  - {name: stop_on_fall, type: Boolean, causality: parameter, variability: fixed, start: true, description: "a fall ends the simulation (terminateSimulation; Co-Simulation: fmi2Discard at the fall time)"}
  - {name: cs.rel_tol, causality: parameter, variability: fixed, start: 1.0e-8, min: 1.0e-14, max: 0.1, description: "Co-Simulation: CVODE's relative tolerance (fmi2SetupExperiment's tolerance, when given, replaces it)"}
  - {name: cs.abs_tol, causality: parameter, variability: fixed, start: 1.0e-8, min: 1.0e-14, max: 0.1, description: "Co-Simulation: CVODE's absolute tolerance (rad, rad/s; m for phase_origin)"}

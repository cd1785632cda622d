identifier: damping_knee
description: >-
  Variable-damping knee controller of Driessen et al. (2023), Fig. 6: five-state FSM (1 early stance,
  2 mid stance, 3 late stance, 4 swing flexion, 5 swing extension) commanding the quadratic damping
  coefficient of a hydraulic knee, sampled at 200 Hz.
co_simulation: {fixed_step: 0.005}
default_experiment: {start: 0, stop: 2, step: 0.005}
sources: [model.c, ../common/knee_signals.c]
variables:
  # sensor inputs (SI; the paper's per-kg thresholds use body_mass)
  - {name: knee_angle, causality: input, unit: rad, start: 0,
     description: "Knee flexion angle theta_k = -q_knee (flexion positive), as sampled by the encoder"}
  - {name: tube_force, causality: input, unit: N, start: 0,
     description: "Axial force F_u in the prosthesis tube (compression positive)"}
  - {name: tube_moment, causality: input, unit: N.m, start: 0,
     description: "Sagittal moment M_u in the prosthesis tube"}
  # outputs
  - {name: knee_damping_cmd, causality: output, unit: N.m.s2/rad2,
     description: "Commanded quadratic damping coefficient c (damper torque -c*qd*|qd|)"}
  - {name: state, type: Integer, causality: output,
     description: "FSM state: 1 early stance, 2 mid stance, 3 late stance, 4 swing flexion, 5 swing extension"}
  - {name: knee_velocity_estimate, causality: output, unit: rad/s,
     description: "Knee flexion velocity estimated from the sampled angle (filtered difference)"}
  # parameters
  - {name: initial_state, type: Integer, causality: parameter, variability: fixed, start: 1, min: 1, max: 5,
     description: FSM state at the start of the simulation}
  - {name: body_mass, causality: parameter, variability: tunable, unit: kg, start: 75, min: 1.0e-3,
     description: Body mass used to normalize tube force (N/N of body weight) and moment (N.m/kg)}
  - {name: gravity, causality: parameter, variability: tunable, unit: m/s2, start: 9.81, min: 1.0e-3,
     description: Gravitational acceleration for the body-weight normalization}
  - {name: angle_filter_frequency, causality: parameter, variability: tunable, unit: Hz, start: 15, min: 1.0e-3,
     description: Cut-off of the first-order low-pass on the sampled knee angle before differencing}
  - {name: velocity_filter_frequency, causality: parameter, variability: tunable, unit: Hz, start: 5, min: 1.0e-3,
     description: Cut-off of the first-order low-pass on the differenced knee angle}
  - {name: t12_velocity, causality: parameter, variability: tunable, unit: rad/s, start: 0,
     description: "T12 (early to mid stance): knee velocity estimate below this (knee extending)"}
  - {name: t12_angle, causality: parameter, variability: tunable, unit: rad, start: 15 deg,
     description: "T12: knee angle below this ..."}
  - {name: t12_duration, causality: parameter, variability: tunable, unit: s, start: 0.05, min: 0,
     description: "T12: ... for longer than this (counted within the state)"}
  - {name: t23_moment, causality: parameter, variability: tunable, unit: N.m/kg, start: 0.5,
     description: "T23 (mid to late stance): tube moment per body mass above this"}
  - {name: t23_velocity, causality: parameter, variability: tunable, unit: rad/s, start: 0,
     description: "T23: and knee velocity estimate above this (knee flexing)"}
  - {name: t23_angle, causality: parameter, variability: tunable, unit: rad, start: 15 deg,
     description: "T23: and knee angle below this ..."}
  - {name: t23_duration, causality: parameter, variability: tunable, unit: s, start: 0.1, min: 0,
     description: "T23: ... for longer than this (counted within the state)"}
  - {name: t34_force, causality: parameter, variability: tunable, unit: N/N, start: 0.05,
     description: "T34 (late stance to swing flexion): tube force per body weight below this, or ..."}
  - {name: t34_angle, causality: parameter, variability: tunable, unit: rad, start: 15 deg,
     description: "T34: ... knee angle above this"}
  - {name: t45_velocity, causality: parameter, variability: tunable, unit: rad/s, start: 0,
     description: "T45 (swing flexion to extension): knee velocity estimate below this"}
  - {name: t51_force, causality: parameter, variability: tunable, unit: N/N, start: 0.05,
     description: "T51 (swing extension to early stance): tube force per body weight above this"}
  - {name: stance_exit_duration, causality: parameter, variability: tunable, unit: s, start: 0.1, min: 0,
     description: "T14/T24 (early or mid stance to swing flexion, a recovery transition of ours): tube force per body weight below t34_force for longer than this; 0 turns it off"}
  - {name: stance_flexion_gain, causality: parameter, variability: tunable, unit: N.m.s2/rad4, start: 500, min: 0,
     description: "States 1 and 2 add stance_flexion_gain * max(theta_k - stance_flexion_angle, 0)^2 to their damping (ours: a knee loaded far flexed, as after a landing on a flexed knee, is braked harder; 0 turns it off)"}
  - {name: stance_flexion_angle, causality: parameter, variability: tunable, unit: rad, start: 30 deg,
     description: "The knee angle above which states 1 and 2 add stance_flexion_gain"}
  - {name: damping_early_stance, causality: parameter, variability: tunable, unit: N.m.s2/rad2, start: 20, min: 0,
     description: "Damping command in state 1 (paper 10; [S] 20, the default: with 10 and k_k = 2 the stance knee flexes past 20 deg at 1.1 m/s)"}
  - {name: damping_mid_stance, causality: parameter, variability: tunable, unit: N.m.s2/rad2, start: 20, min: 0,
     description: "Damping command in state 2 (paper 10; [S] 20, the default, as state 1)"}
  - {name: damping_late_stance, causality: parameter, variability: tunable, unit: N.m.s2/rad2, start: 0, min: 0,
     description: Damping command in state 3}
  - {name: swing_flexion_gain, causality: parameter, variability: tunable, unit: N.m.s2/rad4, start: 50, min: 0,
     description: "State 4 command: swing_flexion_gain * max(theta_k - swing_flexion_angle, 0)^2"}
  - {name: swing_flexion_angle, causality: parameter, variability: tunable, unit: rad, start: 60 deg,
     description: Soft swing-flexion limit where state-4 damping starts}
  - {name: swing_extension_gain, causality: parameter, variability: tunable, unit: N.m.s2/rad4, start: 200, min: 0,
     description: "State 5 command: swing_extension_gain * max(swing_extension_angle - theta_k, 0)^2"}
  - {name: swing_extension_angle, causality: parameter, variability: tunable, unit: rad, start: 15 deg,
     description: Soft swing-extension limit where state-5 damping starts}

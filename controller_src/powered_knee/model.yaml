identifier: powered_knee
description: >-
  FSM-impedance controller of a powered knee (Driessen et al. 2023, Fig. 10): the five states of Fig. 6
  with per-state impedance laws commanding the motor current, saturated at +-current_max; positive
  current drives the knee into flexion. Sampled at 200 Hz.
co_simulation: {fixed_step: 0.005}
default_experiment: {start: 0, stop: 2, step: 0.005}
sources: [model.c, ../common/knee_signals.c]
variables:
  - {name: knee_angle, causality: input, unit: rad, start: 0,
     description: "Knee flexion angle theta_k = -q_knee (flexion positive), as sampled by the encoder"}
  - {name: tube_force, causality: input, unit: N, start: 0,
     description: "Axial force F_u in the prosthesis tube (compression positive)"}
  - {name: tube_moment, causality: input, unit: N.m, start: 0,
     description: "Sagittal moment M_u in the prosthesis tube"}
  - {name: motor_velocity, causality: input, unit: rad/s, start: 0,
     description: "Motor shaft velocity, positive in the knee-flexion direction"}
  - {name: knee_current_cmd, causality: output, unit: A,
     description: "Commanded motor current, positive = flexion torque, saturated at +-current_max"}
  - {name: state, type: Integer, causality: output,
     description: "FSM state: 1 early stance, 2 mid stance, 3 late stance, 4 swing flexion, 5 swing extension"}
  - {name: knee_velocity_estimate, causality: output, unit: rad/s,
     description: "Knee flexion velocity estimated from the sampled angle (filtered difference)"}
  - {name: initial_state, type: Integer, causality: parameter, variability: fixed, start: 1, min: 1, max: 5,
     description: FSM state at the start of the simulation}
  - {name: body_mass, causality: parameter, variability: tunable, unit: kg, start: 75, min: 1.0e-3,
     description: Body mass used to normalize the tube moment (N.m/kg)}
  - {name: angle_filter_frequency, causality: parameter, variability: tunable, unit: Hz, start: 15, min: 1.0e-3,
     description: Cut-off of the first-order low-pass on the sampled knee angle before differencing}
  - {name: velocity_filter_frequency, causality: parameter, variability: tunable, unit: Hz, start: 5, min: 1.0e-3,
     description: Cut-off of the first-order low-pass on the differenced knee angle}
  - {name: moment_filter_frequency, causality: parameter, variability: tunable, unit: Hz, start: 15, min: 1.0e-3,
     description: "Cut-off of the first-order pre-filter on the normalized tube moment; the moment thresholds (T12, T23, T34, T51) and the differencing use the filtered moment"}
  - {name: moment_rate_filter_frequency, causality: parameter, variability: tunable, unit: Hz, start: 5,
     min: 1.0e-3, description: Cut-off of the first-order low-pass on the differenced tube moment}
  - {name: current_max, causality: parameter, variability: tunable, unit: A, start: 6.4, min: 0,
     description: Saturation of the current command (I_max)}
  - {name: stance_reference_angle, causality: parameter, variability: tunable, unit: rad, start: 4 deg,
     description: "Equilibrium angle of the stance impedances (states 1, 2)"}
  - {name: k1, causality: parameter, variability: tunable, unit: A/rad, start: 0.15 A/deg,
     description: "State 1: I = -k1 (theta_k - stance_reference_angle)"}
  - {name: k2, causality: parameter, variability: tunable, unit: A/rad, start: 0.5 A/deg,
     description: "State 2: I = -k2 (theta_k - stance_reference_angle)"}
  - {name: c3, causality: parameter, variability: tunable, unit: A.s/rad, start: 0 A/rpm,
     description: "State 3: I = -c3 motor_velocity (0: the gear friction damps enough, paper 5.3.1)"}
  - {name: k4, causality: parameter, variability: tunable, unit: A/rad, start: 0.02 A/deg,
     description: "State 4: I = -k4 (theta_k - swing_flexion_target)"}
  - {name: swing_flexion_target, causality: parameter, variability: tunable, unit: rad, start: 65 deg,
     description: "Equilibrium angle of the swing-flexion impedance"}
  - {name: k5, causality: parameter, variability: tunable, unit: A/rad, start: 0.02 A/deg,
     description: "State 5: I = -k5 theta_k ..."}
  - {name: c_end, causality: parameter, variability: tunable, unit: A.s/rad, start: 0.01 A/rpm,
     description: "State 5: ... - c_end motor_velocity once theta_k < end_damping_angle"}
  - {name: end_damping_angle, causality: parameter, variability: tunable, unit: rad, start: 15 deg,
     description: Knee angle below which swing extension is damped (softens the end-stop impact)}
  - {name: extension_push_angle, causality: parameter, variability: tunable, unit: rad, start: 55 deg,
     description: "In swing (states 4, 5) I = -current_max above this angle, to overcome gear stiction"}
  - {name: t12_moment, causality: parameter, variability: tunable, unit: N.m/kg, start: 0.25,
     description: "T12 (early to mid stance): tube moment per body mass above this"}
  - {name: t23_moment, causality: parameter, variability: tunable, unit: N.m/kg, start: 0.75,
     description: "T23 (mid to late stance): tube moment per body mass above this"}
  - {name: t34_moment, causality: parameter, variability: tunable, unit: N.m/kg, start: 0.4,
     description: "T34 (late stance to swing flexion): tube moment per body mass below this ..."}
  - {name: t34_moment_rate, causality: parameter, variability: tunable, unit: N.m/(kg.s), start: -2,
     description: "T34: ... while its filtered rate is below this (unloading at push-off)"}
  - {name: t45_angle, causality: parameter, variability: tunable, unit: rad, start: 50 deg,
     description: "T45 (swing flexion to extension): knee angle above this ..."}
  - {name: t45_velocity, causality: parameter, variability: tunable, unit: rad/s, start: 0,
     description: "T45: ... and knee velocity estimate below this (flexion peak passed)"}
  - {name: t51_moment, causality: parameter, variability: tunable, unit: N.m/kg, start: -0.1,
     description: "T51 (swing extension to early stance): tube moment per body mass below this (heel load; -0.1 of the [S] list: -0.05 lies within the -0.01..-0.04 of free swing and fires on a toe scuff)"}

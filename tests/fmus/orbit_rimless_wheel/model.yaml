identifier: orbit_rimless_wheel
description: >-
  Rimless wheel (McGeer; Coleman) rolling down a slope: hub point mass on massless spokes, inverted-pendulum
  stance theta'' = (g/l) sin(theta), a plastic impact theta -> gamma - alpha, omega -> cos(2 alpha) omega when
  the next spoke touches the slope (theta = gamma + alpha). Ground truth for Poincare (orbit) analysis: the
  step map has a closed-form fixed point and multiplier (README.md). Model Exchange, and Co-Simulation with
  the generic CVODE driver fmu_common/me_cvode.c.
co_simulation: {}
model_exchange: {completed_integrator_step_not_needed: true, event_indicators_from_states: true}
default_experiment: {start: 0, stop: 40, step: 0.01, tolerance: 1.0e-10}
event_indicators: 1
sources: [model.c, ../../../fmu_common/me_cvode.c]
link:
- /usr/lib/x86_64-linux-gnu/libsundials_cvodes.a
- /usr/lib/x86_64-linux-gnu/libsundials_sunmatrixdense.a
- /usr/lib/x86_64-linux-gnu/libsundials_sunlinsoldense.a
- /usr/lib/x86_64-linux-gnu/libsundials_nvecserial.a
variables:
  - {name: g, type: Real, causality: parameter, variability: fixed, unit: m/s2, start: 9.81, min: 0, description: Gravity}
  - {name: l, type: Real, causality: parameter, variability: fixed, unit: m, start: 1.0, min: 1.0e-9, description: Spoke length (hub to foot)}
  - {name: alpha, type: Real, causality: parameter, variability: fixed, unit: rad, start: 0.4, min: 1.0e-9, max: 1.5707963267948966, description: "Half the angle between neighbouring spokes (pi / number of spokes)"}
  - {name: gamma, type: Real, causality: parameter, variability: fixed, unit: rad, start: 0.08, min: -1.5707963267948966, max: 1.5707963267948966, description: Slope angle (downhill in the walking direction)}
  - {name: m, type: Real, causality: parameter, variability: fixed, unit: kg, start: 1.0, min: 0, description: Hub mass (scales energy only)}
  - {name: rel_tol, type: Real, causality: parameter, variability: fixed, start: 1.0e-10, min: 0, description: "Co-Simulation: CVODE's relative tolerance (0: the experiment's)"}
  - {name: abs_tol, type: Real, causality: parameter, variability: fixed, start: 1.0e-10, min: 0, description: "Co-Simulation: CVODE's absolute tolerance (0: rel_tol)"}
  - {name: theta, type: Real, causality: output, unit: rad, start: -0.32, initial: exact, description: "Stance spoke angle from the vertical, positive in the walking direction (a state; unless set, gamma - alpha of the parameters in use: just after an impact)"}
  - {name: der(theta), type: Real, causality: local, unit: rad/s, derivative: theta, description: Derivative of theta}
  - {name: omega, type: Real, causality: output, unit: rad/s, start: 1.5, initial: exact, description: "Angular velocity d theta/dt (a state; start above the minimum, sqrt((2 g/l)(1 - cos(gamma - alpha))) = 0.998 rad/s by default, that carries the hub over the vertical)"}
  - {name: der(omega), type: Real, causality: local, unit: rad/s2, derivative: omega, description: Derivative of omega}
  - {name: energy, type: Real, causality: output, unit: J, description: "Mechanical energy relative to the stance foot: m (l^2 omega^2 / 2 + g l cos(theta))"}
  - {name: step_count, type: Integer, causality: output, variability: discrete, start: 0, initial: exact, description: Number of impacts (steps) so far}
  - {name: last_impact, type: Real, causality: output, variability: discrete, unit: s, start: -1, initial: exact, description: "Time of the last impact (-1: none yet)"}
  - {name: omega_after_impact, type: Real, causality: output, variability: discrete, unit: rad/s, start: 0, initial: exact, description: "omega just after the last impact (the Poincare section's coordinate; 0: no impact yet)"}

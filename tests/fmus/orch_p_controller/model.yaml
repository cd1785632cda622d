identifier: orch_p_controller
description: Proportional controller u = K*(r - y), computed in doStep from the input at the start of the step
co_simulation: {fixed_step: 0.005}
default_experiment: {start: 0, stop: 1, step: 0.005}
sources: [model.c]
variables:
  - {name: y, type: Real, causality: input, unit: m, start: 0, description: Measurement}
  - {name: K, type: Real, causality: parameter, variability: tunable, unit: N/m, start: 4.0, description: Gain}
  - {name: r, type: Real, causality: parameter, variability: tunable, unit: m, start: 0.5, description: Reference}
  - {name: u, type: Real, causality: output, unit: N, start: 0, initial: exact, description: Command}
  - {name: steps, type: Integer, causality: output, variability: discrete, start: 0, initial: exact, description: Number of doStep calls}

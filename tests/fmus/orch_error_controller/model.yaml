identifier: orch_error_controller
description: Proportional controller that fails (fmi2Error or fmi2Discard) once t reaches fail_time
co_simulation: {fixed_step: 0.005}
default_experiment: {start: 0, stop: 1, step: 0.005}
sources: [model.c]
variables:
  - {name: y, type: Real, causality: input, unit: m, start: 0, description: Measurement}
  - {name: K, type: Real, causality: parameter, variability: tunable, unit: N/m, start: 4.0, description: Gain}
  - {name: fail_time, type: Real, causality: parameter, variability: fixed, unit: s, start: 0.1, description: Time from which doStep fails}
  - {name: fail_status, type: Integer, causality: parameter, variability: fixed, start: 3, min: 2, max: 3, description: "Status returned: 2 discard, 3 error"}
  - {name: u, type: Real, causality: output, unit: N, start: 0, initial: exact, description: Command}

identifier: glue_oscillator
description: >-
  Toolchain test FMU (Model Exchange): x'' = -omega^2 x, counting the zero crossings of x (state
  events) and switching a flag at a time event.
model_exchange: {completed_integrator_step_not_needed: true}
default_experiment: {start: 0, stop: 10, tolerance: 1.0e-10}
event_indicators: 1
variables:
  - {name: x, causality: output, start: 1, initial: exact, description: Position (a state)}
  - {name: v, causality: output, start: 0, initial: exact, description: Velocity (a state)}
  - {name: der(x), causality: local, derivative: x, description: dx/dt}
  - {name: der(v), causality: local, derivative: v, description: dv/dt}
  - {name: omega, causality: parameter, variability: tunable, unit: rad/s, start: 1, min: 0, description: Angular frequency}
  - {name: switch_time, causality: parameter, unit: s, start: 0.5, description: Time of the time event}
  - {name: crossings, type: Integer, causality: output, description: Zero crossings of x so far}
  - {name: switched, type: Boolean, causality: output, description: True after switch_time}

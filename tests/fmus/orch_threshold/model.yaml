identifier: orch_threshold
description: Event indicator z = u - level on an input; a Boolean input armed; one step event
model_exchange: {}
default_experiment: {start: 0, stop: 1, step: 0.005}
event_indicators: 1
sources: [model.c]
variables:
  - {name: u, type: Real, causality: input, start: 0, description: Input compared with level}
  - {name: armed, type: Boolean, causality: input, start: false, description: Crossings count only while armed}
  - {name: level, type: Real, causality: parameter, variability: fixed, start: 0.5, description: Threshold}
  - {name: above, type: Boolean, causality: output, variability: discrete, start: false, initial: exact, description: u > level (updated at events)}
  - {name: crossings, type: Integer, causality: output, variability: discrete, start: 0, initial: exact, description: Number of crossings while armed}
  - {name: last_crossing, type: Real, causality: output, variability: discrete, unit: s, start: -1, initial: exact, description: Time of the last crossing}
  - {name: armed_at, type: Real, causality: output, variability: discrete, unit: s, start: -1, initial: exact, description: Event time at which armed last changed}
  - {name: step_event_after, type: Real, causality: parameter, variability: fixed, unit: s, start: 1.0e300, description: "completedIntegratorStep asks for an event at its first call from this time on"}
  - {name: step_event_time, type: Real, causality: output, variability: discrete, unit: s, start: -1, initial: exact, description: Time of the step event}
  - {name: x, type: Real, causality: output, start: 0, initial: exact, description: Clock state xdot = 1}
  - {name: der(x), type: Real, causality: local, derivative: x, description: Derivative of x}

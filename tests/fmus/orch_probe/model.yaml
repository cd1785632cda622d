identifier: orch_probe
description: Ports of several types and units, fixed step 0.01 s, for the orchestrator wiring tests
co_simulation: {fixed_step: 0.01}
default_experiment: {start: 0, stop: 1, step: 0.01}
sources: [model.c]
variables:
  - {name: in_rad, type: Real, causality: input, unit: rad, start: 0, description: An angle}
  - {name: in_energy, type: Real, causality: input, unit: J, start: 0, description: An energy (same base units as N.m)}
  - {name: in_int, type: Integer, causality: input, start: 0, description: An Integer input}
  - {name: in_bool, type: Boolean, causality: input, start: false, description: A Boolean input}
  - {name: gain, type: Real, causality: parameter, variability: fixed, start: 1, description: A parameter}
  - {name: out_bool, type: Boolean, causality: output, variability: discrete, start: false, initial: exact, description: A Boolean output}
  - {name: out_int, type: Integer, causality: output, variability: discrete, start: 0, initial: exact, description: An Integer output}
  - {name: steps, type: Integer, causality: output, variability: discrete, start: 0, initial: exact, description: Number of doStep calls}
  - {name: out_torque, type: Real, causality: output, unit: N.m, start: 0, initial: exact, description: A torque}

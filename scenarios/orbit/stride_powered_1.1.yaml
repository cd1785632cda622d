# The periodic orbit of steady walking at a constant 1.1 m/s with the powered knee (python -m orchestrator
# orbit): as stride_damping_1.1.yaml, but knee.device 2 (DC motor, gear and series spring, current-commanded)
# under powered_knee.fmu, as scenarios/walk_powered.yaml and walk_40s_powered.yaml (12-bit encoder, 200 Hz).
# A second scenario rather than `--controller knee=fmus/powered_knee.fmu` on the damping one: the swap keeps
# knee.device 1, whose damper then gets no command (the powered controller drives knee_current_cmd, which the
# damper ignores), and that walk falls at 3.4 s; and the map needs the drive train's two states, which the
# damper's map must not list.
# The three limits stated in stride_damping_1.1.yaml hold here too (discrete human-controller states not in
# the map; jumps from the sampled controller and the encoder; the trunk block taking the removed singular
# value), and the jumps are larger: the crossings of walked strides spread by about 2e-2 (the rotor speed at
# the strike), the sweep's spectral radius ranges 0.35..0.61 and one-sided differences at 1e-4 give 0.07
# and 0.59 where the central one gives 0.35; settle 36, 40, 44, 48 give 0.41, 0.35, 0.72, 0.40 (all stable,
# approximate). Take the multipliers as "well inside the unit circle", not to two digits.
name: stride_powered_1.1
description: Poincaré map of a stride (residual heel strike to residual heel strike) at 1.1 m/s, powered knee under powered_knee.fmu, 12-bit encoder
plant:
  fmu: ../../fmus/plant.fmu
  interface: model_exchange   # the orbit analysis sets continuous states: Model Exchange only
  relative_tolerance: 1.0e-8  # as stride_damping_1.1.yaml: finite differences at 1e-4 need the integration well below
  parameters:
    knee.device: 2       # powered knee (motor, gear, current-controlled)
    init.mode: 1         # standing at rest in static equilibrium
controllers:
  knee:
    fmu: ../../fmus/powered_knee.fmu
    parameters:
      body_mass: 75
sensors:
  knee_angle:
    - {type: quantize, counts_per_rev: 4096}
intent:
  walk:
    - {at: 0.0, value: false}
    - {at: 1.0, value: true}   # and never false again: no stop step
  speed_cmd:
    - {at: 0.0, value: 1.1}    # constant from the start
stop_time: 25.0
seed: 1
orbit:
  # The residual heel strike: human_state becomes 124 (residual ReStepCycle, intact DoSupport); see
  # stride_damping_1.1.yaml. Every strike of a 60-stride walk of this scenario is 122 -> 124.
  section: {output: human_state, equals: 124}
  states:
    # the states of stride_damping_1.1.yaml (the reasons per state there) ...
    - q.knee        # (the first four are orbit.png's phase portraits)
    - q.hip
    - q.ankle
    - q.trunk_y
    - q.trunk_rot
    - qd.knee
    - qd.hip
    - qd.ankle
    - qd.trunk_x
    - qd.trunk_y
    - qd.trunk_rot
    - contact.heel.deformation
    - contact.ball.deformation
    - human.trunk_ref
    - human.trunk_ref_rate
    - human.hip_ref
    - human.hip_ref_rate
    # ... and the drive train, which moves with knee.device 2: the gear output angle is tied to the knee
    # angle through the series spring (deflection gear_angle - theta_k), so it returns with the knee; the rotor
    # speed returns with it
    - gear_angle
    - motor_velocity
    # excluded as for the damper: q.trunk_x (travel), the locked socket and tube joints, the fall points'
    # deformations, the energy accumulators (energy.motor_work, energy.joule, ... grow every stride)
  period: 1                # one crossing per stride
  constraints: 1           # the strike's own condition, heel normal force = human.strike_force; no state is reset
  settle: 40               # strides from the start
  max_period_time: 3.0     # a stride takes about 1.17 s
  tolerance: 1.0e-9
  max_iterations: 20
  perturbation: 1.0e-4
  basin_periods: 30

# The periodic orbit of steady walking at a constant 1.1 m/s with the powered knee (python -m orchestrator
# orbit): as stride_damping_1.1.yaml, but knee.device 2 (DC motor, gear and series spring, current-commanded)
# under powered_knee.fmu, as scenarios/walk_powered.yaml and walk_40s_powered.yaml (12-bit encoder, 200 Hz).
# A second scenario rather than `--controller knee=fmus/powered_knee.fmu` on the damping one: the swap keeps
# knee.device 1, whose damper then gets no command (the powered controller drives knee_current_cmd, which the
# damper ignores), and that walk falls at 3.4 s; and the map needs the drive train's two states, which the
# damper's map must not list.
# As there, the human controller's per-stride values are in the map (K_thrust, the stride estimate, the intact
# foot and the last residual heel strike relative to the trunk), and with them the walk's slow adaptation
# loop: spectral radius 0.70..0.78 (settle and sweep below); a plain walk of this scenario for 80 s settles at
# 0.69..0.81 per stride (the log-linear decay over strides 5..18: stride estimate 0.69, K_thrust 0.81, strike
# offset 0.64, forward speed 0.74), K_thrust swinging about its final value with a period of 7 to 8 strides, as
# the complex pair 0.51 +- 0.55j (47 degrees a stride) says. (Before these were states: 0.35, the continuous
# block alone.)
# The two limits stated in stride_damping_1.1.yaml hold here too (jumps from the sampled controller and the
# encoder; the trunk block taking a removed singular value), and the jumps are larger: the crossings of walked
# strides spread by about 2e-2 (the rotor speed at the strike), and the map stays rough without the encoder
# (at 1e-4: 0.78, sweep 0.76..0.94). Take the multipliers as "inside the unit circle, at 0.7..0.8", not to two
# digits.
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
    # ... and, as there, what the human controller carries from stride to stride:
    - human.thrust_gain        # K_thrust (eq. 2), updated at every residual heel strike
    - human.stride_estimate    # x_cyc, updated at every strike; sets t_cyc, the templates, the SLIP
    - human.intact_foot_offset # the intact SLIP foot relative to the trunk, set at the intact touchdown
    - human.strike_offset      # the last residual heel strike relative to the trunk, reset AT the section
    # (human.accelerate_force: excluded, 0 at a constant intended speed, as there)
    # excluded as for the damper: q.trunk_x (travel), the locked socket and tube joints, the fall points'
    # deformations, the energy accumulators (energy.motor_work, energy.joule, ... grow every stride)
  period: 1                # one crossing per stride
  constraints: 2           # the strike's own condition, heel normal force = human.strike_force; and
                           # human.strike_offset, reset at the strike to the heel's x relative to the trunk's
  settle: 48               # strides from the start: settle 36, 40, 44, 48 give 0.70, 0.78, 0.70, 0.75 (all
                           # stable, approximate; 40 with a caution: 1.16 at 0.1x the step)
  max_period_time: 3.0     # a stride takes about 1.17 s
  tolerance: 1.0e-9
  max_iterations: 20
  perturbation: 3.0e-3     # as stride_damping_1.1.yaml (the sweep: 0.81..0.84 at 3e-2, 0.70..0.78 at 3e-3,
                           # 0.68..1.16 at 3e-4; 1e-2 gives 0.76, 1e-4 0.82 with a caution)
  basin_periods: 30

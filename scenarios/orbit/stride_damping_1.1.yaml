# The periodic orbit of steady walking at a constant 1.1 m/s under damping_knee.fmu (python -m orchestrator
# orbit): the Poincaré map from one residual (prosthetic) heel strike to the next, its fixed point, its
# multipliers and the stability verdict. Plant, knee and sensors as in scenarios/validation/steady.yaml (and
# walk_40s_damping.yaml's first 9 s): the person stands, starts walking at 1 s at speed_cmd 1.1 m/s and never
# changes it or stops (the analysis walks past stop_time as far as it needs).
#
# The map perturbs the plant's continuous states, and what the human controller carries from stride to stride
# is among them (docs/plant.md, The human controller's states): the thrust gain K_thrust (eq. 2) and the stride
# estimate x_cyc (human.stride_adaptation 0.3), which adapt at every residual heel strike, and the two floor
# points, the intact foot and the last residual heel strike, relative to the trunk. So the map has the walk's
# slow adaptation loop: spectral radius 0.86..0.90 (settle and sweep below), and 0.847 with the encoder removed
# (then the map is smooth: the sweep gives 0.839..0.850 from 1e-2 down to 1e-6, Newton converges to 1.4e-6); a
# plain walk of this scenario for 80 s settles at 0.84..0.88 per stride (the log-linear decay of each state's
# distance from its final value over strides 5..18: stride estimate 0.84, K_thrust 0.88, strike offset 0.86,
# forward speed 0.87). (Before these were states, the analysis saw the fast continuous block alone: 0.34.) The
# knee controller's filters ride along unperturbed (a Co-Simulation FMU's state).
# Read the result with two limits in mind (measured when this file was written):
# - The 200 Hz knee controller and the 12-bit encoder make the map jump where a transition moves to another
#   sample or the encoder to another count: Newton stalls at a residual between 1e-5 and 3e-3 (scaled, by the
#   grid phase where it ends) and the verdict is approximate; crossings of walked strides spread by 4e-3..9e-3.
#   With the slow mode near 0.85, a jump inside a finite difference at 1e-4 or below moves the spectral radius
#   anywhere from 0.7 to 1.9 (the 12-bit encoder's jumps: without the encoder the sweep is flat), hence the
#   perturbation of 3e-3 (see perturbation). Read the perturbation sweep: a difference that straddles a jump
#   gives an outlier.
# - The trunk block (q.trunk_rot, qd.trunk_rot, human.trunk_ref, human.trunk_ref_rate) is autonomous and
#   contracts to about 1e-9 per stride (the inverse joint's tracking, (1 + 20 T) e^(-20 T)): the reduction's
#   smallest singular value is that block's, not the heel strike's, so the strike's normal stays in the
#   reduced map as a multiplier of 1e-8..1e-6 (its singular value, ~1e-8 relative, is set by the event
#   location in the finite differences). The spectral radius does not depend on it.
name: stride_damping_1.1
description: Poincaré map of a stride (residual heel strike to residual heel strike) at 1.1 m/s, damping_knee.fmu, 12-bit encoder
plant:
  fmu: ../../fmus/plant.fmu
  interface: model_exchange   # the orbit analysis sets continuous states: Model Exchange only
  relative_tolerance: 1.0e-8  # at 1e-6 the integration error (~1e-5 per stride) swamps the finite differences
                              # below a perturbation of 1e-4 (with the continuous block alone the sweep's spectral
                              # radius grew to 8.6 at 1e-6); at 1e-8 the integration is below the encoder's jumps:
                              # without the encoder the sweep is flat (0.839..0.850 from 1e-2 down to 1e-6), and
                              # with it 1e-9 is as rough as 1e-8 (0.84, 1.96, 0.90, 1.17, 1.16 at 1e-2 ... 1e-6)
  parameters:
    knee.device: 1       # variable damper
    init.mode: 1         # standing at rest in static equilibrium
controllers:
  knee:
    fmu: ../../fmus/damping_knee.fmu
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
  # The residual heel strike: human_state (100 + 10 r + i) becomes 124 = residual ReStepCycle (2), intact
  # DoSupport (4). plant_src/human_walk.c human_walk_event: the strike (heel force >= human.strike_force after
  # the foot has cleared human.foot_clearance) keeps residual = ReStepCycle and turns intact HeStance into
  # DoSupport; 124 is entered only there (cycle: 122 -> 124 -> 121 -> 122; the first strike after the start
  # is 112 -> 124). A strike while the intact leg swings would stay 121 and not be seen: it does not occur on
  # this gait (every strike of an 80 s walk is 122 -> 124), and a map evaluation without one ends in
  # "no crossing" rather than a wrong crossing.
  section: {output: human_state, equals: 124}
  states:
    # (the first four are orbit.png's phase portraits: orbit.states order)
    - q.knee                # the prosthetic knee
    - q.hip
    - q.ankle
    - q.trunk_y             # trunk (hip) height
    # q.trunk_x (trunk travel): excluded, grows by one stride length per stride (translation invariance).
    - q.trunk_rot           # trunk angle: an inverse-dynamics joint, but its q, qd are states that track the
                            # reference (qdd = reference acc. + 400 e + 40 e_dot): periodic (held at the
                            # walking lean, -4 deg, on the orbit; see the second limit above)
    # q.socket_y, q.socket_rot: excluded, locked (socket.enabled false): q = qd = 0 always, derivative 0, the
    # model reads 0 instead of the state (plant.c): a perturbation would ride along untouched (multiplier 1)
    # q.tube_y, q.tube_rot: excluded, locked tube-sensor joints (as the socket's)
    - qd.knee
    - qd.hip
    - qd.ankle
    - qd.trunk_x            # forward speed: periodic (it returns, unlike the position)
    - qd.trunk_y
    - qd.trunk_rot
    # qd.socket_y, qd.socket_rot, qd.tube_y, qd.tube_rot: excluded, locked (as above)
    - contact.heel.deformation   # tangential ground deformation at the heel: a relative displacement (u' = x'
    - contact.ball.deformation   # in stick, relaxes as u' = -(K/D) u, K/D = 10/s, in the air): periodic, and
                                 # not relaxed to zero at the strike (about 0.4 s of swing: e^-4)
    # contact.ankle/knee/hip/trunk_top.deformation: excluded, the fall points never touch the ground on the
    # orbit; their deformations stay exactly 0 and act on nothing (no force out of contact): each would only
    # add a decoupled multiplier e^(-10 T) ~ 1e-5
    # gear_angle, motor_velocity: excluded, the powered drive train is not used by the damper (knee.device
    # 1): derivatives 0, a perturbation would stay (multiplier 1)
    # energy.* (15 accumulators): excluded, integrals of powers that grow every stride and act on nothing
    - human.trunk_ref        # the human controller's eq. 1 reference filters: periodic (the hip template
    - human.trunk_ref_rate   # restarts at every residual heel strike; the trunk reference is constant)
    - human.hip_ref
    - human.hip_ref_rate
    # what the human controller carries from stride to stride (derivative 0, or -qd.trunk_x for a floor point):
    - human.thrust_gain        # K_thrust: updated at every residual heel strike from the stride just ended (eq. 2)
    - human.stride_estimate    # x_cyc: updated at every strike by 0.3 of the stride; sets t_cyc = x_cyc / v, the
                               # template length, the filter delay and the SLIP's stiffness and damping
    - human.intact_foot_offset # the intact SLIP foot relative to the trunk: set at the intact touchdown (before
                               # the section) and still in stance (double support) at it
    - human.strike_offset      # the last residual heel strike relative to the trunk: reset AT the section to the
                               # heel's x minus the trunk's (a function of q there: a constraint, below)
    # human.accelerate_force: excluded, reset at every strike to a function of the intended speeds (over the
    # stride estimate), 0 at this constant speed whatever the state: listed, it would only add a zero row (one
    # more constraint)
  period: 1                # one crossing per stride
  constraints: 2           # the strike's own condition: heel normal force(q, qd) = human.strike_force; and
                           # human.strike_offset, reset at the strike to the heel's x relative to the trunk's,
                           # a function of q. The strike's other resets are no constraints: K_thrust and x_cyc
                           # take values from the stride before the section, which no listed state holds
                           # after it (removed singular values ~1e-15, the reset's, and ~1e-10)
  settle: 44               # strides from the start (k_thrust and the stride estimate settle over ~25 strides).
                           # The grid phase at the settled crossing decides where Newton ends, and with it
                           # whether a finite difference straddles a jump (first limit above): settle 36, 40,
                           # 44 and 48 give 0.877, 0.895, 0.875, 0.864 (sweeps at 3e-2: 0.79 each; at 3e-4:
                           # 0.84..1.9)
  max_period_time: 3.0     # a stride takes about 1.15 s
  tolerance: 1.0e-9
  max_iterations: 20
  perturbation: 3.0e-3     # large against the encoder's jumps, small against the map's curvature: the
                           # sweep gives 0.79 at 3e-2, 0.86..0.90 at 3e-3, 0.72..1.9 at 3e-4 and 3e-5 (at
                           # 1e-4, the setting before the adaptation loop was in the map: 0.99 and a caution;
                           # 1e-2 gives 0.84 with a caution: 10x that step falls)
  basin_periods: 30

# The periodic orbit of steady walking at a constant 1.1 m/s under damping_knee.fmu (python -m orchestrator
# orbit): the Poincaré map from one residual (prosthetic) heel strike to the next, its fixed point, its
# multipliers and the stability verdict. Plant, knee and sensors as in scenarios/validation/steady.yaml (and
# walk_40s_damping.yaml's first 9 s): the person stands, starts walking at 1 s at speed_cmd 1.1 m/s and never
# changes it or stops (the analysis walks past stop_time as far as it needs).
#
# Read the result with three limits in mind (measured when this file was written):
# - The map perturbs continuous states only. The human controller's discrete states that adapt at every
#   residual heel strike (K_thrust, eq. 2; the stride estimate x_cyc with human.stride_adaptation 0.3, and from
#   it t_cyc, the SLIP stiffness and the template length) ride along unperturbed, and so do the knee
#   controller's filters. The multipliers are those of the continuous block alone (spectral radius 0.31..0.36);
#   the walk itself settles from the start at about 0.85 per stride, a mode of those discrete states that
#   this analysis cannot see (with human.thrust.adaptation 0 and human.stride_adaptation 0 it settles within
#   two strides, as the continuous block's 0.40 says).
# - The 200 Hz knee controller and the 12-bit encoder make the map jump where a transition moves to another
#   sample or the encoder to another count: Newton stalls at a residual between 1e-5 and 3e-3 (scaled, by the
#   grid phase where it ends) and the verdict is approximate; crossings of walked strides spread by 4e-3..9e-3.
#   Read the perturbation sweep: a finite difference that straddles a jump gives an outlier (see settle).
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
                              # below a perturbation of 1e-4: the step-size sweep's spectral radius grows to 8.6
                              # at 1e-6; at 1e-8 it stays within 0.33..0.46 from 1e-2 down to 1e-6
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
                            # walking lean, -4 deg, on the orbit; see the third limit above)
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
  period: 1                # one crossing per stride
  constraints: 1           # the strike's own condition: heel normal force(q, qd) = human.strike_force; the
                           # plant resets no continuous state at the strike (plant_human_update changes
                           # only the human controller's discrete state)
  settle: 44               # strides from the start (k_thrust and the stride estimate adapt over ~25 strides).
                           # The grid phase at the settled crossing decides where Newton ends, and with it
                           # whether a finite difference straddles a jump (second limit above): settle 36, 44
                           # and 48 give 0.34, 0.34, 0.34 with sweeps within 0.26..0.61; settle 40 ends next
                           # to a jump and gives "unstable", 2.02 (sweep 0.37, 0.35, 2.0, 8.6, 32)
  max_period_time: 3.0     # a stride takes about 1.15 s
  tolerance: 1.0e-9
  max_iterations: 20
  perturbation: 1.0e-4
  basin_periods: 30

# The healthy biped of Sinnet, Zhao & Ames (2011), section III, subject 4: one domain, the human functions of
# Table I tracked by feedback linearization on all four joints. Starts from the paper's fixed point H4
# (Fig. 5a, read as a post-impact state: docs/biped.md) and walks 40 s (at least 50 steps).
name: biped_healthy_s4
description: healthy biped, subject 4, from the fixed point H4 of Fig. 5(a)
plant:
  fmu: ../../fmus/biped.fmu
  interface: model_exchange
  relative_tolerance: 1.0e-8
  parameters:
    subject: 4
    prosthesis.enabled: false
    # the initial state: Fig. 5(a), H4
    q0: -0.326
    q_stk: 0.014
    q_hip: -2.611
    q_swk: -0.182
    qd0: 1.093
    qd_stk: 0.001
    qd_hip: -0.519
    qd_swk: -0.164
step: 0.005  # the recording grid (no controller)
stop_time: 40.0
seed: 1
# the orbit analysis (python -m orchestrator orbit; docs/orbit.md): the Poincaré section just after an impact
orbit:
  section: {output: step_count}
  states: [q0, q_stk, q_hip, q_swk, qd0, qd_stk, qd_hip, qd_swk, phase_origin]
  period: 1                  # one step
  constraints: 2             # the swing foot on the ground, and phase_origin set from the configuration
  settle: 10
  perturbation: 1.0e-4

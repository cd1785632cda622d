# The healthy biped of Sinnet, Zhao & Ames (2011), section III, subject 3: one domain, the human functions of
# Table I tracked by feedback linearization on all four joints. Starts from the paper's fixed point H3
# (Fig. 5a, read as a post-impact state: docs/biped.md) and walks 40 s (at least 50 steps).
name: biped_healthy_s3
description: healthy biped, subject 3, from the fixed point H3 of Fig. 5(a)
plant:
  fmu: ../../fmus/biped.fmu
  interface: model_exchange
  relative_tolerance: 1.0e-8
  parameters:
    subject: 3
    prosthesis.enabled: false
    # the initial state: Fig. 5(a), H3
    q0: -0.343
    q_stk: -0.153
    q_hip: -2.362
    q_swk: -0.264
    qd0: 17.388
    qd_stk: -23.598
    qd_hip: 5.925
    qd_swk: -3.221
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

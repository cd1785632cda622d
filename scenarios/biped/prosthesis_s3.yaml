# The biped with a transfemoral prosthesis of Sinnet, Zhao & Ames (2011), section IV, subject 3: two domains,
# HU (standing on the human leg: the human actuates q0, q_stk, q_hip) and PR (standing on the prosthesis:
# the human actuates q_hip, q_swk; the prosthetic ankle is free). The prosthetic knee is driven by
# pd_knee.fmu at 200 Hz (the PD law of section IV on the knee functions of Table I). Starts from the
# paper's fixed point P3 (Fig. 5a) and walks 40 s.
name: biped_prosthesis_s3
description: biped with a transfemoral prosthesis under pd_knee.fmu, subject 3, from the fixed point P3 of Fig. 5(a)
plant:
  fmu: ../../fmus/biped.fmu
  interface: model_exchange
  relative_tolerance: 1.0e-8
  parameters:
    subject: 3
    prosthesis.enabled: true
    prosthesis.control: 1      # the knee torque comes from the controller FMU
    # the initial state: Fig. 5(a), P3
    q0: -0.305
    q_stk: -0.174
    q_hip: -2.49
    q_swk: -0.387
    qd0: 21.433
    qd_stk: -29.016
    qd_hip: 8.603
    qd_swk: -0.852
controllers:
  knee:
    fmu: ../../fmus/pd_knee.fmu
    parameters:
      subject: 3
      kp_hu: 300
      kd_hu: 30
      kp_pr: 1000
      kd_pr: 30
stop_time: 40.0
seed: 1
# the orbit analysis (python -m orchestrator orbit; docs/orbit.md): the Poincaré section just after an impact
orbit:
  section: {output: step_count}
  states: [q0, q_stk, q_hip, q_swk, qd0, qd_stk, qd_hip, qd_swk, phase_origin]
  period: 2                  # two steps: HU then PR
  constraints: 2             # the swing foot on the ground, and phase_origin set from the configuration
  settle: 10
  perturbation: 1.0e-4

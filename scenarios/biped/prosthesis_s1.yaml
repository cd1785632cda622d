# The biped with a transfemoral prosthesis of Sinnet, Zhao & Ames (2011), section IV, subject 1: two domains,
# HU (standing on the human leg: the human actuates q0, q_stk, q_hip) and PR (standing on the prosthesis:
# the human actuates q_hip, q_swk; the prosthetic ankle is free). The prosthetic knee is driven by
# pd_knee.fmu at 200 Hz (the PD law of section IV on the knee functions of Table I). Starts from the
# paper's fixed point P1 (Fig. 5a) and walks 40 s.
name: biped_prosthesis_s1
description: biped with a transfemoral prosthesis under pd_knee.fmu, subject 1, from the fixed point P1 of Fig. 5(a)
plant:
  fmu: ../../fmus/biped.fmu
  interface: model_exchange
  relative_tolerance: 1.0e-8
  parameters:
    subject: 1
    prosthesis.enabled: true
    prosthesis.control: 1      # the knee torque comes from the controller FMU
    # the initial state: Fig. 5(a), P1
    q0: -0.388
    q_stk: 0.011
    q_hip: -2.521
    q_swk: -0.249
    qd0: 2.597
    qd_stk: -1.854
    qd_hip: -0.806
    qd_swk: -1.344
controllers:
  knee:
    fmu: ../../fmus/pd_knee.fmu
    parameters:
      subject: 1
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

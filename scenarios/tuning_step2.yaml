# Tuning procedure step 2 (section 5.1, Fig. 7 bottom left): the damper knee's basic friction and
# spring, but no controller output (every damping command 0). The paper: no fall, but impacts at the
# extension end stop at the end of every swing.
name: tuning_step2
plant:
  fmu: ../fmus/plant.fmu
  interface: model_exchange
  relative_tolerance: 1.0e-6
  parameters:
    knee.device: 1
    init.mode: 1
controllers:
  knee:
    fmu: ../fmus/damping_knee.fmu
    parameters: {damping_early_stance: 0, damping_mid_stance: 0, damping_late_stance: 0,
                 swing_flexion_gain: 0, swing_extension_gain: 0}
sensors:
  knee_angle:
    - {type: quantize, counts_per_rev: 4096}
intent:
  walk:
    - {at: 0.0, value: false}
    - {at: 1.0, value: true}
  speed_cmd:
    - {at: 0.0, value: 1.1}
stop_time: 20.0
seed: 1

# Tuning procedure step 3 (section 5.1, Fig. 7 bottom right): the full damping_knee.fmu with its soft
# swing limits (states 4 and 5). The paper: no more end-stop impacts.
name: tuning_step3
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

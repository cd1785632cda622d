name: walk_powered
description: powered knee (knee.device 2, powered_knee.fmu) walking from standstill at 1.1 m/s for 15 s (paper 5.3.1, Fig. 12), 12-bit knee encoder
plant:
  fmu: ../fmus/plant.fmu
  interface: model_exchange
  relative_tolerance: 1.0e-6
  parameters:
    knee.device: 2
    init.mode: 1
controllers:
  knee:
    fmu: ../fmus/powered_knee.fmu
sensors:
  knee_angle:
    - {type: quantize, counts_per_rev: 4096}
intent:
  walk:
    - {at: 0.0, value: false}
    - {at: 1.0, value: true}
  speed_cmd:
    - {at: 0.0, value: 1.1}
stop_time: 15.0

# Steady walking at one constant intended speed under damping_knee.fmu with a 12-bit encoder: the
# person stands, starts walking at 1 s and keeps the same speed_cmd for 24 s. The validation runs it
# at 0.8..1.4 m/s (--set 'intent.speed_cmd=[{at: 0.0, value: V}]') and, at 1.1 m/s, with other
# sensor chains (encoder resolution, tube-sensor noise, delay).
name: steady
description: steady walking at one intended speed (default 1.1 m/s) for 24 s under damping_knee.fmu, 12-bit encoder
plant:
  fmu: ../../fmus/plant.fmu
  interface: model_exchange
  relative_tolerance: 1.0e-6
  parameters:
    knee.device: 1
    init.mode: 1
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
    - {at: 1.0, value: true}
  speed_cmd:
    - {at: 0.0, value: 1.1}
stop_time: 25.0
seed: 1

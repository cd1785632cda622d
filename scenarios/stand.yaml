# The plant standing for 10 s under the variable-damping knee controller (fmus/damping_knee.fmu), the knee
# angle read through a 12-bit encoder (2^12 counts/rev). Plant and controller ports of the same name are
# connected automatically (knee_angle, tube_force, tube_moment -> controller; knee_damping_cmd -> plant).
# Swap the controller with:
#   python -m orchestrator run scenarios/stand.yaml --controller knee=fmus/powered_knee.fmu \
#       --set plant.parameters.knee.device=2
name: stand
description: Standing for 10 s under damping_knee.fmu with a 12-bit knee encoder
plant:
  fmu: ../fmus/plant.fmu
  interface: model_exchange
  relative_tolerance: 1.0e-6
  parameters:
    knee.device: 1       # variable damper
    init.mode: 1         # standing at rest in static equilibrium
controllers:
  knee:
    fmu: ../fmus/damping_knee.fmu
    parameters:
      body_mass: 75
sensors:
  knee_angle:
    - {type: quantize, counts_per_rev: 4096}
intent:
  walk:
    - {at: 0.0, value: false}
  speed_cmd:
    - {at: 0.0, value: 1.1}
stop_time: 10.0
seed: 1

# Tuning procedure step 1 (section 5.1, Fig. 7 top): no actuator at all, the knee a free joint with
# its end stops only. The paper: the model falls after several steps.
name: tuning_step1
plant:
  fmu: ../fmus/plant.fmu
  interface: model_exchange
  relative_tolerance: 1.0e-6
  parameters:
    knee.device: 0
    init.mode: 1
controllers: {}        # nothing commands the knee
step: 0.005
intent:
  walk:
    - {at: 0.0, value: false}
    - {at: 1.0, value: true}
  speed_cmd:
    - {at: 0.0, value: 1.1}
stop_time: 20.0
seed: 1

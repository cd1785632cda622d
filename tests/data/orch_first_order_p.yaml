# First-order ME plant xdot = -a x + b u under a CS proportional controller u = K (r - y), h = 5 ms.
name: first_order_p
plant:
  fmu: ../../build/test_fmus/orch_first_order.fmu
  interface: model_exchange
  relative_tolerance: 1.0e-12
  parameters: {a: 2.0, b: 3.0}
controllers:
  ctrl:
    fmu: ../../build/test_fmus/orch_p_controller.fmu
    parameters: {K: 4.0, r: 0.5}
connections:
  - {from: plant.x, to: ctrl.y}
  - {from: ctrl.u, to: plant.u}
stop_time: 1.0
report: false

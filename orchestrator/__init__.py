"""FMI 2.0 co-simulation of a human-prosthesis plant with swappable controller FMUs.

Modules, one job each:
  scenario   YAML scenarios: load, validate, overrides, the resolved scenario
  fmu        safe FMU extraction, model description, ports, instantiation
  fmu_check  whether an FMU's binary loads, exports its functions and instantiates (in a child process)
  units      unit parsing and conversion factors for the wiring checks
  wiring     connection, type, unit and step-size checks
  sensors    the per-signal sensor chains
  intent     human-intent schedules (walk, speed_cmd)
  plant      the plant as Model Exchange (CVODE + events) or Co-Simulation
  master     the co-simulation loop
  csloop     the same loop in C for a Co-Simulation plant (csloop.c)
  rows       the row plan: where each recorded column comes from; the row of a communication point
  fmi        direct FMI calls on buffers built once (readers, writers, input setters)
  batch      several FMI calls or row cells in one call into C (fmicalls.c)
  recorder   result.csv written as the run goes (pyarrow's CSV writer, in a thread)
  cbuild     finds the C helpers (*.c here) that pip install builds into orchestrator/ext/
  cstructs   the ctypes side of the C helpers' structs, from their own description (cstruct.h)
  cvode, native  CVODE for the Model-Exchange plant, its callbacks in C (cvode_callbacks.c)
  metrics    gait metrics from recorded signals
  report     report.png
  progress   terminal progress display
  runner     run a scenario end to end: summary.json, metrics, report
  results_folder  a run's claim on its results folder: lock, old files, atomic writes
  biped_metrics, biped_report  the biped's metrics and report.png
  master_state, orbit_map, orbit, orbit_parallel, orbit_run, orbit_report  the orbit analysis
  sweep, workers  sweeps on supervised worker processes
  cli        python -m orchestrator run | sweep | orbit | validate | info
"""

__version__ = "0.1.0"

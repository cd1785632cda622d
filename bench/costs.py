"""Cost breakdown of one run from cProfile: where the master's wall time goes.

Categories (cumulative times of disjoint parts of ``Master.run``; cProfile's own overhead inflates the Python
parts, so the shares matter more than the seconds):
  plant_rhs         CVODE's right-hand-side callback (fmi2SetTime/SetContinuousStates/GetDerivatives; with the C
                    callbacks of orchestrator.native timed inside them, else the Python callback's time)
  event_indicators  CVODE's root-function callback and the master's indicator sign checks
  integrator        the rest of the Model-Exchange plant's advance: CVODE itself, event iterations, restarts
  plant_cs_doStep   the Co-Simulation plant's doStep (right-hand side and CVODE inside the FMU)
  plant_io          reading plant outputs, setting plant inputs (and the input events they cause), intent
  controller_steps  controller doStep calls (on the direct path batched with setting the controller's inputs
                    and reading its outputs: one call into C, which cProfile cannot split)
  controller_io     the rest of the controller stage: inputs gathered, actuation delay
  sensor_stage      the sensor chains
  recording         building the row and writing result.csv
  setup_shutdown    instantiation, initialization, terminate/free
  master_other      everything else in the loop (progress, bookkeeping)
With a Co-Simulation plant the loop runs in C (orchestrator.csloop), which times its own parts by these
categories (``CsLoop.timing``); the Python around it (the recorder's block writes, the last row, progress) is
profiled as before.
Right-hand-side evaluations per simulated second: the RHS callback's call count (ME), or CVODE's counters
that the plant's Co-Simulation interface logs under ``logAll`` (a separate run with that category on).
"""

from __future__ import annotations

import cProfile
import pstats
import re
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bench.cases import Case

Key = tuple[str, int, str]


def _key(function: Callable[..., Any]) -> Key:
    code = function.__code__
    return (code.co_filename, code.co_firstlineno, code.co_name)


def _cum(stats: dict[Key, Any], function: Callable[..., Any] | None) -> float:
    if function is None:
        return 0.0
    entry = stats.get(_key(function))
    return float(entry[3]) if entry else 0.0


def _calls(stats: dict[Key, Any], function: Callable[..., Any] | None) -> int:
    if function is None:
        return 0
    entry = stats.get(_key(function))
    return int(entry[1]) if entry else 0


def _cum_from(stats: dict[Key, Any], callee: Callable[..., Any], caller: Callable[..., Any]) -> float:
    entry = stats.get(_key(callee))
    if not entry:
        return 0.0
    from_caller = entry[4].get(_key(caller))
    return float(from_caller[3]) if from_caller else 0.0


def _prepare(case: Case) -> Any:
    from orchestrator.runner import prepare
    from orchestrator.scenario import load

    return prepare(load(case.scenario, list(case.sets), list(case.controllers)))


class _RhsCounter:
    """Sums CVODE's counters from the CS plant's ``logAll`` doStep messages."""

    PATTERN = re.compile(r"doStep .*?: \d+ states, (\d+) steps, (\d+) rhs, (\d+) jacobians, (\d+) root evaluations")

    def __init__(self) -> None:
        self.steps = self.rhs = self.jacobians = self.roots = 0

    def __call__(self, text: str) -> None:
        match = self.PATTERN.search(text)
        if match:
            self.steps += int(match.group(1))
            self.rhs += int(match.group(2))
            self.jacobians += int(match.group(3))
            self.roots += int(match.group(4))


def cs_solver_counts(case: Case) -> dict[str, float]:
    """A Co-Simulation run with the plant's logAll category on: CVODE steps and RHS evaluations per simulated s."""
    from orchestrator import master as master_module
    from orchestrator.recorder import Recorder
    from orchestrator.runner import cleanup

    counter = _RhsCounter()

    class CountingMaster(master_module.Master):
        def _initialize(self) -> None:
            assert self.plant is not None and self.plant_logbook is not None
            book = self.plant_logbook
            original = book._log

            def log(component: object, instance: bytes, status: int, category: bytes, message: bytes) -> None:
                counter(message.decode("utf-8", errors="replace") if message else "")
                original(component, instance, status, category, message)

            book._log = log  # type: ignore[method-assign]
            self.plant.instance.setDebugLogging(True, ["logAll"])
            super()._initialize()

    plan = _prepare(case)
    try:
        result = CountingMaster(plan, Recorder(None, plan.record)).run()
    finally:
        cleanup(plan)
    simulated = result.end_time - plan.scenario.start_time
    return {"cvode_steps_per_simulated_s": round(counter.steps / simulated, 1),
            "rhs_per_simulated_s": round(counter.rhs / simulated, 1),
            "jacobians_per_simulated_s": round(counter.jacobians / simulated, 1),
            "root_evaluations_per_simulated_s": round(counter.roots / simulated, 1)}


def breakdown(case: Case) -> dict[str, Any]:
    from orchestrator import csloop
    from orchestrator import master as m
    from orchestrator import plant as p
    from orchestrator import recorder as r
    from orchestrator.runner import cleanup

    plan = _prepare(case)
    with tempfile.TemporaryDirectory(prefix="bench_prof_") as tmp, csloop.timed() as loops:
        recorder = r.Recorder(Path(tmp) / "result.csv", plan.record)

        class TimedMaster(m.Master):
            def _initialize(self) -> None:
                super()._initialize()
                context = getattr(getattr(self.plant, "solver", None), "context", None)
                if context is not None:
                    context.timing = 1  # the C callbacks add up their own time

        master = TimedMaster(plan, recorder)
        profiler = cProfile.Profile()
        try:
            profiler.enable()
            result = master.run()
            profiler.disable()
        finally:
            cleanup(plan)
    raw: dict[Key, Any] = pstats.Stats(profiler).stats  # type: ignore[attr-defined]
    solver_class = type(master.plant.solver) if isinstance(master.plant, p.MePlant) else None
    # DirectCvode's callbacks are _f/_g, FMPy's CVodeSolver's (the reference path) f/g
    rhs_fn = (getattr(solver_class, "_f", None) or getattr(solver_class, "f", None)) if solver_class else None
    root_fn = (getattr(solver_class, "_g", None) or getattr(solver_class, "g", None)) if solver_class else None
    total = _cum(raw, m.Master.run)
    context = getattr(getattr(master.plant, "solver", None), "context", None)
    if context is not None:  # C callbacks: invisible to cProfile, timed by themselves
        rhs, in_solver_roots = context.rhs_seconds, context.root_seconds
        rhs_calls, root_calls = context.rhs_calls, context.root_calls
    else:
        rhs, in_solver_roots = _cum(raw, rhs_fn), _cum(raw, root_fn)
        rhs_calls, root_calls = _calls(raw, rhs_fn), _calls(raw, root_fn)
    roots = in_solver_roots + _cum(raw, getattr(p.MePlant, "_indicators", None))
    me_advance = _cum(raw, p.MePlant.advance)
    steps_total = _cum(raw, m.Master._step_controllers)
    from fmpy.fmi2 import FMU2Slave

    from orchestrator.batch import CallList
    from orchestrator.fmi import Block, SlaveCalls

    # a controller's doStep: alone (FMPy's wrappers), or batched with setting its inputs and reading its outputs
    controller_do_step = _cum_from(raw, FMU2Slave.doStep, m.Master._step_controllers) \
        + _cum_from(raw, SlaveCalls.do_step, m.Master._step_controllers) \
        + _cum_from(raw, CallList.run, m.Master._step_controllers)
    # the loop reads the plant through Block.fast_read: CallList.run (direct calls) or Block.read (FMPy's)
    loop_reads = _cum_from(raw, CallList.run, m.Master.run) + _cum_from(raw, Block.read, m.Master.run)
    parts = {
        "plant_rhs": rhs,
        "event_indicators": roots,
        # event rows (read + row) happen inside advance but belong to plant_io and recording
        "integrator": max(me_advance - rhs - roots - _cum(raw, m.Master._event_row), 0.0) if me_advance else 0.0,
        "plant_cs_doStep": _cum(raw, p.CsPlant.advance),
        "plant_io": loop_reads + _cum(raw, m.Master._read_plant) + _cum(raw, m.Master._set_plant_inputs),
        "controller_steps": controller_do_step,
        "controller_io": max(steps_total - controller_do_step, 0.0),
        "sensor_stage": _cum(raw, m.Master._sense),
        "recording": _cum(raw, m.Master._row) + _cum(raw, r.Recorder.native_rows),
        "setup_shutdown": _cum(raw, m.Master._build) + _cum(raw, m.Master._initialize) + _cum(raw, m.Master._shutdown),
    }
    for loop in loops:  # the C loop's own timing
        for name, seconds in loop.seconds.items():
            parts[name] += seconds
    # indicator checks inside advance were counted twice (advance and event_indicators)
    parts["master_other"] = max(total - sum(parts.values()) + _cum(raw, m.Master._event_row)
                                - _cum_from(raw, m.Master._read_plant, m.Master._event_row)
                                - _cum_from(raw, m.Master._row, m.Master._event_row), 0.0)
    simulated = result.end_time - plan.scenario.start_time
    out: dict[str, Any] = {
        "scenario": case.label,
        "status": result.status,
        "profiled_wall_time": round(total, 4),
        "loop": "C (orchestrator.csloop)" if loops else "Python",
        "seconds": {k: round(v, 4) for k, v in parts.items()},
        "share": {k: round(v / total, 3) for k, v in parts.items()},
    }
    if rhs_fn is not None:
        out["callbacks"] = "C (orchestrator.native)" if context is not None else "Python"
        out["rhs_per_simulated_s"] = round(rhs_calls / simulated, 1)
        out["root_evaluations_per_simulated_s"] = round(root_calls / simulated, 1)
        out["rhs_callback_us"] = round(1e6 * rhs / max(rhs_calls, 1), 2)
    else:
        out.update(cs_solver_counts(case))
    top = sorted(raw.items(), key=lambda item: -item[1][2])[:12]
    out["top_functions_by_own_time"] = [
        {"function": f"{Path(k[0]).name}:{k[1]}({k[2]})", "calls": v[1], "own_s": round(v[2], 4),
         "cumulative_s": round(v[3], 4)} for k, v in top]
    return out

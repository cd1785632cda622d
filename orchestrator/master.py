"""The co-simulation master: the communication grid (README, "Co-simulation semantics").

At t_k = t_0 + k*h (h the base step):
  1. read the plant outputs;
  2. sensor stage: every chain takes one sample;
  3. each controller whose grid contains t_k gets its inputs (sensed plant outputs, other controllers'
     outputs), does ``doStep(t_k, h_c)`` and its outputs are read;
  4. actuation delay: a controller's outputs reach the plant ``actuation_delay`` of its own steps later
     (before that, the outputs it had after initialization);
  5. plant inputs (intent schedule at t_k, controller outputs, unit conversions) are set and held over
     [t_k, t_k+1); the row of t_k is recorded (right-hand values);
  6. the plant advances to t_k+1 (Model Exchange with CVODE and events, or its Co-Simulation doStep).
The run ends at stop_time (completed), when the plant's ``fallen`` output becomes true (fell) or when an
FMU fails, returns fmi2Discard/fmi2Error or requests termination (failed, with the reason).

Per step the loop works on buffers resolved once: plant values are read into the plant reader's numpy buffers
(one ``batch.CallList`` for all types) and taken from there by index (sensor chains, controller inputs, the
fall flag, the row); a controller's inputs are written straight into its input buffer, and setting them,
its doStep and reading its outputs are one ``CallList``; the row is gathered from the buffers
(``rows.RowPlan``). The garbage collector is off during the loop (the loop makes no reference cycles).
With a Co-Simulation plant the same loop runs in C (``orchestrator.csloop``: the same calls in the same order,
the same result.csv) when the run is of the kinds it knows, and returns here for the recorder's blocks, the
progress display, the fall, the end and failures.
"""

from __future__ import annotations

import gc
import math
import time as wallclock
import traceback
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from orchestrator import beacon, csloop
from orchestrator.batch import CallList
from orchestrator.errors import ScenarioError, Terminated, UserError
from orchestrator.fmi import Block, SlaveCalls, Writer, set_values
from orchestrator.fmu import LogBook, instantiate
from orchestrator.intent import Schedule, start_value
from orchestrator.plant import CsPlant, Event, MePlant, PlantStop, make_plant
from orchestrator.recorder import Recorder
from orchestrator.rows import RowPlan
from orchestrator.sensors import SensorChain
from orchestrator.wiring import PLANT, ControllerPlan, Link, Plan

Outputs = tuple[Sequence[Any], Sequence[Any], Sequence[Any]]  # a controller's Real, Integer, Boolean outputs
KIND_INDEX = {"Real": 0, "Integer": 1, "Boolean": 2}

FALL_CAUSE = "fall_cause"  # optional Enumeration output of the plant: why fallen became true (its items say)
STATUS_LABELS = {1: "fmi2Warning", 2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal", 5: "fmi2Pending"}


@dataclass
class RunResult:
    status: str  # completed, fell, failed
    reason: str
    end_time: float
    fall_time: float | None
    wall_time: float
    events: list[Event] = field(default_factory=list)
    steps: int = 0


class _Controller:
    """A controller instance: its output buffers, its input buffer and the calls of one step."""

    def __init__(self, plan: ControllerPlan, links_in: list[Link]) -> None:
        self.plan = plan
        self.logbook = LogBook(plan.name)
        self.instance: FMU2Slave = instantiate(plan.fmu, "co_simulation", plan.name, self.logbook)  # type: ignore
        self.calls = SlaveCalls(self.instance)
        self.links_in = links_in
        outputs = [p.name for p in plan.fmu.ports.values() if p.causality == "output"
                   and p.type in ("Real", "Integer", "Boolean", "Enumeration")]
        self.reader = Block(self.calls, plan.fmu.ports, outputs)
        self.outputs: Outputs = (self.reader.views["Real"], self.reader.views["Integer"],
                                 self.reader.views["Boolean"])  # as read last
        self.writer = Writer(self.calls, plan.fmu.ports, [link.target_port.name for link in links_in])
        self.where_prefix = f"controller '{plan.name}' ({plan.fmu.path.name}) at t = "
        # (input name, source instance or PLANT, source port, Real target?, gain, offset), in link order
        self.wires = [(link.target_port.name, link.source, link.source_port.name, link.target_port.type == "Real",
                       link.gain, link.offset) for link in links_in]
        self.applied: Outputs = self.outputs  # the outputs the plant sees (after the actuation delay)
        self.delay: deque[Outputs] = deque()
        self.inputs: dict[str, Any] = {}  # the inputs of the last step (set_values path)
        self.stepped = False
        self.step_time = np.array([0.0, plan.step])  # t, h of the doStep
        self.step_view = memoryview(self.step_time)
        self.ratio = plan.ratio
        self.delayed = plan.delay_steps > 0
        # the direct path: inputs written into the writer's buffer; set, doStep and reads in one CallList
        self.direct = self.calls.raw and self.writer.all_real and len(self.writer.names) == len(self.wires)
        self.step_calls: CallList | None = None
        if self.calls.raw:
            calls = [self.writer.call] if self.direct else []
            self.step_calls = CallList([*calls, self.calls.step_call(self.step_time), *self.reader.read_calls])
        # resolved by Master._wire: (buffer index, sensor chain or None, values, index, Real?, gain, offset)
        self.sources: list[tuple[int, SensorChain | None, Sequence[Any] | None, int, bool, float, float]] = []

    def set_values(self, values: dict[str, Any]) -> None:
        set_values(self.calls, self.plan.fmu.ports, values)

    def read_outputs(self) -> None:
        self.reader.read()

    def snapshot(self) -> Outputs:
        """The outputs as they are now, kept (for the actuation delay)."""
        return (self.reader.real.tolist(), self.reader.integer.tolist(), self.reader.boolean.tolist())

    def input_value(self, port: str) -> Any:
        """The value the last step gave input ``port`` (KeyError: none)."""
        if not self.stepped:
            raise KeyError(port)
        if self.direct:
            return self.writer.view[self.writer.names.index(port)]
        return self.inputs[port]


class Master:
    """Runs a Plan; rows go to the recorder as the run goes."""

    def __init__(self, plan: Plan, recorder: Recorder,
                 progress: Callable[[float, float, float], None] | None = None,
                 read_after_initialization: Sequence[str] = ()) -> None:
        self.plan = plan
        # plant variables (e.g. parameters the FMU resolves from others) read once after its initialization into
        # ``initial_values`` (left empty when they cannot be read: that never fails the run)
        self.read_after_initialization = [n for n in read_after_initialization if n in plan.plant.ports]
        self.initial_values: dict[str, Any] = {}
        self.recorder = recorder
        self.loop_note: str | None = None  # why a Co-Simulation plant's loop did not run in C
        self.progress = progress
        self.scenario = plan.scenario
        self.plant: MePlant | CsPlant | None = None
        self.controllers: dict[str, _Controller] = {}
        self.chains: dict[str, SensorChain] = {}
        self.schedules: dict[str, Schedule] = {}
        self._where: tuple[str, float | None, str] = ("initialization", None, "")
        self.plant_logbook: LogBook | None = None
        self.fall_time: float | None = None  # set at an event row when the plant falls there
        # the Poincaré section (orchestrator.orbit): called after each plant event, true where the grid stops
        self.section: Callable[[], bool] | None = None
        self._section_hit = False
        self._at: list[Any] = [plan.scenario.start_time, 0]  # [t, k]: where the grid stands
        self._started = wallclock.perf_counter()

    @property
    def where(self) -> str:
        """What the master is doing (for error messages); formatted only when asked for."""
        prefix, t, suffix = self._where
        return prefix if t is None else f"{prefix}{t:.6g}{suffix}"

    @where.setter
    def where(self, text: str) -> None:
        self._where = (text, None, "")

    # ---- set-up ------------------------------------------------------------------------------------------
    def _build(self) -> None:
        plan = self.plan
        for signal, specs in self.scenario.sensors.items():
            try:
                self.chains[signal] = SensorChain(signal, specs, plan.base_step, self.scenario.seed)
            except ValueError as exc:
                raise ScenarioError(self.scenario.file, f"sensors.{signal}", str(exc), "a valid sensor stage") from None
        for name, port in plan.intent_ports.items():
            self.schedules[name] = Schedule(start_value(port.type, port.start), self.scenario.intent[name])
        plant_names = {link.source_port.name for link in plan.links if link.source == PLANT}
        plant_names |= set(self.chains)
        plant_names |= {c for c in plan.record if "." not in c or c.split(".", 1)[0] not in plan.controllers}
        plant_names = {n for n in plant_names if not n.startswith("sensed.")}
        for name in ("fallen", FALL_CAUSE):
            if name in plan.plant.ports and plan.plant.ports[name].causality == "output":
                plant_names.add(name)
        plant_inputs = {n for n in plant_names if plan.plant.ports[n].causality == "input"}
        self.plant_logbook = LogBook("plant")
        for name, cplan in plan.controllers.items():
            self.controllers[name] = _Controller(cplan, [link for link in plan.links if link.target == name])
        self.plant = make_plant(plan.plant, self.scenario.plant_interface, self.plant_logbook)
        self.plant_reader = Block(self.plant.calls, plan.plant.ports, sorted(plant_names - plant_inputs))
        self._controller_list = list(self.controllers.values())
        self._wire()
        self.rows = RowPlan(plan.record, self.plant_reader, {n: c.reader for n, c in self.controllers.items()},
                            self.chains, self._controller_value, self._input_names)
        self.recorder.bind_row(self.rows.row)

    def _plant_source(self, name: str) -> tuple[Sequence[Any], int]:
        """Where the plant reader keeps a plant value: (values, index)."""
        kind, index = self.plant_reader.where[name]
        return self.plant_reader.views[kind], index

    def _wire(self) -> None:
        """Resolves every per-step value to a buffer and an index, once."""
        plan = self.plan
        fallen = self.plant_reader.where.get("fallen")
        self._fall_flag = self._plant_source("fallen") if fallen is not None else None
        self._sensors = [(chain, *self._plant_source(signal)) for signal, chain in self.chains.items()]
        for controller in self.controllers.values():
            for i, (_target, source, port, real, gain, offset) in enumerate(controller.wires):
                if source == PLANT and port in self.chains:
                    controller.sources.append((i, self.chains[port], None, 0, real, gain, offset))
                    continue
                if source == PLANT:
                    values, index = self._plant_source(port)
                else:
                    reader = self.controllers[source].reader
                    kind, index = reader.where[port]
                    values = reader.views[kind]
                controller.sources.append((i, None, values, index, real, gain, offset))
        # the plant's inputs in the order _plant_inputs gives them: intent schedules, then controller outputs
        self._input_names = [*self.schedules, *(link.target_port.name for link in plan.links if link.target == PLANT)]
        self._schedule_list = list(self.schedules.values())
        self._plant_links: list[tuple[_Controller, int, int, bool, float, float]] = []
        for link in plan.links:
            if link.target == PLANT:
                controller = self.controllers[link.source]
                kind, index = controller.reader.where[link.source_port.name]
                self._plant_links.append((controller, KIND_INDEX[kind], index, link.target_port.type == "Real",
                                          link.gain, link.offset))
        self._input_values: list[Any] = [None] * len(self._input_names)

    def _plant_input_values(self, t: float) -> list[Any]:
        """The plant's inputs at t, in the order of ``_input_names``."""
        values = [schedule(t) for schedule in self._schedule_list]
        for controller, kind, index, real, gain, offset in self._plant_links:
            value = controller.applied[kind][index]
            if real:
                value = gain * float(value) + offset
            values.append(value)
        return values

    def _plant_inputs(self, t: float) -> dict[str, Any]:
        return dict(zip(self._input_names, self._plant_input_values(t)))

    def _set_plant_inputs(self, t: float) -> bool:
        """Sets the plant's inputs at t; whether any changed (else no FMI call was made)."""
        assert self.plant is not None
        values = self._input_values  # _plant_input_values, without its frames, into a list kept
        i = 0
        for schedule in self._schedule_list:
            values[i] = schedule(t)
            i += 1
        for controller, kind, index, real, gain, offset in self._plant_links:
            value = controller.applied[kind][index]
            values[i] = gain * float(value) + offset if real else value
            i += 1
        return self.plant.set_input_values(values)

    def _initialize(self) -> None:
        scenario, plan = self.scenario, self.plan
        t0, t1 = scenario.start_time, scenario.stop_time
        for name, controller in self.controllers.items():
            self.where = f"controller '{name}' initialization"
            controller.instance.setupExperiment(startTime=t0, stopTime=t1)
            controller.set_values(controller.plan.parameters)
            controller.instance.enterInitializationMode()
            controller.instance.exitInitializationMode()
            controller.read_outputs()
            delay = controller.plan.delay_steps
            controller.applied = controller.snapshot() if delay else controller.outputs
            controller.delay = deque(controller.snapshot() for _ in range(delay))
        self.where = "plant initialization"
        assert self.plant is not None
        self.plant.initialize(plan.plant_parameters, self._plant_inputs(t0), t0, t1, scenario.relative_tolerance,
                              scenario.max_step)
        self.plant.bind_inputs(self._input_names)
        if self.read_after_initialization:
            try:
                block = Block(self.plant.calls, plan.plant.ports, self.read_after_initialization)
                block.read()
                self.initial_values = block.as_dict()
            except Exception:  # a value only reported: the run goes on without it
                self.initial_values = {}

    # ---- one communication point -----------------------------------------------------------------------------
    def _read_plant(self) -> None:
        self.plant_reader.read()

    def _sense(self, t: float) -> None:
        for chain, values, index in self._sensors:
            chain(t, values[index])

    def _step_controllers(self, k: int, t: float) -> None:
        for controller in self._controller_list:
            if k % controller.ratio:
                continue
            if controller.direct:
                cells = controller.writer.view
                for i, chain, values, index, real, gain, offset in controller.sources:
                    value = chain.value if chain is not None else values[index]  # type: ignore[index]
                    if real:
                        value = gain * float(value) + offset
                    cells[i] = value
                self._where = (controller.where_prefix, t, " s")
                controller.stepped = True
                controller.step_view[0] = t
                controller.step_calls.run()  # type: ignore[union-attr]
            else:
                inputs: dict[str, Any] = {}
                for i, chain, values, index, real, gain, offset in controller.sources:
                    value = chain.value if chain is not None else values[index]  # type: ignore[index]
                    if real:
                        value = gain * float(value) + offset
                    inputs[controller.wires[i][0]] = value
                self._where = (controller.where_prefix, t, " s")
                controller.writer.write(inputs)
                controller.inputs = inputs
                controller.stepped = True
                if controller.step_calls is not None:
                    controller.step_view[0] = t
                    controller.step_calls.run()
                else:
                    controller.calls.do_step(t, controller.plan.step)
                    controller.read_outputs()
            if controller.delayed:
                controller.delay.append(controller.snapshot())
                controller.applied = controller.delay.popleft()

    def _row(self, t: float) -> None:
        """The row of t: plant values read last, sensed values, controller outputs, the plant's held inputs."""
        assert self.plant is not None
        self.rows.fill(t, self.plant.input_version, self.plant.current_inputs)
        self.recorder.sample_bound()

    def _controller_value(self, instance: str, port: str) -> Any:
        """A recorded column that is not a controller output: the input its last step gave it, else the value
        read from the FMU; a plant String as the reader has it."""
        if instance == PLANT:
            return self.plant_reader.value(port)
        controller = self.controllers[instance]
        try:
            return controller.input_value(port)
        except (KeyError, ValueError):
            pass
        kind = controller.plan.fmu.ports[port]
        ref = [kind.value_reference]
        if kind.type == "Real":
            return controller.instance.getReal(ref)[0]
        if kind.type in ("Integer", "Enumeration"):
            return controller.instance.getInteger(ref)[0]
        if kind.type == "Boolean":
            return controller.instance.getBoolean(ref)[0]
        return math.nan

    def _fall_cause(self) -> str:
        """", <why>" from the plant's fall_cause output and its Enumeration's items, else ""."""
        if FALL_CAUSE not in self.plant_reader.where:
            return ""
        code = int(self.plant_reader.value(FALL_CAUSE))
        items = self.plan.plant.ports[FALL_CAUSE].items or {}
        return f", {items[code]}" if code and code in items else ""

    def _fell(self, t: float) -> tuple[float, str]:
        """The fall seen at communication point t: its time (an event inside the interval timed it earlier) and
        the run's reason."""
        fall_time = self.fall_time if self.fall_time is not None else t
        return fall_time, f"the plant fell at t = {fall_time:.6g} s{self._fall_cause()}"

    def _fallen(self) -> bool:
        flag = self._fall_flag
        return flag is not None and bool(flag[0][flag[1]])

    # ---- the run ----------------------------------------------------------------------------------------------
    def run(self) -> RunResult:
        started = wallclock.perf_counter()
        self._started = started
        status, reason, fall_time = "completed", "", None
        at = self._at
        collecting = gc.isenabled()
        gc.disable()
        try:
            self.start()
            loop = csloop.build(self) if isinstance(self.plant, CsPlant) else None
            if loop is not None:  # the same loop in C
                status, reason, fall_time = self._run_in_c(loop, at, started)
            else:
                status, reason, fall_time = self.grid(0)
        except Exception as exc:
            status, reason, fall_time = self.failure(exc)
        except KeyboardInterrupt as exc:
            status, reason, fall_time = self.failure(exc)
        finally:
            if collecting:
                gc.enable()
            self._shutdown()
        events = self.plant.events if self.plant is not None else []
        t, k = at
        return RunResult(status, reason, t, fall_time, wallclock.perf_counter() - started, events, k)

    def start(self) -> None:
        """Builds and initializes every FMU: the master stands at the first communication point."""
        self._build()
        self._initialize()

    def grid(self, k: int, resume: bool = False, until: int | None = None) -> tuple[str, str, float | None]:
        """The communication grid from step k to the end (``until``: stop before step ``until``, status
        "limit"), a fall (with stop_on_fall) or, when ``section`` is set, the plant event where it returns true
        (status "section": the plant stands at that event inside step k, ``at`` = [event time, k]).
        ``resume``: step k was interrupted at such an event and goes on from there. Returns (status, reason,
        fall time); FMU failures raise (``failure`` turns them into the run's status)."""
        scenario, plan = self.scenario, self.plan
        assert self.plant is not None
        t0, h = scenario.start_time, plan.base_step
        at = self._at
        status, reason, fall_time = "completed", "", None
        # the loop's callables, looked up once (reading the plant: Block.fast_read, _read_plant without its frame)
        read_plant, sense, step_controllers = self.plant_reader.fast_read, self._sense, self._step_controllers
        set_plant_inputs, row, advance, event_row = self._set_plant_inputs, self._row, self.plant.advance, \
            self._event_row
        progress, n_steps, stop_on_fall = self.progress, plan.n_steps, scenario.stop_on_fall
        if until is not None and until < n_steps:
            n_steps = until
            status = "limit"
        fall_values, fall_index = self._fall_flag if self._fall_flag is not None else ((0,), 0)
        section, plant = self.section, self.plant
        mark = beacon.at if beacon.installed() is not None else None  # the supervisor's clock
        if resume:
            at[:] = [plant.time, k]
            self._where = ("plant integration from t = ", plant.time, " s")
            advance(t0 + (k + 1) * h, event_row)
            if section is not None and self._at_section(k):
                return "section", "", None
            k += 1
        while True:
            t = t0 + k * h
            at[0] = t
            at[1] = k
            self._where = ("plant at t = ", t, " s")
            if mark is not None:
                mark(t)
            read_plant()
            if fall_values[fall_index] and status != "fell":  # _fallen(), without its frame
                status = "fell"
                fall_time, reason = self._fell(t)
                if stop_on_fall:
                    row(t)
                    break
            if k == n_steps:
                row(t)
                break
            sense(t)
            step_controllers(k, t)
            self._where = ("plant inputs at t = ", t, " s")
            if set_plant_inputs(t):  # unchanged inputs: the values read stand
                read_plant()
            row(t)
            self._where = ("plant integration from t = ", t, " s")
            advance(t0 + (k + 1) * h, event_row)
            if section is not None and self._at_section(k):
                return "section", "", None
            k += 1
            if progress is not None and k % 20 == 0:
                progress(t0 + k * h, scenario.stop_time, wallclock.perf_counter() - self._started)
        return status, reason, fall_time

    def _at_section(self, k: int) -> bool:
        """After step k's integration: whether it stopped at the section (inside the step, or an event on the
        step's end, which the integration does not report: the section's output is read there)."""
        assert self.plant is not None and self.section is not None
        if self._section_hit:
            self._section_hit = False
            self._at[:] = [self.plant.time, k]
            return True
        if self.section():  # reads the section's output alone
            self._read_plant()
            self._at[:] = [self.plant.time, k]
            return True
        return False

    def failure(self, exc: BaseException) -> tuple[str, str, float | None]:
        """What an exception out of the grid means for the run: (status, reason, fall time), with one last row
        at the time it happened."""
        t = self._at[0]
        fall_time = None
        if isinstance(exc, FMICallException):
            status, reason = "failed", self._fmi_reason(exc)
        elif isinstance(exc, PlantStop):
            self._safe_read()
            if self._fallen():
                status, fall_time = "fell", exc.time
                reason = f"the plant fell at t = {exc.time:.6g} s{self._fall_cause()} ({exc.reason})"
            else:
                status, reason = "failed", exc.reason
            self._last_row(exc.time, also_at_last_time=status == "fell")
            self._at[0] = exc.time
            return status, reason, fall_time
        elif isinstance(exc, RuntimeError):  # CVODE
            status, reason = "failed", f"{self.where}: {exc}"
        elif isinstance(exc, KeyboardInterrupt):
            how = "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted by the user"
            status, reason = "failed", f"{how} at t = {t:.6g} s"
        elif isinstance(exc, UserError):  # e.g. an FMU binary that cannot be loaded
            status, reason = "failed", str(exc)
        else:  # a bug of ours: keep the results and say where, with the traceback on stderr
            traceback.print_exception(exc)
            status, reason = "failed", f"{self.where}: internal error {type(exc).__name__}: {exc}"
        self._last_row(t)
        return status, reason, fall_time

    def _run_in_c(self, loop: csloop.CsLoop, at: list[Any], started: float) -> tuple[str, str, float | None]:
        """The loop of ``run`` in C (``orchestrator.csloop``), from its first step; ``at`` follows [t, k]. C
        returns for what Python does: the recorder's block, the progress display, the fall, the end, a
        failure (raised here as the Python loop raises it)."""
        scenario, plan = self.scenario, self.plan
        t0, h = scenario.start_time, plan.base_step
        status, reason, fall_time = "completed", "", None
        k, phase = 0, 0
        loop.start()
        while True:
            code, k, phase, which, failed = loop.run(k, phase)
            t = t0 + k * h
            at[:] = [t, k]
            if code == csloop.BLOCK:
                continue
            if code == csloop.PROGRESS:
                assert self.progress is not None
                self.progress(t, scenario.stop_time, wallclock.perf_counter() - started)
                continue
            if code == csloop.FELL:
                status = "fell"
                fall_time, reason = self._fell(t)
                if scenario.stop_on_fall:
                    self._row(t)
                    return status, reason, fall_time
                continue
            if code == csloop.END:
                self._row(t)
                return status, reason, fall_time
            if code == csloop.DISCARD:
                self._where = ("plant integration from t = ", t, " s")
                assert isinstance(self.plant, CsPlant)
                raise self.plant.discarded()
            raise loop.failure(k, which, failed)

    def _event_row(self, t: float) -> bool:
        """At an event inside an interval: a fall that starts there is timed there, and (record_events) a row
        with the plant's values after the event iteration. Returns whether the plant stops there (the
        section's event)."""
        self._read_plant()
        if self.fall_time is None and self._fallen():
            self.fall_time = t
        if self.scenario.record_events:
            self._row(t)
        if self.section is not None and self.section():
            self._section_hit = True
            return True
        return False

    def _fmi_reason(self, exc: FMICallException) -> str:
        label = STATUS_LABELS.get(exc.status, f"status {exc.status}")
        books = [c.logbook for n, c in self.controllers.items() if self.where.startswith(f"controller '{n}'")]
        books += [self.plant_logbook] if self.where.startswith("plant") and self.plant_logbook else []
        books += [c.logbook for c in self.controllers.values()]
        books += [self.plant_logbook] if self.plant_logbook else []
        detail = next((b.last_problem() for b in books if b.last_problem()), None)
        return f"{self.where}: {exc.function} returned {label}" + (f": {detail}" if detail else "")

    def _safe_read(self) -> None:
        try:
            self._read_plant()
        except Exception:  # the plant may refuse after an error; keep the last values
            pass

    def _last_row(self, t: float, also_at_last_time: bool = False) -> None:
        """After a failure: one more row at the failure time with the last known values (a fall at the time of
        the last row changed the plant's values there: an event row at the same time, as Model Exchange has)."""
        try:
            if self.plant is None:
                return
            self._safe_read()
            last = self.recorder.last_time
            if self.recorder.rows and (last > t or (last == t and not also_at_last_time)):
                return
            self._row(t)
        except Exception:
            pass

    def _shutdown(self) -> None:
        for controller in self.controllers.values():
            for call in (controller.instance.terminate, controller.instance.freeInstance):
                try:
                    call()
                except Exception:
                    pass
        if self.plant is not None:
            for call in (self.plant.terminate, self.plant.free):
                try:
                    call()
                except Exception:
                    pass
        for book in [c.logbook for c in self.controllers.values()] + [self.plant_logbook]:
            if book is not None:
                book.close()
        self.recorder.close()


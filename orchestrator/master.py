"""The co-simulation master: the communication grid of DESIGN.md.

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
"""

from __future__ import annotations

import math
import time as wallclock
import traceback
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from orchestrator.errors import ScenarioError, UserError
from orchestrator.fmi import Block, SlaveCalls, Writer, set_values
from orchestrator.fmu import LogBook, instantiate
from orchestrator.intent import Schedule, start_value
from orchestrator.plant import CsPlant, Event, MePlant, PlantStop, make_plant
from orchestrator.recorder import Recorder
from orchestrator.sensors import SensorChain
from orchestrator.wiring import PLANT, ControllerPlan, Link, Plan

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
    def __init__(self, plan: ControllerPlan, links_in: list[Link]) -> None:
        self.plan = plan
        self.logbook = LogBook(plan.name)
        self.instance: FMU2Slave = instantiate(plan.fmu, "co_simulation", plan.name, self.logbook)  # type: ignore
        self.calls = SlaveCalls(self.instance)
        self.links_in = links_in
        outputs = [p.name for p in plan.fmu.ports.values() if p.causality == "output"
                   and p.type in ("Real", "Integer", "Boolean", "Enumeration")]
        self.reader = Block(self.calls, plan.fmu.ports, outputs)
        self.output_selection = self.reader.select(list(self.reader.where))
        self.writer = Writer(self.calls, plan.fmu.ports, [link.target_port.name for link in links_in])
        self.where_prefix = f"controller '{plan.name}' ({plan.fmu.path.name}) at t = "
        # (input name, source instance or PLANT, source port, Real target?, gain, offset)
        self.wires = [(link.target_port.name, link.source, link.source_port.name, link.target_port.type == "Real",
                       link.gain, link.offset) for link in links_in]
        self.outputs: dict[str, Any] = {}
        self.applied: dict[str, Any] = {}  # the outputs the plant sees (after the actuation delay)
        self.delay: deque[dict[str, Any]] = deque()
        self.inputs: dict[str, Any] = {}

    def set_values(self, values: dict[str, Any]) -> None:
        set_values(self.calls, self.plan.fmu.ports, values)

    def read_outputs(self) -> None:
        self.reader.read()
        self.output_selection.update(self.outputs)


class Master:
    """Runs a Plan; rows go to the recorder as the run goes."""

    def __init__(self, plan: Plan, recorder: Recorder,
                 progress: Callable[[float, float, float], None] | None = None) -> None:
        self.plan = plan
        self.recorder = recorder
        self.progress = progress
        self.scenario = plan.scenario
        self.plant: MePlant | CsPlant | None = None
        self.controllers: dict[str, _Controller] = {}
        self.chains: dict[str, SensorChain] = {}
        self.schedules: dict[str, Schedule] = {}
        self.plant_values: dict[str, Any] = {}
        self._where: tuple[str, float | None, str] = ("initialization", None, "")
        self.plant_logbook: LogBook | None = None
        self.fall_time: float | None = None  # set at an event row when the plant falls there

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
        if "fallen" in plan.plant.ports and plan.plant.ports["fallen"].causality == "output":
            plant_names.add("fallen")
        plant_inputs = {n for n in plant_names if plan.plant.ports[n].causality == "input"}
        self.plant_logbook = LogBook("plant")
        for name, cplan in plan.controllers.items():
            self.controllers[name] = _Controller(cplan, [link for link in plan.links if link.target == name])
        self.plant = make_plant(plan.plant, self.scenario.plant_interface, self.plant_logbook)
        self.plant_reader = Block(self.plant.calls, plan.plant.ports, sorted(plant_names - plant_inputs))
        # plant values the loop itself needs (controller inputs, sensor chains, the fall flag) as a dict
        needed = {link.source_port.name for link in plan.links if link.source == PLANT} | set(self.chains)
        needed.add("fallen")
        self._needed = self.plant_reader.select([name for name in self.plant_reader.where if name in needed])
        self._plant_links = [(link.target_port.name, link.source, link.source_port.name,
                              link.target_port.type == "Real", link.gain, link.offset)
                             for link in plan.links if link.target == PLANT]
        self._columns()

    def _columns(self) -> None:
        """The row plan: where every recorded column comes from, resolved once."""
        reader = self.plant_reader
        self._row_buffer = np.full(len(self.plan.record) + 1, math.nan)
        take: dict[str, tuple[list[int], list[int]]] = {"Real": ([], []), "Integer": ([], []), "Boolean": ([], [])}
        self._row_sensed: list[tuple[int, SensorChain]] = []
        self._row_outputs: list[tuple[int, dict[str, Any], str]] = []
        self._row_other: list[tuple[int, str, str]] = []
        self._row_inputs: list[tuple[int, str]] = []
        self._row_input_version = -1
        for i, column in enumerate(self.plan.record, start=1):
            if column.startswith("sensed."):
                self._row_sensed.append((i, self.chains[column[7:]]))
                continue
            instance, dot, port = column.partition(".")
            if dot and instance in self.controllers:
                controller = self.controllers[instance]
                if port in controller.reader.where:
                    self._row_outputs.append((i, controller.outputs, port))
                else:
                    self._row_other.append((i, instance, port))
            elif column in reader.where and reader.where[column][0] in take:
                kind, index = reader.where[column]
                take[kind][0].append(i)
                take[kind][1].append(index)
            elif column in reader.where:  # a String: not recordable, kept as before
                self._row_other.append((i, PLANT, column))
            else:
                self._row_inputs.append((i, column))
        self._row_take = [(np.asarray(dst, dtype=np.intp), getattr(reader, buffer), np.asarray(src, dtype=np.intp))
                          for (kind, (dst, src)), buffer in zip(take.items(), ("real", "integer", "boolean"))
                          if dst]

    def _plant_inputs(self, t: float) -> dict[str, Any]:
        inputs: dict[str, Any] = {name: schedule(t) for name, schedule in self.schedules.items()}
        controllers = self.controllers
        for target, source, port, real, gain, offset in self._plant_links:
            value = controllers[source].applied[port]
            if real:
                value = gain * float(value) + offset
            inputs[target] = value
        return inputs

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
            controller.applied = dict(controller.outputs)
            controller.delay = deque(dict(controller.outputs) for _ in range(controller.plan.actuation_delay))
        self.where = "plant initialization"
        assert self.plant is not None
        self.plant.initialize(plan.plant_parameters, self._plant_inputs(t0), t0, t1, scenario.relative_tolerance,
                              scenario.max_step)

    # ---- one communication point -----------------------------------------------------------------------------
    def _read_plant(self) -> None:
        self.plant_reader.read()
        self._needed.update(self.plant_values)

    def _sense(self, t: float) -> None:
        values = self.plant_values
        for signal, chain in self.chains.items():
            chain(t, float(values[signal]))

    def _step_controllers(self, k: int, t: float) -> None:
        chains, plant_values, controllers = self.chains, self.plant_values, self.controllers
        for controller in controllers.values():
            if k % controller.plan.ratio:
                continue
            inputs: dict[str, Any] = {}
            for target, source, port, real, gain, offset in controller.wires:
                if source == PLANT:
                    value = chains[port].value if port in chains else plant_values[port]
                else:
                    value = controllers[source].outputs[port]
                if real:
                    value = gain * float(value) + offset
                inputs[target] = value
            self._where = (controller.where_prefix, t, " s")
            controller.writer.write(inputs)
            controller.inputs = inputs
            controller.calls.do_step(t, controller.plan.step)
            controller.read_outputs()
            if controller.plan.actuation_delay:
                controller.delay.append(dict(controller.outputs))
                controller.applied = controller.delay.popleft()
            else:
                controller.applied = dict(controller.outputs)

    def _row(self, t: float) -> None:
        """The row of t: plant values read last, sensed values, controller outputs, the plant's held inputs."""
        assert self.plant is not None
        row = self._row_buffer
        row[0] = t
        for dst, buffer, src in self._row_take:
            row[dst] = buffer[src]
        for i, chain in self._row_sensed:
            row[i] = _number(chain.value)
        for i, outputs, port in self._row_outputs:
            row[i] = _number(outputs[port])
        for i, instance, port in self._row_other:
            row[i] = _number(self.plant_reader.value(port) if instance == PLANT else
                             self._controller_value(instance, port))
        if self._row_input_version != self.plant.input_version:  # the held inputs stay in the buffer otherwise
            self._row_input_version = self.plant.input_version
            current = self.plant.current_inputs
            for i, name in self._row_inputs:
                row[i] = _number(current.get(name, math.nan))
        self.recorder.sample_row(row)

    def _controller_value(self, instance: str, port: str) -> Any:
        controller = self.controllers[instance]
        if port in controller.inputs:
            return controller.inputs[port]
        kind = controller.plan.fmu.ports[port]
        ref = [kind.value_reference]
        if kind.type == "Real":
            return controller.instance.getReal(ref)[0]
        if kind.type in ("Integer", "Enumeration"):
            return controller.instance.getInteger(ref)[0]
        if kind.type == "Boolean":
            return controller.instance.getBoolean(ref)[0]
        return math.nan

    def _fallen(self) -> bool:
        return bool(self.plant_values.get("fallen", False))

    # ---- the run ----------------------------------------------------------------------------------------------
    def run(self) -> RunResult:
        started = wallclock.perf_counter()
        scenario, plan = self.scenario, self.plan
        t0, h = scenario.start_time, plan.base_step
        t = t0
        k = 0
        status, reason, fall_time = "completed", "", None
        try:
            self._build()
            self._initialize()
            assert self.plant is not None
            while True:
                t = t0 + k * h
                self._where = ("plant at t = ", t, " s")
                self._read_plant()
                if self._fallen() and status != "fell":
                    status = "fell"
                    fall_time = self.fall_time if self.fall_time is not None else t
                    reason = f"the plant fell at t = {fall_time:.6g} s"
                    if scenario.stop_on_fall:
                        self._row(t)
                        break
                if k == plan.n_steps:
                    self._row(t)
                    break
                self._sense(t)
                self._step_controllers(k, t)
                self._where = ("plant inputs at t = ", t, " s")
                if self.plant.set_inputs(self._plant_inputs(t)):  # unchanged inputs: the values read stand
                    self._read_plant()
                self._row(t)
                self._where = ("plant integration from t = ", t, " s")
                self.plant.advance(t0 + (k + 1) * h, self._event_row)
                k += 1
                if self.progress is not None and k % 20 == 0:
                    self.progress(t0 + k * h, scenario.stop_time, wallclock.perf_counter() - started)
        except FMICallException as exc:
            status = "failed"
            reason = self._fmi_reason(exc)
            self._last_row(t)
        except PlantStop as exc:
            self._safe_read()
            if self._fallen():
                status, fall_time, reason = "fell", exc.time, f"the plant fell at t = {exc.time:.6g} s ({exc.reason})"
            else:
                status, reason = "failed", exc.reason
            self._last_row(exc.time)
            t = exc.time
        except RuntimeError as exc:  # CVODE
            status, reason = "failed", f"{self.where}: {exc}"
            self._last_row(t)
        except KeyboardInterrupt:
            status, reason = "failed", f"interrupted by the user at t = {t:.6g} s"
            self._last_row(t)
        except UserError as exc:  # e.g. an FMU binary that cannot be loaded
            status, reason = "failed", str(exc)
            self._last_row(t)
        except Exception as exc:  # a bug of ours: keep the results and say where, with the traceback on stderr
            traceback.print_exc()
            status, reason = "failed", f"{self.where}: internal error {type(exc).__name__}: {exc}"
            self._last_row(t)
        finally:
            self._shutdown()
        events = self.plant.events if self.plant is not None else []
        return RunResult(status, reason, t, fall_time, wallclock.perf_counter() - started, events, k)

    def _event_row(self, t: float) -> None:
        """At an event inside an interval: a fall that starts there is timed there, and (record_events) a row
        with the plant's values after the event iteration."""
        self._read_plant()
        if self.fall_time is None and self._fallen():
            self.fall_time = t
        if self.scenario.record_events:
            self._row(t)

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

    def _last_row(self, t: float) -> None:
        """After a failure: one more row at the failure time with the last known values."""
        try:
            if self.plant is None:
                return
            self._safe_read()
            if self.recorder.rows and self.recorder.last_time >= t:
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


def _number(value: Any) -> float:
    """A recorded cell: the value as a float (a String as NaN)."""
    return math.nan if isinstance(value, str) else float(value)

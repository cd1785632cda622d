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

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from orchestrator.errors import ScenarioError, UserError
from orchestrator.fmu import LogBook, instantiate
from orchestrator.intent import Schedule, start_value
from orchestrator.plant import CsPlant, Event, MePlant, PlantStop, make_plant
from orchestrator.recorder import Recorder
from orchestrator.sensors import SensorChain
from orchestrator.values import Reader, set_values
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
        self.links_in = links_in
        outputs = [p.name for p in plan.fmu.ports.values() if p.causality == "output"
                   and p.type in ("Real", "Integer", "Boolean", "Enumeration")]
        self.reader = Reader(plan.fmu.ports, outputs)
        self.outputs: dict[str, Any] = {}
        self.applied: dict[str, Any] = {}  # the outputs the plant sees (after the actuation delay)
        self.delay: deque[dict[str, Any]] = deque()
        self.inputs: dict[str, Any] = {}

    def set_values(self, values: dict[str, Any]) -> None:
        set_values(self.instance, self.plan.fmu.ports, values)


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
        self.where = "initialization"
        self.plant_logbook: LogBook | None = None
        self.fall_time: float | None = None  # set at an event row when the plant falls there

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
        self.plant_reader = Reader(plan.plant.ports, sorted(plant_names - plant_inputs))
        self.plant_logbook = LogBook("plant")
        for name, cplan in plan.controllers.items():
            self.controllers[name] = _Controller(cplan, [link for link in plan.links if link.target == name])
        self.plant = make_plant(plan.plant, self.scenario.plant_interface, self.plant_logbook)

    def _plant_inputs(self, t: float) -> dict[str, Any]:
        inputs: dict[str, Any] = {name: schedule(t) for name, schedule in self.schedules.items()}
        for link in self.plan.links:
            if link.target != PLANT:
                continue
            value = self.controllers[link.source].applied[link.source_port.name]
            if link.target_port.type == "Real":
                value = link.gain * float(value) + link.offset
            inputs[link.target_port.name] = value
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
            controller.reader.read(controller.instance, controller.outputs)
            controller.applied = dict(controller.outputs)
            controller.delay = deque(dict(controller.outputs) for _ in range(controller.plan.actuation_delay))
        self.where = "plant initialization"
        assert self.plant is not None
        self.plant.initialize(plan.plant_parameters, self._plant_inputs(t0), t0, t1, scenario.relative_tolerance,
                              scenario.max_step)

    # ---- one communication point -----------------------------------------------------------------------------
    def _read_plant(self) -> None:
        assert self.plant is not None
        self.plant_reader.read(self.plant.instance, self.plant_values)

    def _sense(self, t: float) -> None:
        for signal, chain in self.chains.items():
            chain(t, float(self.plant_values[signal]))

    def _step_controllers(self, k: int, t: float) -> None:
        for name, controller in self.controllers.items():
            if k % controller.plan.ratio:
                continue
            inputs: dict[str, Any] = {}
            for link in controller.links_in:
                if link.source == PLANT:
                    name_ = link.source_port.name
                    value = self.chains[name_].value if name_ in self.chains else self.plant_values[name_]
                else:
                    value = self.controllers[link.source].outputs[link.source_port.name]
                if link.target_port.type == "Real":
                    value = link.gain * float(value) + link.offset
                inputs[link.target_port.name] = value
            self.where = f"controller '{name}' ({controller.plan.fmu.path.name}) at t = {t:.6g} s"
            controller.set_values(inputs)
            controller.inputs = inputs
            controller.instance.doStep(currentCommunicationPoint=t, communicationStepSize=controller.plan.step)
            controller.reader.read(controller.instance, controller.outputs)
            if controller.plan.actuation_delay:
                controller.delay.append(dict(controller.outputs))
                controller.applied = controller.delay.popleft()
            else:
                controller.applied = dict(controller.outputs)

    def _row(self, t: float) -> None:
        assert self.plant is not None
        values: list[Any] = []
        current = self.plant.current_inputs
        for column in self.plan.record:
            if column.startswith("sensed."):
                values.append(self.chains[column[7:]].value)
                continue
            instance, dot, port = column.partition(".")
            if dot and instance in self.controllers:
                outputs = self.controllers[instance].outputs
                values.append(outputs[port] if port in outputs else self._controller_value(instance, port))
            elif column in self.plant_values:
                values.append(self.plant_values[column])
            else:
                values.append(current.get(column, math.nan))
        self.recorder.sample(t, [float(v) if not isinstance(v, str) else math.nan for v in values])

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
                self.where = f"plant at t = {t:.6g} s"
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
                self.where = f"plant inputs at t = {t:.6g} s"
                self.plant.set_inputs(self._plant_inputs(t))
                self._read_plant()
                self._row(t)
                self.where = f"plant integration from t = {t:.6g} s"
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
            if self.recorder.rows and self.recorder.rows[-1][0] >= t:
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

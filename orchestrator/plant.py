"""The plant between communication points: Model Exchange with CVODE and FMI 2.0 events, or Co-Simulation.

Model Exchange (``MePlant``):
- CVODE (``fmpy.sundials.CVodeSolver``, BDF) with a CVODE stop time at each target, so the model is never
  evaluated past a communication point or a time event and every interval ends exactly on it; the Newton
  matrix is ours (``orchestrator.cvode.NewtonSystem``: a difference-quotient Jacobian kept across restarts, an
  LU of only the states that need one).
- Inputs change only at communication points. A changed discrete input (Boolean, Integer, discrete Real) is
  set in Event Mode; a changed continuous input in Continuous-Time Mode, after which the event indicators are
  compared with those before the change. Either way the integrator restarts (``CVodeReInit``) there.
- Events: time events (``nextEventTime``, the interval is cut there), state events (CVODE root finding, plus
  a sign check of every indicator at each interval end with the FMI 2.0 domains z > 0 / z <= 0, so a crossing
  that lands on a communication point is not lost), step events (``completedIntegratorStep``). Each runs the
  event iteration (``newDiscreteStates`` until no new discrete states are needed), then the solver restarts.
- ``terminateSimulation`` ends the run (PlantStop).
- With the C callbacks (``orchestrator.native``) a pass of the loop that integrates (to the interval's end, a
  time event or a root) and the restart after changed continuous inputs run in C
  (``orchestrator.cvode.NativePass``), with the FMI calls the Python code makes, in the same order; events are
  handled here.
Co-Simulation (``CsPlant``): ``doStep(t_k, h)`` with the inputs set at t_k.
Both: the master sets the inputs with ``set_input_values`` (a list in the order given to ``bind_inputs``: the
changed ones only, through arrays built once).
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable
from ctypes import POINTER, byref, c_double, c_int, c_void_p
from itertools import compress
from operator import ne
from dataclasses import dataclass
from typing import Any

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave, fmi2Discard, fmi2LastSuccessfulTime

from orchestrator.batch import CallList
from orchestrator.cvode import DirectCvode, NativePass
from orchestrator.fmi import Calls, InputSetter, ModelCalls, SlaveCalls, set_values
from orchestrator.fmu import FmuFile, LogBook, instantiate
from orchestrator.intent import start_value

TIME_EPS = 1e-12
MAX_EVENTS_PER_INTERVAL = 10000


class PlantStop(Exception):
    """The plant ended the run: ``status`` is 'terminated' (the FMU asked) or 'failed'."""

    def __init__(self, status: str, reason: str, time: float) -> None:
        super().__init__(reason)
        self.status = status
        self.reason = reason
        self.time = time


@dataclass
class Event:
    time: float
    kind: str  # "time", "state", "step", "input"


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= TIME_EPS * max(1.0, abs(a), abs(b))


class NoInput:
    """CVodeSolver calls ``input.apply(t)`` in its root function; our inputs are held by the master."""

    def apply(self, time: float, continuous: bool = True, discrete: bool = True, after_event: bool = False) -> None:
        return None


def _make_solver(nx: int, nz: int, calls: ModelCalls, start: float, max_step: float, rtol: float) -> Any:
    """The master's CVODE: ``DirectCvode`` (callbacks calling the FMU directly) or, on the reference path
    (``ORCHESTRATOR_FMI=fmpy``), FMPy's ``CVodeSolver`` with a stop time and the same Newton matrix and linear
    solver (``orchestrator.cvode.NewtonSystem``); both give the same results."""
    if calls.raw:
        return DirectCvode(nx, nz, calls, start, max_step, rtol, max_num_steps=100000)
    fmu = calls.instance
    from fmpy.sundials import CVodeSolver
    from fmpy.sundials.cvode import CV_ROOT_RETURN, CV_NORMAL, CVode, CVodeGetRootInfo, sundials_cvode
    from fmpy.sundials.sundials_types import realtype

    from orchestrator.cvode import NewtonSystem
    from orchestrator.cvode import context as cvode_context

    set_user_data = sundials_cvode.CVodeSetUserData
    set_user_data.argtypes = [c_void_p, c_void_p]
    set_user_data.restype = c_int
    set_stop_time = sundials_cvode.CVodeSetStopTime
    set_stop_time.argtypes = [c_void_p, realtype]
    set_stop_time.restype = c_int

    class StopTimeSolver(CVodeSolver):  # type: ignore[misc]
        """CVodeSolver that stops exactly at ``t_next`` and turns model errors into a clean stop."""

        failure: BaseException | None = None

        def __init__(self, **kwargs: Any) -> None:
            super().__init__(**kwargs)
            self.nominal = np.ones(self.nx)
            self._read_nominals()
            # the Newton matrix's difference quotients call the FMU directly (not through FMPy's wrappers)
            self.context = cvode_context(fmu, self.nx, self.nz, self.discrete)
            set_user_data(self.cvode_mem, ctypes.addressof(self.context))
            self.newton = NewtonSystem(self.cvode_mem, self.sunctx, self.x, self.A, self.nx, self.nominal,
                                       self.context)

        def _read_nominals(self) -> None:
            if not self.discrete:
                self.get_nominals(self.nominal.ctypes.data_as(POINTER(c_double)), self.nx)

        def reset(self, time: float) -> None:
            self._read_nominals()
            self.newton.before_reinit()
            super().reset(time)

        def __del__(self) -> None:
            super().__del__()
            self.newton.free()

        def f(self, t: float, y: Any, ydot: Any, user_data: Any) -> int:
            try:
                return super().f(t, y, ydot, user_data)
            except Exception as exc:  # an FMI error inside CVODE's callback: stop CVODE, re-raise after
                self.failure = exc
                return -1

        def g(self, t: float, y: Any, gout: Any, user_data: Any) -> int:
            try:
                return super().g(t, y, gout, user_data)
            except Exception as exc:
                self.failure = exc
                return -1

        def advance(self, t_next: float) -> tuple[bool, np.ndarray, float]:
            self.failure = None
            if not self.discrete:
                self.get_x(self.px, self.nx)
            set_stop_time(self.cvode_mem, t_next)
            t_ret = realtype(0.0)
            flag = CVode(self.cvode_mem, t_next, self.x, byref(t_ret), CV_NORMAL)
            if self.failure is not None:
                raise self.failure
            if not self.discrete:
                self.set_x(self.px, self.nx)
            roots = np.zeros(self.nz, dtype=np.int32)
            if flag == CV_ROOT_RETURN:
                CVodeGetRootInfo(self.cvode_mem, np.ctypeslib.as_ctypes(roots))
            elif flag < 0:
                info = self.error_info or (flag, "CVode", "", "")
                raise RuntimeError(f"CVODE failed (code {info[0]}) in {info[1]}: {info[3]}")
            return flag == CV_ROOT_RETURN, roots, t_ret.value

    return StopTimeSolver(nx=nx, nz=nz, get_x=fmu.getContinuousStates, set_x=fmu.setContinuousStates,
                          get_dx=fmu.getDerivatives, get_z=fmu.getEventIndicators,
                          get_nominals=fmu.getNominalsOfContinuousStates, set_time=fmu.setTime, input=NoInput(),
                          startTime=start, maxStep=max_step, relativeTolerance=rtol, maxNumSteps=100000)


class _PlantBase:
    """Value access shared by both interfaces."""

    instance: FMU2Model | FMU2Slave
    calls: Calls

    def __init__(self, fmu: FmuFile, logbook: LogBook) -> None:
        self.fmu = fmu
        self.logbook = logbook
        self.time = 0.0
        self.events: list[Event] = []
        # the value every input holds now: its start value until the master sets it
        self.current_inputs: dict[str, Any] = {p.name: start_value(p.type, p.start) for p in fmu.ports.values()
                                               if p.causality == "input"}
        self.input_version = 0  # counts the changes of current_inputs (the recorder re-reads them then)
        self._input_names: list[str] = []
        self._held: list[Any] = []
        self._setter: InputSetter | None = None

    def set_values(self, values: dict[str, Any]) -> None:
        set_values(self.calls, self.fmu.ports, values)

    def bind_inputs(self, names: list[str]) -> None:
        """The inputs ``set_input_values`` takes, in its order."""
        self._input_names = list(names)
        self._setter = InputSetter(self.calls, self.fmu.ports, self._input_names)
        self._held = [self.current_inputs.get(name) for name in self._input_names]  # as current_inputs has them
        self._positions = range(len(names))

    def set_input_values(self, values: list[Any]) -> bool:
        """Sets the bound inputs, given in their order, that differ from the values they hold (held != new);
        returns whether any did (else no FMI call was made and the outputs are as they were)."""
        assert self._setter is not None
        held = self._held
        if not any(map(ne, held, values)):
            return False
        changed = list(compress(self._positions, map(ne, held, values)))
        current, names = self.current_inputs, self._input_names
        for i in changed:
            held[i] = current[names[i]] = values[i]
        self.input_version += 1
        self._apply_inputs(changed, values)
        return True

    def _apply_inputs(self, changed: list[int], values: list[Any]) -> None:
        """Sets the bound inputs ``changed`` (indices, ascending) to their ``values``."""
        raise NotImplementedError

    def reason(self, what: str, exc: BaseException) -> str:
        detail = self.logbook.last_problem()
        return f"{what}: {exc}" + (f" ({detail})" if detail else "")


class MePlant(_PlantBase):
    """The plant's Model Exchange interface integrated with CVODE between communication points."""

    def __init__(self, fmu: FmuFile, logbook: LogBook, instance_name: str = "plant") -> None:
        super().__init__(fmu, logbook)
        self.instance = instantiate(fmu, "model_exchange", instance_name, logbook)
        self.calls: ModelCalls = ModelCalls(self.instance)  # type: ignore[arg-type]
        description = fmu.description
        self.nx = description.numberOfContinuousStates
        self.nz = description.numberOfEventIndicators
        self.needs_completed_step = bool(description.modelExchange.needsCompletedIntegratorStep)
        self.next_time_event: float | None = None
        self.solver: Any = None
        # the indicators at the last (re)start and now: buffers kept in place (the C pass holds their addresses)
        self.z_prev = np.zeros(self.nz)
        self._z = np.zeros(self.nz)
        self._native: NativePass | None = None  # when the solver offers it
        self._discrete_inputs = {p.name for p in fmu.ports.values()
                                 if p.causality == "input" and (p.type != "Real" or p.variability == "discrete")}

    def initialize(self, parameters: dict[str, Any], inputs: dict[str, Any], start: float, stop: float,
                   tolerance: float, max_step: float | None) -> None:
        fmu = self.instance
        fmu.setupExperiment(tolerance=tolerance, startTime=start, stopTime=stop)
        self.set_values(parameters)
        fmu.enterInitializationMode()
        self.set_values(inputs)
        self.current_inputs.update(inputs)
        self.input_version += 1
        fmu.exitInitializationMode()
        self.time = start
        self._event_iteration()
        fmu.enterContinuousTimeMode()
        self._solver_settings = (max_step or math.inf, tolerance)
        self.restart_integrator()

    def restart_integrator(self) -> None:
        """A new integrator from the FMU's states at ``self.time``, with nothing kept from before (no Newton
        matrix): after initialization, and where a saved state is restored (``orchestrator.master_state``)."""
        self.solver = None  # the old one (and its C pass) freed first
        self._native = None
        max_step, tolerance = self._solver_settings
        self.solver = _make_solver(self.nx, self.nz, self.calls, self.time, max_step, tolerance)
        native_pass = getattr(self.solver, "native_pass", None)
        self._native = native_pass(self.needs_completed_step, self._z, self.z_prev) if native_pass else None
        self._restarted()

    def _indicators(self) -> np.ndarray:
        """The indicators now, into the buffer ``_z``."""
        if self.nz:
            self.calls.event_indicators(self._z)
        return self._z

    def _restarted(self, indicators_read: bool = False) -> None:
        """z_prev: the indicators at this (re)start (already in ``_z`` when ``indicators_read``)."""
        np.copyto(self.z_prev, self._z if indicators_read else self._indicators())

    def _event_iteration(self) -> None:
        """In Event Mode: newDiscreteStates until converged; raises PlantStop on terminate."""
        while True:
            (needed, terminate, _nominals_changed, _values_changed, defined,
             next_time) = self.instance.newDiscreteStates()
            if terminate:
                raise self._terminated()
            if not needed:
                break
        self.next_time_event = float(next_time) if defined else None

    def _handle_event(self, kinds: list[str], on_event: Callable[[float], bool | None] | None = None) -> bool:
        """The event iteration at ``self.time``; returns what ``on_event`` returned (true: stop there)."""
        self.instance.enterEventMode()
        self._event_iteration()
        self.instance.enterContinuousTimeMode()
        for kind in kinds:
            self.events.append(Event(self.time, kind))
        self.solver.reset(self.time)
        self._restarted()
        return bool(on_event(self.time)) if on_event is not None else False

    def _apply_inputs(self, changed: list[int], values: list[Any]) -> None:
        """The inputs held over the next interval: a changed discrete one is set in Event Mode, changed continuous
        ones in Continuous-Time Mode with the indicators compared after; then the integrator restarts."""
        setter, names, discrete = self._setter, self._input_names, self._discrete_inputs
        assert setter is not None
        if any(names[i] in discrete for i in changed):
            self.instance.enterEventMode()
            setter.set(changed, values)
            self._event_iteration()
            self.instance.enterContinuousTimeMode()
            self.events.append(Event(self.time, "input"))
        else:
            setter.set(changed, values)
            if self._native is not None:  # the rest in C, with the same calls
                if self._native.input_restart(self.time):
                    self._handle_event(["input"])
                return
            z_now = self._indicators()
            if ((z_now > 0) != (self.z_prev > 0)).any():
                self._handle_event(["input"])
                return
            self.solver.reset(self.time)  # reads states and nominals only: the indicators stay z_now
            self._restarted(indicators_read=True)
            return
        self.solver.reset(self.time)
        self._restarted()

    def _terminated(self) -> PlantStop:
        return PlantStop("terminated", f"the plant requested termination at t = {self.time:.6g} s", self.time)

    def _pass(self, target: float, t_next: float, time_event: bool) -> list[str]:
        """One pass of ``advance``'s loop: integrates to ``target`` (or to a root before it), then the step
        and state events found there, and the time event due there; returns their kinds."""
        calls = self.calls
        if _close(target, self.time):  # a time event due now: no integration needed
            root, t_reached = False, self.time
        else:
            root, _roots, t_reached = self.solver.advance(target)
        self.time = target if not root else t_reached
        if not root and time_event and _close(self.time, t_next):
            self.time = t_next
        calls.set_time(self.time)
        kinds: list[str] = []
        if root:
            kinds.append("state")
            time_event = time_event and _close(self.time, target)
        if self.needs_completed_step:
            enter, terminate = calls.completed_integrator_step()
            if terminate:
                raise self._terminated()
            if enter:
                kinds.append("step")
        if time_event:
            kinds.append("time")
        if not root and self.nz:
            z_now = self._indicators()
            if ((z_now > 0) != (self.z_prev > 0)).any():
                kinds.append("state")
        return kinds

    def advance(self, t_next: float, on_event: Callable[[float], bool | None] | None = None) -> list[Event]:
        """Integrates to exactly ``t_next``, handling every event on the way (and one that lands on t_next);
        ``on_event(t)`` is called after each event strictly inside the interval, and when it returns true the
        plant stops there (``self.time`` < t_next; a later ``advance`` goes on from there). A pass that
        integrates runs in C when the solver offers it (``DirectCvode.native_pass``)."""
        first = len(self.events)
        count = 0
        calls = self.calls
        fast_pass = self._native.run if self._native is not None else None
        while True:
            if _close(self.time, t_next) or self.time > t_next:
                break
            target = t_next
            time_event = False
            if self.next_time_event is not None and self.next_time_event <= t_next + TIME_EPS * max(1.0, t_next):
                if not _close(self.next_time_event, t_next):
                    target = max(self.next_time_event, self.time)
                time_event = True
            if fast_pass is not None and not _close(target, self.time):  # this pass in C, with the same calls
                done = fast_pass(target, math.nan if time_event else t_next)
                self.time = done.time
                if done.finished:  # at t_next, nothing to handle, and the last call below made
                    return self.events[first:]
                if done.terminate:
                    raise self._terminated()
                time_event = time_event and (not done.root or _close(self.time, target))
                kinds = ["state"] * done.root + ["step"] * done.enter + ["time"] * time_event \
                    + ["state"] * done.crossed
            else:
                kinds = self._pass(target, t_next, time_event)
            if kinds:
                if self._handle_event(kinds, on_event if not _close(self.time, t_next) else None):
                    return self.events[first:]
                count += 1
                if count > MAX_EVENTS_PER_INTERVAL:
                    raise PlantStop("failed", f"more than {MAX_EVENTS_PER_INTERVAL} events before t = {t_next} s "
                                    f"(chattering at t = {self.time:.9g} s?)", self.time)
        self.time = t_next
        calls.set_time(t_next)
        return self.events[first:]

    def terminate(self) -> None:
        self.instance.terminate()

    def free(self) -> None:
        self.instance.freeInstance()


class CsPlant(_PlantBase):
    """The plant's own Co-Simulation interface: one doStep per communication interval."""

    def __init__(self, fmu: FmuFile, logbook: LogBook, instance_name: str = "plant") -> None:
        super().__init__(fmu, logbook)
        self.instance = instantiate(fmu, "co_simulation", instance_name, logbook)
        self.calls: SlaveCalls = SlaveCalls(self.instance)  # type: ignore[arg-type]
        self._step = np.zeros(2)  # t, h of the doStep
        self._step_view = memoryview(self._step)
        self._step_calls = CallList([self.calls.step_call(self._step)]) if self.calls.raw else None

    def initialize(self, parameters: dict[str, Any], inputs: dict[str, Any], start: float, stop: float,
                   tolerance: float, max_step: float | None) -> None:
        self.instance.setupExperiment(tolerance=tolerance, startTime=start, stopTime=stop)
        self.set_values(parameters)
        self.instance.enterInitializationMode()
        self.set_values(inputs)
        self.current_inputs.update(inputs)
        self.input_version += 1
        self.instance.exitInitializationMode()
        self.time = start

    def _apply_inputs(self, changed: list[int], values: list[Any]) -> None:
        assert self._setter is not None
        self._setter.set(changed, values)

    def advance(self, t_next: float, on_event: Callable[[float], bool | None] | None = None) -> list[Event]:
        try:
            if self._step_calls is not None:  # the direct call, as SlaveCalls.do_step makes it
                step = self._step_view
                step[0] = self.time
                step[1] = t_next - self.time
                self._step_calls.run()
            else:
                self.calls.do_step(self.time, t_next - self.time)
        except FMICallException as exc:
            if exc.status != fmi2Discard:
                raise
            raise self.discarded() from None
        self.time = t_next
        return []

    def discarded(self) -> PlantStop:
        """After a discarded doStep: the run ends where the FMU stopped (for the plant: a fall with
        stop_on_fall)."""
        stopped = self.instance.getRealStatus(fmi2LastSuccessfulTime)
        self.time = stopped
        return PlantStop("terminated", f"the plant stopped its step at t = {stopped:.6g} s", stopped)

    def terminate(self) -> None:
        self.instance.terminate()

    def free(self) -> None:
        self.instance.freeInstance()


def make_plant(fmu: FmuFile, interface: str, logbook: LogBook) -> MePlant | CsPlant:
    return MePlant(fmu, logbook) if interface == "model_exchange" else CsPlant(fmu, logbook)



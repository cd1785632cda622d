"""Fast FMI 2.0 calls for the master's hot path.

FMPy's wrappers (``getReal`` and friends) build ctypes arrays and Python lists on every call and go through a
generic status check. Here the FMU's C functions are called directly through ctypes prototypes with plain
pointer arguments, value-reference arrays built once and numpy buffers reused (the calls that belong
together, such as all reads of a ``Block``, through one ``batch.CallList``); every status above fmi2Warning
raises FMPy's ``FMICallException`` exactly as FMPy's wrappers do, so errors look the same.

``ORCHESTRATOR_FMI=fmpy`` in the environment (or ``raw=False``) routes every call through FMPy's wrappers
instead: the same values through a different code path, which the tests compare against. An instance with
an ``fmiCallLogger`` always uses FMPy's wrappers (so that every call is logged).
"""

from __future__ import annotations

import os
from ctypes import CFUNCTYPE, addressof, c_double, c_int, c_size_t, c_uint, c_void_p, cast
from dataclasses import replace
from typing import Any, TypeAlias

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave

from orchestrator import beacon
from orchestrator.batch import Call, CallList
from orchestrator.fmu import Port

Instance: TypeAlias = FMU2Model | FMU2Slave
FMI2_WARNING = 1
KINDS = ("Real", "Integer", "Boolean", "String")

_GET_SET = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p)  # fmi2Get/SetReal, ..., vectors of states
_GET_SET_VEC = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t)  # fmi2SetContinuousStates(c, x, nx) and the like
_SET_TIME = CFUNCTYPE(c_int, c_void_p, c_double)
_DO_STEP = CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int)
_COMPLETED = CFUNCTYPE(c_int, c_void_p, c_int, c_void_p, c_void_p)


def raw_default() -> bool:
    return os.environ.get("ORCHESTRATOR_FMI", "raw").strip().lower() != "fmpy"


def kind_of(port: Port) -> str:
    return "Integer" if port.type == "Enumeration" else port.type


def check(function: str, status: int) -> None:
    if status > FMI2_WARNING:
        raise FMICallException(function=function, status=status)


class Calls:
    """Direct calls of one instance's FMI functions (``raw``), or FMPy's wrappers."""

    def __init__(self, instance: Instance, raw: bool | None = None) -> None:
        self.instance = instance
        self.raw = (raw_default() if raw is None else raw) and getattr(instance, "fmiCallLogger", None) is None
        self.component = instance.component
        self.setters: dict[str, Any] = {}

    def function(self, name: str, prototype: Any) -> Any:
        """The C function ``name`` with a prototype of plain pointers (ints) and numbers."""
        functions = self.instance._functions  # FMPy's loaded ctypes functions
        return prototype(cast(functions[name], c_void_p).value)


class Block:
    """A fixed set of variables of one instance read with one call per type into numpy buffers.

    ``real``, ``integer``, ``boolean`` hold the values (float64, int32, int32: fmi2Boolean is a C int);
    ``where[name] = (kind, index)``; ``value(name)`` gives the Python value FMPy's wrappers would give
    (float, int, int for Boolean, str), and so does ``views[kind][index]`` (memoryviews of the buffers; the
    list of strings), without a lookup by name. ``read_calls``: the direct calls ``read`` makes."""

    def __init__(self, calls: Calls, ports: dict[str, Port], names: list[str]) -> None:
        self.calls = calls
        self.names: dict[str, list[str]] = {kind: [] for kind in KINDS}
        for name in dict.fromkeys(names):
            self.names[kind_of(ports[name])].append(name)
        self.refs = {kind: [ports[n].value_reference for n in self.names[kind]] for kind in KINDS}
        self.where: dict[str, tuple[str, int]] = {n: (kind, i) for kind in KINDS for i, n in enumerate(self.names[kind])}
        self.real = np.zeros(len(self.names["Real"]), dtype=np.float64)
        self.integer = np.zeros(len(self.names["Integer"]), dtype=np.int32)
        self.boolean = np.zeros(len(self.names["Boolean"]), dtype=np.int32)
        self.string: list[str] = [""] * len(self.names["String"])
        self.views: dict[str, Any] = {"Real": memoryview(self.real), "Integer": memoryview(self.integer),
                                      "Boolean": memoryview(self.boolean), "String": self.string}
        self._vr = {kind: np.asarray(self.refs[kind], dtype=np.uint32) for kind in ("Real", "Integer", "Boolean")}
        self.read_calls: list[Call] = []
        if calls.raw:
            for kind, buffer in (("Real", self.real), ("Integer", self.integer), ("Boolean", self.boolean)):
                if len(buffer):
                    name = f"fmi2Get{kind}"
                    self.read_calls.append(Call(name, calls.function(name, _GET_SET), calls.component,
                                                self._vr[kind].ctypes.data, len(buffer), buffer.ctypes.data))
        self._reads = CallList(self.read_calls)
        # the fastest callable that reads: the CallList itself when there is nothing else to do
        self.fast_read = self._reads.run if calls.raw and not self.string else self.read

    def read(self) -> None:
        calls = self.calls
        if calls.raw:
            self._reads.run()
        else:
            instance = calls.instance
            if len(self.real):
                self.real[:] = instance.getReal(self.refs["Real"])
            if len(self.integer):
                self.integer[:] = instance.getInteger(self.refs["Integer"])
            if len(self.boolean):
                self.boolean[:] = instance.getBoolean(self.refs["Boolean"])
        if self.string:
            self.string[:] = calls.instance.getString(self.refs["String"])

    def value(self, name: str) -> Any:
        kind, i = self.where[name]
        if kind == "Real":
            return float(self.real[i])
        if kind == "Integer":
            return int(self.integer[i])
        if kind == "Boolean":
            return int(self.boolean[i])
        return self.string[i]

    def as_dict(self) -> dict[str, Any]:
        return {name: self.value(name) for name in self.where}


class Writer:
    """Sets a fixed set of variables (given as a dict with exactly these names) with cached reference arrays:
    one call when they are all Real (a controller's sensed inputs), else ``set_values``. When they are all
    Real (``all_real``), ``view[i]`` is the value of ``names[i]`` that ``call`` sets."""

    def __init__(self, calls: Calls, ports: dict[str, Port], names: list[str]) -> None:
        self.calls = calls
        self.ports = ports
        self.names = list(dict.fromkeys(names))
        self.all_real = bool(self.names) and all(kind_of(ports[n]) == "Real" for n in self.names) and calls.raw
        if self.all_real:
            self._vr = np.asarray([ports[n].value_reference for n in self.names], dtype=np.uint32)
            self._values = np.zeros(len(self.names), dtype=np.float64)
            self._function = calls.function("fmi2SetReal", _GET_SET)
            self._args = (self._vr.ctypes.data, len(self.names), self._values.ctypes.data)
            self.view = memoryview(self._values)
            self.call = Call("fmi2SetReal", self._function, calls.component, *self._args)

    def write(self, values: dict[str, Any]) -> None:
        if not self.all_real or len(values) != len(self.names):
            set_values(self.calls, self.ports, values)
            return
        buffer = self._values
        for i, name in enumerate(self.names):
            buffer[i] = float(values[name])
        refs, n, data = self._args
        beacon.enter(self.calls.component, "fmi2SetReal")
        status = self._function(self.calls.component, refs, n, data)
        beacon.leave()
        if status > FMI2_WARNING:
            raise FMICallException(function="fmi2SetReal", status=status)


def set_values(calls: Calls, ports: dict[str, Port], values: dict[str, Any]) -> None:
    """Sets variables by name (Real as float, Integer rounded, Boolean, String), one call per type."""
    groups: dict[str, tuple[list[int], list[Any]]] = {}
    for name, value in values.items():
        port = ports[name]
        refs, vals = groups.setdefault(kind_of(port), ([], []))
        refs.append(port.value_reference)
        vals.append(value)
    instance = calls.instance
    for kind, (refs, vals) in groups.items():
        if kind == "Real":
            converted: list[Any] = [float(v) for v in vals]
        elif kind == "Integer":
            converted = [int(round(float(v))) for v in vals]
        elif kind == "Boolean":
            converted = [bool(v) for v in vals]
        else:
            instance.setString(refs, [str(v) for v in vals])
            continue
        if calls.raw:
            _raw_set(calls, kind, refs, converted)
        elif kind == "Real":
            instance.setReal(refs, converted)
        elif kind == "Integer":
            instance.setInteger(refs, converted)
        else:
            instance.setBoolean(refs, converted)


class InputSetter:
    """Sets some of a fixed list of variables by index: one call per type, in the order of the first index of
    each type, with the values converted as ``set_values`` converts them; the same calls ``set_values`` makes
    for the dict of these names and values, with reference and value arrays built once (and one CallList per
    order of the types)."""

    def __init__(self, calls: Calls, ports: dict[str, Port], names: list[str]) -> None:
        self.calls = calls
        self.ports = ports
        self.names = names
        kinds = [kind_of(ports[n]) for n in names]
        self.direct = calls.raw and "String" not in kinds
        if not self.direct:
            return
        # per type: the call, and memoryviews of its reference and value arrays
        self._calls: dict[str, Call] = {}
        self._views: dict[str, tuple[memoryview, memoryview]] = {}
        self._arrays: list[np.ndarray] = []
        for kind in dict.fromkeys(kinds):
            size = kinds.count(kind)
            refs = np.zeros(size, dtype=np.uint32)
            values = np.zeros(size, dtype=np.float64 if kind == "Real" else np.int32)
            self._arrays += [refs, values]
            name = f"fmi2Set{kind}"
            self._calls[kind] = Call(name, calls.function(name, _GET_SET), calls.component, refs.ctypes.data, 0,
                                     values.ctypes.data)
            self._views[kind] = (memoryview(refs), memoryview(values))
        # per name: its type, value reference, conversion (0 Real, 1 Integer, 2 Boolean)
        self._plan = [(kind, ports[n].value_reference, ("Real", "Integer", "Boolean").index(kind))
                      for n, kind in zip(names, kinds)]
        self._lists: dict[tuple[str, ...], CallList] = {}

    def set(self, indices: list[int], values: list[Any]) -> None:
        """Sets ``names[i]`` to ``values[i]`` for every i in ``indices`` (ascending)."""
        if not self.direct:
            set_values(self.calls, self.ports, {self.names[i]: values[i] for i in indices})
            return
        plan, views = self._plan, self._views
        counts: dict[str, int] = {}  # in the order of first use
        for i in indices:
            kind, ref, conversion = plan[i]
            n = counts.get(kind, 0)
            ref_view, value_view = views[kind]
            ref_view[n] = ref
            value = values[i]
            value_view[n] = float(value) if conversion == 0 else (int(round(float(value))) if conversion == 1
                                                                  else int(bool(value)))
            counts[kind] = n + 1
        order = tuple(counts)
        calls = self._lists.get(order)
        if calls is None:
            calls = self._lists[order] = CallList([replace(self._calls[kind]) for kind in order])
        for position, kind in enumerate(order):
            calls.set_count(position, counts[kind])
        calls.run()


def _raw_set(calls: Calls, kind: str, refs: list[int], values: list[Any]) -> None:
    name = f"fmi2Set{kind}"
    function = calls.setters.get(name)
    if function is None:
        function = calls.setters[name] = calls.function(name, _GET_SET)
    n = len(refs)
    vr = (c_uint * n)(*refs)
    if kind == "Real":
        buffer: Any = (c_double * n)(*values)
    else:
        buffer = (c_int * n)(*[int(v) for v in values])
    beacon.enter(calls.component, name)
    check(name, function(calls.component, addressof(vr), n, addressof(buffer)))
    beacon.leave()


class ModelCalls(Calls):
    """The Model-Exchange calls of the integration loop."""

    def __init__(self, instance: FMU2Model, raw: bool | None = None) -> None:
        super().__init__(instance, raw)
        if self.raw:
            self.set_time_fn = self.function("fmi2SetTime", _SET_TIME)
            self.set_x_fn = self.function("fmi2SetContinuousStates", _GET_SET_VEC)
            self.get_x_fn = self.function("fmi2GetContinuousStates", _GET_SET_VEC)
            self.get_dx_fn = self.function("fmi2GetDerivatives", _GET_SET_VEC)
            self.get_z_fn = self.function("fmi2GetEventIndicators", _GET_SET_VEC)
            self.get_nominals_fn = self.function("fmi2GetNominalsOfContinuousStates", _GET_SET_VEC)
            self.completed_fn = self.function("fmi2CompletedIntegratorStep", _COMPLETED)
            self._enter = c_int(0)
            self._terminate = c_int(0)
            self._p_enter = addressof(self._enter)
            self._p_terminate = addressof(self._terminate)

    def set_time(self, time: float) -> None:
        if self.raw:
            beacon.enter(self.component, "fmi2SetTime")
            check("fmi2SetTime", self.set_time_fn(self.component, time))
            beacon.leave()
        else:
            self.instance.setTime(time)

    def event_indicators(self, z: np.ndarray) -> None:
        if self.raw:
            beacon.enter(self.component, "fmi2GetEventIndicators")
            check("fmi2GetEventIndicators", self.get_z_fn(self.component, z.ctypes.data, len(z)))
            beacon.leave()
        else:
            from ctypes import POINTER

            self.instance.getEventIndicators(z.ctypes.data_as(POINTER(c_double)), len(z))

    def completed_integrator_step(self) -> tuple[bool, bool]:
        if self.raw:
            beacon.enter(self.component, "fmi2CompletedIntegratorStep")
            check("fmi2CompletedIntegratorStep",
                  self.completed_fn(self.component, 1, self._p_enter, self._p_terminate))
            beacon.leave()
            return self._enter.value != 0, self._terminate.value != 0
        enter, terminate = self.instance.completedIntegratorStep()
        return bool(enter), bool(terminate)



class SlaveCalls(Calls):
    """The Co-Simulation doStep."""

    def __init__(self, instance: FMU2Slave, raw: bool | None = None) -> None:
        super().__init__(instance, raw)
        if self.raw:
            self.do_step_fn = self.function("fmi2DoStep", _DO_STEP)

    def step_call(self, step: np.ndarray) -> Call:
        """The direct doStep call of a ``CallList``, with t = step[0], h = step[1] (a float64 array kept alive)."""
        assert self.raw and step.dtype == np.float64 and step.size == 2
        return Call("fmi2DoStep", self.do_step_fn, self.component, step.ctypes.data, 0, 0, step=True)

    def do_step(self, t: float, h: float) -> None:
        if self.raw:
            beacon.enter(self.component, "fmi2DoStep")
            status = self.do_step_fn(self.component, t, h, 1)
            beacon.leave()
            if status > FMI2_WARNING:
                raise FMICallException(function="fmi2DoStep", status=status)
        else:
            self.instance.doStep(currentCommunicationPoint=t, communicationStepSize=h)

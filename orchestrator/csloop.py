"""The master's loop with a Co-Simulation plant, in C (``csloop.c``, built at install time: ``cbuild``).

With a Co-Simulation plant a communication step is little more than its FMI calls and the plant's doStep, so
the interpreter work of a Python loop around them (reading buffers, the sensor stages, the schedules, the input
comparison, the row) is a large share of the run's wall time. ``CsLoop`` hands the loop of
``orchestrator.master`` to C: the same FMI calls in the same order, the same arithmetic (``-ffp-contract=off``
is not needed: the module is built without FMA instructions), so ``result.csv`` is byte-identical to the
Python loop's (``tests/test_orch_fast_paths.py``). C returns to Python for what needs Python: a full block of
rows (the recorder writes it), the progress display, the fall, the end, a failed call.

It runs when everything of the run is of a kind it knows: the plant and every controller on the direct calls
(``orchestrator.fmi``), every controller's inputs Real (``_Controller.direct``), schedules and inputs of
numbers, recorded columns from buffers; every sensor stage is. The
IIR filters (lowpass, butterworth) compute what ``scipy.signal.lfilter`` computes, in its order of
operations. Otherwise, or without the compiled module, the Python loop runs.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from ctypes import addressof
from typing import TYPE_CHECKING, Any

import numpy as np
from fmpy.fmi1 import FMICallException

from orchestrator import batch, cbuild, cstructs, intent
from orchestrator.fmi import _GET_SET, kind_of
from orchestrator.sensors import NotInC

if TYPE_CHECKING:
    from orchestrator.master import Master

END, FELL, BLOCK, PROGRESS, FAILED, DISCARD = range(6)
LIST_READ, LIST_REREAD, LIST_SET, LIST_STEP = -1, -2, -3, -4
SET_TYPES = ("Real", "Integer", "Boolean")
# what C's timing (``CsLoop.timing``) adds up, in the order of its seconds
TIMES = ("plant_io", "sensor_stage", "controller_steps", "controller_io", "recording", "plant_cs_doStep")


# the structs of csloop.c, as it describes them (each declared once there: cstruct.h)
_module = cbuild.load("csloop")
_structs = cstructs.structures(_module.describe())
Cell, Stage, Chain, Source, Controller, Input, Schedule, Program = (
    _structs[name] for name in ("Cell", "Stage", "Chain", "Source", "Controller", "Input", "Schedule", "Program"))


class Unsupported(Exception):
    """Something of the run the C loop does not do (the Python loop runs instead)."""


def _number(value: Any) -> float:
    if isinstance(value, bool | int | float):
        return float(value)
    raise Unsupported(f"a value {value!r} that is not a number")


def _cell(values: Any, index: int) -> Cell:
    """The cell ``values[index]`` of a buffer view (a memoryview of a float64 or int32 numpy buffer)."""
    array = np.asarray(values)
    if array.dtype not in (np.float64, np.int32) or not array.flags.c_contiguous:
        raise Unsupported("a buffer that is not float64 or int32")
    return Cell(array.ctypes.data, int(array.dtype == np.int32), index)


class CsLoop:
    """The program of one run's loop (``build``), and ``run`` that goes on with it from step k."""

    def __init__(self, master: Master, module: Any) -> None:
        self.master = master
        self.module = module
        self._keep: list[Any] = []  # every buffer and table the program points to
        self._then: list[Any] = []  # the stages' steps once the C loop is sure to run
        plan, scenario = master.plan, master.scenario
        plant = master.plant
        p = self.program = Program()
        p.t0, p.h, p.n_steps = scenario.start_time, plan.base_step, plan.n_steps
        p.progress = int(master.progress is not None and getattr(master.progress, "enabled", True))
        reads = master.plant_reader._reads
        if master.plant_reader.string or not plant.calls.raw:
            raise Unsupported("the plant's String outputs or FMPy's wrappers")
        p.reads, p.n_reads = self._table(reads), len(reads.calls)
        if master._fall_flag is not None:
            values, index = master._fall_flag
            cell = _cell(values, index)
            if not cell.is_int:
                raise Unsupported("a fallen output that is not Boolean")
            p.fall_flag = cell.buffer + 4 * index
        self.chains = list(master.chains.values())
        chain_index = {id(chain): i for i, chain in enumerate(self.chains)}
        self._chains = (Chain * max(len(self.chains), 1))()
        for i, (chain, values, index) in enumerate(master._sensors):
            assert chain is self.chains[i]
            stages = (Stage * max(len(chain.stages), 1))()
            for j, stage in enumerate(chain.stages):
                self._stage(stages[j], stage)
            self._keep.append(stages)
            self._chains[i] = Chain(_cell(values, index), addressof(stages), len(chain.stages), math.nan)
        p.chains, p.n_chains = addressof(self._chains), len(self.chains)
        self._controllers(master, chain_index)
        self._inputs(master)
        self._row(master, chain_index)
        step_calls = plant._step_calls
        if step_calls is None:
            raise Unsupported("the plant's doStep through FMPy")
        p.step_call, p.step = self._table(step_calls), plant._step.ctypes.data
        self._changes = 0
        # last, when nothing can be refused any more (a noise stage's normal samples, one per step, drawn now)
        for then in self._then:
            then(plan.n_steps)

    # ---- the program ------------------------------------------------------------------------------------
    def _table(self, calls: batch.CallList) -> int:
        self._keep.append(calls)
        return calls.address

    def _array(self, values: list[float], dtype: Any = np.float64) -> int:
        array = np.ascontiguousarray(values, dtype=dtype)
        self._keep.append(array)
        return int(array.ctypes.data) if array.size else 0

    def _stage(self, target: Stage, stage: Any) -> None:
        if not stage.C_KIND:
            raise Unsupported(f"the sensor stage {stage.kind or type(stage).__name__}, which has no C implementation")
        target.kind = stage.C_KIND
        try:
            then = stage.to_c(target, self._array)
        except NotInC as exc:
            raise Unsupported(str(exc)) from None
        if then is not None:
            self._then.append(then)

    def _controllers(self, master: Master, chain_index: dict[int, int]) -> None:
        controllers = master._controller_list
        self._controller_table = (Controller * max(len(controllers), 1))()
        self._positions: list[dict[tuple[int, int], int]] = []
        for c, controller in enumerate(controllers):
            if not controller.direct or controller.step_calls is None:
                raise Unsupported(f"controller '{controller.plan.name}' has inputs that are not all Real")
            sources = (Source * max(len(controller.sources), 1))()
            for i, chain, values, index, real, gain, offset in controller.sources:
                cell = Cell() if chain is not None else _cell(values, index)
                sources[i] = Source(chain_index[id(chain)] if chain is not None else -1, cell, int(real), gain, offset)
            self._keep.append(sources)
            reader = controller.reader
            entry = Controller(ratio=controller.ratio, cells=np.asarray(controller.writer.view).ctypes.data,
                               sources=addressof(sources), n_sources=len(controller.sources),
                               step=controller.step_time.ctypes.data, calls=self._table(controller.step_calls),
                               n_calls=len(controller.step_calls.calls), delay=controller.plan.delay_steps,
                               real=reader.real.ctypes.data, integer=reader.integer.ctypes.data,
                               boolean=reader.boolean.ctypes.data, n_real=len(reader.real),
                               n_int=len(reader.integer), n_bool=len(reader.boolean))
            self._positions.append({(0, i): i for i in range(len(reader.real))}
                                   | {(1, i): len(reader.real) + i for i in range(len(reader.integer))}
                                   | {(2, i): len(reader.real) + len(reader.integer) + i
                                      for i in range(len(reader.boolean))})
            if entry.delay > 0:
                # the outputs after initialization in every slot: what the plant sees for the first steps
                first = [*controller.reader.real.tolist(), *controller.reader.integer.tolist(),
                         *controller.reader.boolean.tolist()]
                entry.ring = self._array(first * (entry.delay + 1))
                entry.applied = entry.ring
            self._controller_table[c] = entry
        p = self.program
        p.controllers, p.n_controllers = addressof(self._controller_table), len(controllers)

    def _inputs(self, master: Master) -> None:
        plant, p = master.plant, self.program
        names = master._input_names
        ports = plant.fmu.ports
        setter = plant._setter
        if setter is None or not setter.direct:
            raise Unsupported("the plant's inputs through FMPy")
        controllers = master._controller_list
        columns = {name: column for column, name in master.rows.driven_inputs}
        schedules = master._schedule_list
        self._schedule_table = (Schedule * max(len(schedules), 1))()
        for s, schedule in enumerate(schedules):
            events = schedule.events
            self._schedule_table[s] = Schedule(
                self._array([e.start for e in events]), self._array([e.end for e in events]),
                self._array([_number(e.value) for e in events]), self._array([_number(v) for v in schedule._before]),
                len(events), _number(schedule._final), schedule._cursor, schedule._since, intent.EPS)
        p.schedules, p.n_schedules = addressof(self._schedule_table), len(schedules)
        self._input_table = (Input * max(len(names), 1))()
        for i, name in enumerate(names):
            port = ports[name]
            kind = kind_of(port)
            if kind not in SET_TYPES:
                raise Unsupported(f"the plant input {name} of type {kind}")
            entry = Input(schedule=-1, controller=-1, position=-1, type=SET_TYPES.index(kind),
                          vr=port.value_reference, held=_number(plant._held[i]), cell=columns.get(name, -1))
            if i < len(schedules):
                entry.schedule = i
            else:
                controller, kind_index, index, real, gain, offset = master._plant_links[i - len(schedules)]
                c = controllers.index(controller)
                entry.controller, entry.real, entry.gain, entry.offset = c, int(real), gain, offset
                if controller.plan.delay_steps > 0:
                    entry.position = self._positions[c][(kind_index, index)]
                else:
                    entry.source = _cell(controller.outputs[kind_index], index)
            self._input_table[i] = entry
        p.inputs, p.n_inputs = addressof(self._input_table), len(names)
        calls = plant.calls
        for t, kind in enumerate(SET_TYPES):
            p.set_function[t] = batch.address(calls.function(f"fmi2Set{kind}", _GET_SET))
        p.component = calls.component
        n = max(len(names), 1)
        p.set_refs = self._array([0] * 3 * n, np.uint32)
        p.set_real = self._array([0.0] * n)
        p.set_int = self._array([0] * 3 * n, np.int32)
        self._names = names

    def _row(self, master: Master, chain_index: dict[int, int]) -> None:
        rows, p = master.rows, self.program
        if rows.other:
            raise Unsupported("recorded columns read by name")
        sensed = [-1] * max(len(self.chains), 1)
        for column, chain in rows.sensed:
            if sensed[chain_index[id(chain)]] >= 0:
                raise Unsupported("a sensed signal recorded twice")
            sensed[chain_index[id(chain)]] = column
        p.sensed_cell = self._array(sensed, np.int64)
        p.row, p.width = rows.row.ctypes.data, len(rows.row)
        gather = rows.gather
        self._keep.append(gather)
        p.gathers, p.n_gathers = gather.address, len(gather.parts)

    @property
    def timing(self) -> bool:
        return bool(self.program.timing)

    @timing.setter
    def timing(self, on: bool) -> None:
        """C adds up where the time of the steps goes (``seconds``; the clock readings cost a little per step)."""
        self.program.timing = int(on)

    @property
    def seconds(self) -> dict[str, float]:
        """With ``timing`` on: the seconds of the steps so far, by ``TIMES``."""
        return dict(zip(TIMES, self.program.seconds))

    # ---- running -----------------------------------------------------------------------------------------
    def start(self) -> None:
        """Before the first step: the row's input cells as the first Python row has them."""
        master = self.master
        rows, plant = master.rows, master.plant
        rows.prime_inputs(plant.input_version, plant.current_inputs)

    def run(self, k: int, phase: int) -> tuple[int, int, int, int, int]:
        """Goes on from step k at ``phase``; returns (code, k, phase, list, failed) with Python's view of the run
        brought up to date (sensed values, the plant's inputs and time, the recorder's rows)."""
        recorder = self.master.recorder
        block, rows, capacity = recorder.native_block()
        deadline = recorder.flush_deadline()
        code, k, phase, rows, which, failed = self.module.run(addressof(self.program), k, phase, block, rows,
                                                              capacity, deadline)
        recorder.native_rows(rows)
        self._sync(k, phase)
        return code, k, phase, which, failed

    def _sync(self, k: int, phase: int) -> None:
        master = self.master
        for chain, entry in zip(self.chains, self._chains):
            chain.value = entry.value
        plant = master.plant
        p = self.program
        if p.changes != self._changes:
            self._changes = p.changes
            for i, name in enumerate(self._names):
                plant._held[i] = plant.current_inputs[name] = self._input_table[i].held
            plant.input_version += 1
            master.rows.input_version = plant.input_version
        plant.time = p.t0 + k * p.h
        if k > 0 or phase == 2:  # every controller steps at t_0
            for controller in master._controller_list:
                controller.stepped = True

    def failure(self, k: int, which: int, failed: int) -> FMICallException:
        """The exception a failed call of the Python loop raises, with the master's ``where`` set as there."""
        master = self.master
        t = self.program.t0 + k * self.program.h
        if which >= 0:
            controller = master._controller_list[which]
            master._where = (controller.where_prefix, t, " s")
            name = controller.step_calls.calls[failed >> 3].name  # type: ignore[union-attr]
        elif which in (LIST_READ, LIST_REREAD):
            master._where = ("plant at t = " if which == LIST_READ else "plant inputs at t = ", t, " s")
            name = master.plant_reader.read_calls[failed >> 3].name
        elif which == LIST_SET:
            master._where = ("plant inputs at t = ", t, " s")
            name = f"fmi2Set{SET_TYPES[failed >> 3]}"
        else:
            master._where = ("plant integration from t = ", t, " s")
            name = "fmi2DoStep"
        return FMICallException(function=name, status=failed & 7)


_timed: list[CsLoop] | None = None  # while ``timed`` is active: the loops built


def build(master: Master) -> CsLoop | None:
    """The C loop for this run, or None (the Python loop runs)."""
    try:
        loop = CsLoop(master, _module)
    except Unsupported as exc:
        master.loop_note = f"the Co-Simulation loop ran in Python, not in C (slower): {exc}"
        return None
    if _timed is not None:
        loop.timing = True
        _timed.append(loop)
    return loop


@contextmanager
def timed() -> Iterator[list[CsLoop]]:
    """While active, every loop built adds up its own timing (``CsLoop.seconds``); yields the list of them, as
    they are built (the benchmarks' cost breakdown)."""
    global _timed
    outer, _timed = _timed, []
    try:
        yield _timed
    finally:
        _timed = outer


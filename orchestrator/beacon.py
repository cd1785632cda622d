"""The beacon: which FMU and which FMI call the master is in, at which simulated time, in memory shared with the
process that supervises the run (``orchestrator.supervise``).

The struct is ``Beacon`` of ``beacon.h`` (declared there once; its ctypes side from the helpers' description).
The C helpers mark every call they make (``fmicalls``, ``csloop``, ``cvode_callbacks``: set up by ``install``);
FMPy's calls are marked by ``watch`` (every FMI function of an instance goes through its ``_call``), the direct
calls from Python by ``enter``/``leave``. Beside the struct the page holds the instances (the component
address and the instance name of each, so that the supervisor can name the FMU), the run's results folder and
a user mistake's message; ``rows_memory``, shared too, holds the run's rows (``recorder.SharedRows``). Nothing is
written when no beacon is installed (a run without a supervisor). This module imports nothing heavy: the
supervising parent of the command line uses it before numpy is loaded.
"""

from __future__ import annotations

import ctypes
import mmap
from ctypes import Structure, c_char, c_long, c_uint64
from pathlib import Path
from typing import Any

from orchestrator import cbuild, cstructs


# the FMI 2.0 functions by code; the first ones are the C helpers' (beacon.h's enum)
FUNCTIONS = ("", "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives", "fmi2GetEventIndicators",
             "fmi2GetContinuousStates", "fmi2CompletedIntegratorStep", "fmi2GetNominalsOfContinuousStates",
             "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
             "fmi2DoStep", "fmi2Instantiate", "fmi2FreeInstance", "fmi2SetupExperiment",
             "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
             "fmi2GetString", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
             "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
             "fmi2GetDirectionalDerivative", "fmi2EnterEventMode", "fmi2NewDiscreteStates",
             "fmi2EnterContinuousTimeMode", "fmi2SetDebugLogging",
             "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus",
             "fmi2GetStringStatus", "fmi2CancelStep", "fmi2SetRealInputDerivatives",
             "fmi2GetRealOutputDerivatives", "fmi2GetTypesPlatform", "fmi2GetVersion")
CODES = {name: code for code, name in enumerate(FUNCTIONS)}
NAME_BYTES = 56
MAX_INSTANCES = 32
TEXT_BYTES = 4096
ROWS_BYTES = (256 << 20, 32 << 20)  # the rows' shared memory: reserved, used as written; smaller if refused


class Instance(Structure):
    _fields_ = [("component", c_uint64), ("name", c_char * NAME_BYTES)]


def _beacon_struct() -> Any:
    return cstructs.structures(cbuild.load("fmicalls").describe())["Beacon"]


class Beacon:
    """The shared pages of one supervised run, made before its process is forked: the struct, the instance
    table, the results folder, a message; and the memory for the rows."""

    def __init__(self) -> None:
        struct = _beacon_struct()
        self.memory = mmap.mmap(-1, 4 * mmap.PAGESIZE + 2 * TEXT_BYTES)  # anonymous, shared after the fork
        self.state = struct.from_buffer(self.memory)
        offset = ctypes.sizeof(struct)
        self.instances = (Instance * MAX_INSTANCES).from_buffer(self.memory, offset)
        offset += ctypes.sizeof(self.instances)
        self.count = c_long.from_buffer(self.memory, offset)
        offset += ctypes.sizeof(c_long)
        self.folder = (c_char * TEXT_BYTES).from_buffer(self.memory, offset)
        self.message = (c_char * TEXT_BYTES).from_buffer(self.memory, offset + TEXT_BYTES)
        self.address = ctypes.addressof(self.state)
        self.rows_memory = _reserve()

    def results_folder(self) -> Path | None:
        text = self.folder.value.decode(errors="replace")
        return Path(text) if text else None

    def set_text(self, field: Any, text: str) -> None:
        field.value = text.encode(errors="replace")[:TEXT_BYTES - 1]

    def instance_name(self, component: int) -> str | None:
        """The name of the instance with this component (0: the one being instantiated)."""
        for entry in self.instances[:min(self.count.value, MAX_INSTANCES)]:
            if entry.component == component:
                return entry.name.decode(errors="replace")
        return None

    def where(self) -> tuple[str | None, str | None, float, bool]:
        """(instance name, FMI function, simulated time, inside the call)."""
        s = self.state
        function = FUNCTIONS[s.function] if 0 < s.function < len(FUNCTIONS) else None
        return self.instance_name(s.component or 0), function, s.time, bool(s.in_call)


def _reserve() -> mmap.mmap:
    for size in ROWS_BYTES:
        try:
            return mmap.mmap(-1, size)
        except OSError:
            continue
    return mmap.mmap(-1, mmap.PAGESIZE)


_installed: Beacon | None = None


def install(beacon: Beacon) -> None:
    """In the run's process: every helper writes to ``beacon`` from now on."""
    global _installed
    from orchestrator import batch, csloop, native

    _installed = beacon
    batch.module().set_beacon(beacon.address)
    csloop._module.set_beacon(beacon.address)
    native.library().orchestrator_set_beacon(ctypes.c_void_p(beacon.address))
    batch.module().exit_at_once()  # an FMU's exit() is that exit, not what other libraries' handlers make of it


def installed() -> Beacon | None:
    return _installed


def results_folder(folder: Path) -> None:
    """The run's results folder, for the supervisor (it finishes the run there should the process die)."""
    if _installed is not None:
        _installed.set_text(_installed.folder, str(folder.resolve()))


def user_mistake(message: str) -> None:
    """A user mistake that ended the supervised work, for the supervisor to raise."""
    if _installed is not None:
        _installed.set_text(_installed.message, message)


def register(name: str) -> int:
    """An instance about to be instantiated: its slot (its component set by ``registered``)."""
    b = _installed
    if b is None:
        return -1
    slot = b.count.value
    if slot < MAX_INSTANCES:
        b.instances[slot].component = 0
        b.instances[slot].name = name.encode()[:NAME_BYTES - 1]
        b.count.value = slot + 1
    return slot


def registered(slot: int, component: int) -> None:
    b = _installed
    if b is not None and 0 <= slot < MAX_INSTANCES:
        b.instances[slot].component = component


def at(time: float) -> None:
    """The simulated time of the communication point the master is at."""
    b = _installed
    if b is not None:
        b.state.time = time


def enter(component: int, function: str) -> None:
    b = _installed
    if b is not None:
        s = b.state
        s.component, s.function, s.in_call = component, CODES.get(function, 0), 1
        s.seq += 1


def leave() -> None:
    b = _installed
    if b is not None:
        b.state.in_call = 0


def watch(instance: Any) -> None:
    """Marks every FMI call FMPy makes for ``instance`` (FMPy 0.3 calls each through ``instance._call``)."""
    if _installed is None or not hasattr(instance, "_call"):
        return
    call = instance._call

    def marked(name: str, *args: Any) -> Any:
        enter(instance.component or 0, name)
        try:
            return call(name, *args)
        finally:
            leave()

    instance._call = marked

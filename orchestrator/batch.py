"""Several FMI calls, or several row cells, in one call into C.

A ctypes call costs interpreter work whatever it does, and a communication step makes a dozen FMI calls.
``CallList`` makes a fixed list of them (``fmi2Get/Set<Type>`` on buffers set up once, ``fmi2DoStep``) in order
through one call of the extension module ``fmicalls`` (``fmicalls.c``, built at install time), and ``Gather``
copies values from buffers into cells of a row. Their tables are arrays of the C structs ``Call`` and
``Gather`` (declared in ``fmicalls.h``; the ctypes side built from the module's description, ``cstructs``). A
status above fmi2Warning raises FMPy's ``FMICallException`` naming the failing call's function, as a single
call would.
"""

from __future__ import annotations

import ctypes
from ctypes import addressof, c_long, c_void_p
from dataclasses import dataclass
from functools import partial
from types import ModuleType
from typing import Any

import numpy as np
from fmpy.fmi1 import FMICallException

from orchestrator import cbuild, cstructs
from orchestrator.beacon import CODES

INDEX = np.dtype(c_long)  # the C code's index type

_module: ModuleType | None = None
_structs: dict[str, Any] = {}


def module() -> ModuleType:
    """The extension module ``fmicalls``."""
    global _module
    if _module is None:
        _module = cbuild.load("fmicalls")
        _structs.update(cstructs.structures(_module.describe()))
    return _module


def struct(name: str) -> Any:
    """The ctypes Structure of fmicalls.h's struct ``name`` (Call, Gather)."""
    module()
    return _structs[name]


def address(function: Any) -> int:
    value = ctypes.cast(function, c_void_p).value
    assert value is not None
    return value


@dataclass
class Call:
    """One FMI call: ``function(component, refs, n, values)`` (a vector get/set) or, ``step``,
    ``function(component, t, h, fmi2True)`` with t and h from the float64 array at ``refs``."""

    name: str  # fmi2GetReal, ..., for the error
    function: Any  # the ctypes function (a CFUNCTYPE prototype of plain pointers)
    component: int
    refs: int
    n: int
    values: int
    step: bool = False


class CallList:
    """FMI calls made in order; ``run`` raises FMICallException for the first that fails (the rest are not
    made). A vector call of zero values is left out."""

    def __init__(self, calls: list[Call]) -> None:
        self.calls = calls
        self._native = module()
        self._table = (struct("Call") * max(len(calls), 1))()
        for entry, c in zip(self._table, calls):
            entry.kind, entry.code, entry.function = (1 if c.step else 0), CODES[c.name], address(c.function)
            entry.component = c.component
            entry.refs, entry.n, entry.values = c.refs, c.n, c.values
        self.address = addressof(self._table) if calls else 0  # of the table, for C code that runs it too
        self._args = (self.address, len(calls))

    def set_count(self, index: int, n: int) -> None:
        """How many values call ``index`` passes from now on."""
        self.calls[index].n = n
        self._table[index].n = n

    def run(self) -> None:
        failed = self._native.calls(*self._args)
        if failed >= 0:
            raise FMICallException(function=self.calls[failed >> 3].name, status=failed & 7)


class Gather:
    """``row[row_index] = source[source_index]`` for a fixed row and a fixed list of (source, source_index,
    row_index): the row and the sources are float64 or int32 buffers that stay where they are (int32 values
    become exact doubles)."""

    def __init__(self, row: np.ndarray, parts: list[tuple[np.ndarray, list[int], list[int]]]) -> None:
        assert row.dtype == np.float64 and row.flags.c_contiguous
        self.row = row
        self.parts = [(source, np.asarray(src, dtype=INDEX), np.asarray(dst, dtype=INDEX))
                      for source, src, dst in parts if len(src)]
        for source, _, _ in self.parts:
            assert source.dtype in (np.float64, np.int32) and source.flags.c_contiguous
        self._table = (struct("Gather") * max(len(self.parts), 1))()
        for entry, (source, src, dst) in zip(self._table, self.parts):
            entry.kind, entry.source = (0 if source.dtype == np.float64 else 1), source.ctypes.data
            entry.source_index, entry.row_index, entry.n = src.ctypes.data, dst.ctypes.data, len(src)
        self.address = addressof(self._table) if self.parts else 0
        # the fastest callable that fills the row: the compiled function with its arguments bound
        self.fast = partial(module().gather, self.address, len(self.parts), row.ctypes.data)

    def __call__(self) -> None:
        """Fills the row's cells."""
        self.fast()

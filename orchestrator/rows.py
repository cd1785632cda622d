"""The row plan: where every recorded column comes from, resolved once; the row of a communication point.

Columns, in the order of the plan's ``record``: plant values (from the plant reader's buffers, as read last),
controller outputs (from each controller's output buffers), sensed values (the sensor chains' last samples),
the plant's held inputs (right-hand values: re-read only when the plant's ``input_version`` changed, else
they stay in the row buffer; after the first row only the inputs the master drives, as no other input
changes) and anything else (a plant String, a controller's input or parameter: asked
for by name). The buffer cells are copied by one ``batch.Gather``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from orchestrator.batch import Gather
from orchestrator.fmi import Block
from orchestrator.sensors import SensorChain
from orchestrator.wiring import PLANT

BUFFERS = {"Real": "real", "Integer": "integer", "Boolean": "boolean"}


def number(value: Any) -> float:
    """A recorded cell: the value as a float (a String as NaN)."""
    return math.nan if isinstance(value, str) else float(value)


class RowPlan:
    """``fill(t, ...)`` gives the row of t: time first, then the recorded columns."""

    def __init__(self, record: list[str], plant_reader: Block, controller_readers: dict[str, Block],
                 chains: dict[str, SensorChain], other_value: Callable[[str, str], Any], driven: list[str]) -> None:
        self.row = np.full(len(record) + 1, math.nan)
        self._cells = memoryview(self.row)
        self.other_value = other_value
        self.sensed: list[tuple[int, SensorChain]] = []
        self.other: list[tuple[int, str, str]] = []  # (column, instance or PLANT, port)
        self.inputs: list[tuple[int, str]] = []
        self.input_version = -1
        take: dict[tuple[str, str], tuple[np.ndarray, list[int], list[int]]] = {}

        def add(owner: str, block: Block, name: str, column: int) -> None:
            kind, index = block.where[name]
            _, src, dst = take.setdefault((owner, kind), (getattr(block, BUFFERS[kind]), [], []))
            src.append(index)
            dst.append(column)

        for i, column in enumerate(record, start=1):
            if column.startswith("sensed."):
                self.sensed.append((i, chains[column[7:]]))
                continue
            instance, dot, port = column.partition(".")
            if dot and instance in controller_readers:
                reader = controller_readers[instance]
                if port in reader.where and reader.where[port][0] in BUFFERS:
                    add(instance, reader, port, i)
                else:
                    self.other.append((i, instance, port))
            elif column in plant_reader.where and plant_reader.where[column][0] in BUFFERS:
                add(PLANT, plant_reader, column, i)
            elif column in plant_reader.where:  # a String: not recordable, kept as before
                self.other.append((i, PLANT, column))
            else:
                self.inputs.append((i, column))
        self.gather = Gather(self.row, list(take.values()))
        self._gather = self.gather.fast
        self.driven_inputs = [(i, name) for i, name in self.inputs if name in set(driven)]

    def prime_inputs(self, input_version: int, current_inputs: dict[str, Any]) -> None:
        """The held inputs' cells as ``fill`` sets them (for a loop that fills rows in C and updates the driven
        inputs' cells itself)."""
        if self.input_version != input_version:
            inputs = self.inputs if self.input_version < 0 else self.driven_inputs
            self.input_version = input_version
            for i, name in inputs:
                self._cells[i] = number(current_inputs.get(name, math.nan))

    def fill(self, t: float, input_version: int, current_inputs: dict[str, Any]) -> np.ndarray:
        """The row of t from the buffers as they are now; ``current_inputs`` is read only when
        ``input_version`` differs from the last call's."""
        cells = self._cells
        cells[0] = t
        self._gather()
        for i, chain in self.sensed:
            cells[i] = float(chain.value)
        if self.other:
            for i, instance, port in self.other:
                cells[i] = number(self.other_value(instance, port))
        if self.input_version != input_version:  # the held inputs stay in the buffer otherwise
            self.prime_inputs(input_version, current_inputs)
        return self.row

"""result.csv, written row by row as the run goes (flushed, so a crash leaves everything up to it)."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import IO

import numpy as np


class Recorder:
    """Writes time + the recorded columns; keeps the rows in memory for metrics and the report."""

    def __init__(self, path: Path | None, names: list[str], flush_every: int = 1) -> None:
        self.names = names
        self.rows: list[list[float]] = []
        self.flush_every = flush_every
        self._handle: IO[str] | None = None
        self._writer = None
        if path is not None:
            self._handle = path.open("w", newline="")
            self._writer = csv.writer(self._handle)
            self._writer.writerow(["time", *names])
            self._handle.flush()

    def sample(self, time: float, values: list[float]) -> None:
        row = [time, *values]
        self.rows.append(row)
        if self._writer is not None:
            self._writer.writerow([repr(float(v)) if isinstance(v, float) and math.isfinite(v) else v for v in row])
            if len(self.rows) % self.flush_every == 0:
                self._handle.flush()  # type: ignore[union-attr]

    def close(self) -> None:
        if self._handle is not None:
            self._handle.flush()
            self._handle.close()
            self._handle = None

    def arrays(self) -> dict[str, np.ndarray]:
        """Columns by name (plus 'time') as float arrays."""
        if not self.rows:
            return {name: np.zeros(0) for name in ["time", *self.names]}
        data = np.asarray(self.rows, dtype=float)
        return {name: data[:, i] for i, name in enumerate(["time", *self.names])}


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Reads a result.csv back into columns."""
    with path.open() as handle:
        reader = csv.reader(handle)
        header = next(reader)
        rows = [[float(v) if v not in ("True", "False") else float(v == "True") for v in row] for row in reader]
    data = np.asarray(rows, dtype=float).reshape(len(rows), len(header))
    return {name: data[:, i] for i, name in enumerate(header)}

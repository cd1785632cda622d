"""result.csv, written as the run goes; the rows are also kept in memory for the metrics and the report.

Rows are collected in numpy blocks. A block is handed to a writer thread when it is full (``block_rows``) or
``flush_seconds`` of wall time after the last hand-over, and at the end (``close``, also after a failure). The
thread formats it with pyarrow's CSV writer (shortest round-trip text of every double: each value reads back
bit for bit; ``nan``, ``inf``), appends it and flushes, so a crash loses at most the rows not yet handed over.
The formatting runs in pyarrow's C++ without the GIL, on another core while the run goes on. The header line
is written first by ``csv.writer``, so the file is what ``fmpy.util.read_csv`` reads.

With ``shared`` (a ``SharedRows``: memory shared with the process that supervises the run) the blocks
themselves live there, block after block, the time of rows not yet recorded NaN, so that the rows of a run
whose process died are still there for its supervisor (``SharedRows.rows``): each row is written whole, after
the FMI calls of its communication point. Rows past its capacity go to private blocks.
"""

from __future__ import annotations

import csv
import math
import mmap
import queue
import threading
import time as wallclock
from pathlib import Path
import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv

from orchestrator import batch

__all__ = ["Recorder", "read_csv"]

BLOCK_ROWS = 1024  # rows handed to the writer at once (fewer, larger writes cost less CPU per row)


class Recorder:
    """Writes time + the recorded columns; keeps the rows for metrics and the report (``arrays``)."""

    def __init__(self, path: Path | None, names: list[str], block_rows: int = BLOCK_ROWS,
                 flush_seconds: float = 0.5, shared: SharedRows | None = None) -> None:
        self.names = names
        self.path = path
        self.width = len(names) + 1
        self.block_rows = max(1, block_rows)
        self.flush_seconds = flush_seconds
        self.write_error: str | None = None  # why result.csv could not be written, once it could not
        self._blocks: list[np.ndarray] = []  # handed-over blocks
        self._shared = shared
        self._block = self._new_block()
        self._block_address = self._block.ctypes.data
        self._n = 0  # rows in the current block
        self._last_write = wallclock.perf_counter()
        self._queue: queue.SimpleQueue[pa.RecordBatch | None] | None = None
        self._schema = pa.schema([(name, pa.float64()) for name in ["time", *names]])
        self._thread: threading.Thread | None = None
        if path is None:
            return
        with path.open("w", newline="") as handle:
            csv.writer(handle).writerow(["time", *names])
        handle_out = pa.OSFile(str(path), "ab")  # pyarrow's own file: its writes need no GIL, a Python file's do
        self._queue = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._write_blocks, args=(handle_out,), name="result.csv writer",
                                        daemon=True)
        self._thread.start()

    # ---- the writer thread -----------------------------------------------------------------------------------
    def _write_blocks(self, out: pa.NativeFile) -> None:
        """Writes the record batches handed over; nothing here but pyarrow's writer, which runs without the GIL
        (Python work in this thread would keep the run's thread waiting for the GIL after each of its C calls)."""
        assert self._queue is not None
        options = pa_csv.WriteOptions(include_header=False)
        with out:
            while (rows := self._queue.get()) is not None:
                if self.write_error is None:
                    try:
                        pa_csv.write_csv(rows, out, options)  # written through to the file: unbuffered
                    except (OSError, pa.ArrowException) as exc:
                        self.write_error = f"{self.path}: {getattr(exc, 'strerror', None) or exc}"

    def _record_batch(self, block: np.ndarray) -> pa.RecordBatch:
        n = len(block)
        values = pa.array(np.ascontiguousarray(block.T).ravel())  # column after column
        return pa.RecordBatch.from_arrays([values.slice(i * n, n) for i in range(self.width)], schema=self._schema)

    def _new_block(self) -> np.ndarray:
        block = self._shared.next_block(self.block_rows, self.width) if self._shared is not None else None
        return block if block is not None else np.empty((self.block_rows, self.width), dtype=np.float64)

    # ---- rows ----------------------------------------------------------------------------------------------
    def sample(self, time: float, values: list[float]) -> None:
        """One row: time and the values in column order."""
        row = self._block[self._n]
        row[0] = time
        row[1:] = values
        self._n += 1
        if self._n == self.block_rows or wallclock.perf_counter() - self._last_write > self.flush_seconds:
            self._write_block()

    def sample_row(self, row: np.ndarray) -> None:
        """One row as an array: time first, then the columns."""
        self._block[self._n] = row
        self._n += 1
        if self._n == self.block_rows or wallclock.perf_counter() - self._last_write > self.flush_seconds:
            self._write_block()

    def bind_row(self, row: np.ndarray) -> None:
        """The row that ``sample_bound`` records: a float64 array of ``width`` values that the caller fills
        before each call and keeps alive."""
        assert row.dtype == np.float64 and row.shape == (self.width,) and row.flags.c_contiguous
        self._bound = row
        self._bound_address = row.ctypes.data
        self._block_address = self._block.ctypes.data
        calls = batch.module()
        self._copy = calls.copy if calls is not None else None

    def sample_bound(self) -> None:
        """``sample_row`` of the bound row (copied by the compiled fmicalls.copy when there is one)."""
        if self._copy is None:
            self.sample_row(self._bound)
            return
        size = 8 * self.width
        self._copy(self._block_address + self._n * size, self._bound_address, size)
        self._n += 1
        if self._n == self.block_rows or wallclock.perf_counter() - self._last_write > self.flush_seconds:
            self._write_block()

    def native_block(self) -> tuple[int, int, int]:
        """For a loop in C that appends rows itself: (address of the block, rows in it, its capacity)."""
        return self._block_address, self._n, self.block_rows

    def flush_deadline(self) -> float:
        """The ``perf_counter`` time after which the next row writes the block."""
        return self._last_write + self.flush_seconds

    def native_rows(self, n: int) -> None:
        """The block holds ``n`` rows now (appended by C); written when full or after ``flush_seconds``, as
        ``sample_row`` does."""
        self._n = n
        if self._n == self.block_rows or wallclock.perf_counter() - self._last_write > self.flush_seconds:
            self._write_block()

    @property
    def last_time(self) -> float:
        """The time of the last row (-inf before the first)."""
        if self._n:
            return float(self._block[self._n - 1, 0])
        return float(self._blocks[-1][-1, 0]) if self._blocks else -math.inf

    def _write_block(self) -> None:
        if self._n == 0:
            return
        block = self._block[:self._n]  # kept as it is; the next rows go into a new block
        self._blocks.append(block)
        self._block = self._new_block()
        self._block_address = self._block.ctypes.data
        self._n = 0
        self._last_write = wallclock.perf_counter()
        if self._queue is not None:
            self._queue.put(self._record_batch(block))

    def close(self) -> None:
        """Hands over the last rows and waits until every block is in the file."""
        self._write_block()
        if self._queue is not None and self._thread is not None:
            self._queue.put(None)
            self._thread.join()
        self._queue = None

    @property
    def rows(self) -> int:
        return sum(len(b) for b in self._blocks) + self._n

    def data(self) -> np.ndarray:
        """Every row so far as one (rows, 1 + columns) array."""
        return np.concatenate([*self._blocks, self._block[:self._n]]) if self.rows else \
            np.zeros((0, self.width))

    def arrays(self) -> dict[str, np.ndarray]:
        """Columns by name (plus 'time') as float arrays."""
        data = self.data()
        return {name: data[:, i].copy() for i, name in enumerate(["time", *self.names])}


class SharedRows:
    """A run's rows in memory shared with the process that supervises it (``beacon.Beacon.rows_memory``): the
    count of blocks started, their rows each and the row width (in ``HEADER`` bytes), then the blocks."""

    HEADER = 64

    def __init__(self, memory: mmap.mmap, width: int) -> None:
        self.memory = memory
        self.width = width
        self.meta = np.frombuffer(memory, dtype=np.int64, count=3)  # blocks started, rows per block, width
        self.meta[:] = (0, 0, width)

    def next_block(self, rows: int, width: int) -> np.ndarray | None:
        """The next block of ``rows`` rows (time NaN: none recorded yet), or None when it would not fit."""
        k = int(self.meta[0])
        size = 8 * rows * width
        offset = self.HEADER + k * size
        if width != self.width or (k and rows != self.meta[1]) or offset + size > len(self.memory):
            return None
        block = np.frombuffer(self.memory, dtype=np.float64, count=rows * width, offset=offset).reshape(rows, width)
        block[:, 0] = math.nan
        self.meta[1] = rows
        self.meta[0] = k + 1
        return block

    @staticmethod
    def read(memory: mmap.mmap, width: int) -> np.ndarray:
        """Every row recorded in ``memory`` by a run with rows of ``width`` values (none if it wrote others)."""
        started, per_block, written_width = (int(v) for v in np.frombuffer(memory, dtype=np.int64, count=3))
        if written_width != width or started == 0:
            return np.zeros((0, width))
        values = np.frombuffer(memory, dtype=np.float64, count=started * per_block * width, offset=SharedRows.HEADER)
        rows = values.reshape(-1, width)
        return rows[~np.isnan(rows[:, 0])].copy()


def write_csv(path: Path, names: list[str], rows: np.ndarray) -> None:
    """result.csv of these rows at once (what a Recorder writes as the run goes)."""
    recorder = Recorder(path, names, block_rows=max(len(rows), 1))
    for row in rows:
        recorder.sample_row(row)
    recorder.close()
    if recorder.write_error is not None:
        raise OSError(recorder.write_error)


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Reads a result.csv back into columns."""
    with path.open() as handle:
        reader = csv.reader(handle)
        header = next(reader)
        rows = [[float(v) if v not in ("True", "False") else float(v == "True") for v in row] for row in reader]
    data = np.asarray(rows, dtype=float).reshape(len(rows), len(header))
    return {name: data[:, i] for i, name in enumerate(header)}

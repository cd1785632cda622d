"""result.csv: written as the run goes, every double reads back bit for bit, a write failure is reported."""

from __future__ import annotations

import errno
import time
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv as fmpy_read_csv

from orchestrator import recorder
from orchestrator.runner import run_scenario

ROOT = Path(__file__).resolve().parent.parent
AWKWARD = [0.0, -0.0, 1.0, -1.0, 0.1, 1 / 3, 1e-5, 1e-300, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
           1e16, 1e22, 9999999999999998.0, 0.30000000000000004, 123456789.0, float("inf"), float("-inf"),
           float("nan"), 2.5, -7.0]


def _wait_for_lines(path: Path, n: int) -> list[str]:
    deadline = time.monotonic() + 10.0  # the writer thread appends asynchronously
    while True:
        lines = path.read_text().splitlines()
        if len(lines) >= n or time.monotonic() > deadline:
            return lines
        time.sleep(0.01)


def test_a_full_block_reaches_the_file_before_close(tmp_path: Path) -> None:
    path = tmp_path / "result.csv"
    rec = recorder.Recorder(path, ["a", "b"], block_rows=2, flush_seconds=3600.0)
    rec.sample(0.0, [1.0, 0.1])
    rec.sample(0.005, [2.0, -0.5])
    rec.sample(0.01, [3.0, 2.5])
    lines = _wait_for_lines(path, 3)
    assert lines[0] == "time,a,b" and len(lines) == 3  # the header and the full block; the third row is held
    assert [float(v) for v in lines[2].split(",")] == [0.005, 2.0, -0.5]
    rec.close()
    assert len(path.read_text().splitlines()) == 4
    assert rec.rows == 3 and rec.arrays()["b"].tolist() == [0.1, -0.5, 2.5]


def test_every_double_reads_back_bit_for_bit(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    values = np.concatenate([AWKWARD, rng.integers(0, 2**64, 3000, dtype=np.uint64).view(np.float64),
                             rng.standard_normal(3000) * 10.0 ** rng.integers(-30, 30, 3000)])
    rows = values.reshape(-1, 3)  # time + two columns
    path = tmp_path / "result.csv"
    rec = recorder.Recorder(path, ["a", "b"], block_rows=64)
    for row in rows:
        rec.sample_row(row)
    rec.close()
    assert rec.write_error is None
    for columns in (recorder.read_csv(path), fmpy_read_csv(str(path))):
        back = np.column_stack([columns[name] for name in ("time", "a", "b")])
        nan = np.isnan(rows)
        assert np.array_equal(np.isnan(back), nan)
        assert np.array_equal(back[~nan].view(np.uint64), rows[~nan].view(np.uint64))


def test_a_failed_write_fails_the_run_and_says_so(built_fmus: Path, tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    def full_disk(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(recorder.pa_csv, "write_csv", full_disk)
    summary = run_scenario(ROOT / "scenarios" / "stand.yaml", tmp_path / "out", ["report=false", "stop_time=0.5"],
                           progress=False)
    assert summary["status"] == "failed"
    assert "result.csv is incomplete" in summary["reason"] and "No space left on device" in summary["reason"]
    assert summary["steps"] == 100  # the run itself went on: its rows are in memory, its summary is written

"""A run in a child process under watch: an FMU that crashes, aborts, calls exit() or hangs ends that process,
not the run's results.

The run's process forks; the child runs the master as an unsupervised run would (its rows also in memory shared
with the parent, ``recorder.SharedRows``; every FMI call marked in a shared beacon, ``beacon``). The parent waits for it and watches:

- the child ends normally: its summary is the run's;
- it dies (a signal, or an exit the run did not make), it is inside one FMI call for longer than
  ``call_timeout`` (killed), the run exceeds ``timeout`` (killed), or the parent gets SIGTERM or SIGINT and the
  child has not ended its run itself ``GRACE`` seconds after being passed the signal (killed): the parent
  writes result.csv again from the shared rows (every whole row up to the last communication point reached) and
  a failed summary.json whose reason names the FMU, the FMI call and the simulated time, with the metrics and
  report.png of those rows.

A SIGKILL of the parent kills the child with it (Linux' parent-death signal); what is in the folder then is
result.csv up to its last written block (``flush_seconds`` of wall time at most), scenario.yaml and no
summary.json.
"""

from __future__ import annotations

import ctypes
import gc
import os
import select
import signal
import sys
import threading
import time as wallclock
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from orchestrator import batch, beacon, recorder, runner
from orchestrator.master import RunResult
from orchestrator.results_folder import claim
from orchestrator.wiring import Plan

CALL_TIMEOUT = 10.0  # s: an FMI call that has not returned by then hangs (the default of --call-timeout)
GRACE = 5.0  # s: how long a child passed SIGTERM or SIGINT may take to end its run itself
POLL = 0.1  # s: how often the parent looks at the beacon
_PR_SET_PDEATHSIG = 1


@dataclass
class Limits:
    call_timeout: float | None = CALL_TIMEOUT  # None or 0: no limit
    timeout: float | None = None  # the whole run's wall time; None: no limit


def run_supervised(run: Plan, out_dir: Path, progress: bool | None, limits: Limits) -> dict[str, Any]:
    """Runs a checked plan in a watched child process, into ``out_dir``; returns the summary."""
    folder = claim(out_dir)
    try:
        page = beacon.Beacon()
        # room for a row per communication point and a quarter more (event rows); more go to private memory
        rows = recorder.SharedRows(run.n_steps + 1 + run.n_steps // 4 + 1024, len(run.record) + 1)
        started = wallclock.perf_counter()
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        gc.freeze()  # the collector leaves the objects of now alone in the child: fewer pages copied on write
        done_read, done_write = os.pipe()  # the child's end: a byte when its run ended, EOF when it is gone
        pid = os.fork()
        gc.unfreeze()
        if pid == 0:
            os.close(done_read)
            _child(run, out_dir, progress, page, rows, done_write)
        os.close(done_write)
        try:
            why = _watch(pid, done_read, page, limits, started)
        finally:
            os.close(done_read)
        if why is None:
            return runner.read_summary(out_dir / "summary.json")
        return _recover(run, out_dir, rows, why, started)
    finally:
        folder.release()


def _child(run: Plan, out_dir: Path, progress: bool | None, page: beacon.Beacon, rows: recorder.SharedRows,
           done: int) -> None:
    """The run, in the child; never returns."""
    code = 70
    try:
        try:
            ctypes.CDLL(None).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (AttributeError, OSError):
            pass
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, runner.terminate)
        beacon.install(page)
        batch.module().exit_at_once()  # an FMU's exit() is that exit, not what other libraries' handlers make of it
        runner.run_claimed(run, out_dir, progress, rows)
        page.state.finished = 1
        code = 0
        os.write(done, b"1")
    except BaseException:
        traceback.print_exc()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:
                pass
        os._exit(code)


class _Signals:
    """SIGTERM and SIGINT to the parent while it watches: noted, passed on to the child by ``_watch``."""

    def __init__(self) -> None:
        self.received: int | None = None
        self.previous = {s: signal.signal(s, self._note) for s in (signal.SIGTERM, signal.SIGINT)}

    def _note(self, signum: int, frame: Any) -> None:
        self.received = signum

    def restore(self) -> None:
        for s, handler in self.previous.items():
            signal.signal(s, handler)


def _watch(pid: int, done: int, page: beacon.Beacon, limits: Limits, started: float) -> str | None:
    """Waits for the child; None when it ended its run itself, else why the parent has to finish it."""
    signals = _Signals()
    seen_seq, seen_at = -1, wallclock.monotonic()
    killed: str | None = None
    passed_at: float | None = None
    try:
        while True:
            if select.select([done], [], [], POLL)[0]:
                if page.state.finished and killed is None:  # its process ends on its own: reaped meanwhile
                    threading.Thread(target=os.waitpid, args=(pid, 0), daemon=True).start()
                    return None
                if not os.read(done, 1):  # the child is gone
                    status = os.waitpid(pid, 0)[1]
                    break
            now = wallclock.monotonic()
            if killed is not None:
                continue
            state = page.state
            if signals.received is not None and passed_at is None:
                passed_at = now
                os.kill(pid, signal.SIGTERM if signals.received == signal.SIGTERM else signal.SIGINT)
            if passed_at is not None and now - passed_at > GRACE:
                killed = (f"terminated ({signal.Signals(signals.received).name}), and the run did not end within "  # type: ignore[arg-type]
                          f"{GRACE:g} s (killed)")
            elif limits.timeout and wallclock.perf_counter() - started > limits.timeout:
                killed = f"the run did not finish within {limits.timeout:g} s (killed)"
            elif state.seq != seen_seq or not state.in_call:
                seen_seq, seen_at = state.seq, now
            elif limits.call_timeout and now - seen_at > limits.call_timeout:
                killed = f"did not return within {limits.call_timeout:g} s (killed)"
            if killed is not None:
                os.kill(pid, signal.SIGKILL)
    finally:
        signals.restore()
    return _reason(page, status, killed)


def _reason(page: beacon.Beacon, status: int, killed: str | None) -> str:
    fmu, function, t, in_call = page.where()
    at = f"at t = {t:.3f} s"
    call = f"{fmu or 'an FMU'}: {function}" if in_call and function else None
    if killed is not None:
        if killed.startswith("did not return"):
            return f"{call} {killed} {at}"
        return f"{killed} {at}" + (f", in {call}" if call else "")
    if os.WIFSIGNALED(status):
        try:
            what = f"crashed ({signal.Signals(os.WTERMSIG(status)).name})"
        except ValueError:
            what = f"crashed (signal {os.WTERMSIG(status)})"
    else:
        what = f"ended the process (exit status {os.WEXITSTATUS(status)})"
    if call:
        return f"{call} {what} {at}"
    return f"the run's process {what} {at}, outside an FMI call"


def _recover(run: Plan, out_dir: Path, shared: recorder.SharedRows, why: str, started: float) -> dict[str, Any]:
    """result.csv of every whole row the child recorded, and the failed summary and report of those rows."""
    rows = shared.rows()
    recorder.write_csv(out_dir / "result.csv", run.record, rows)
    names = ["time", *run.record]
    data = {name: rows[:, i].copy() for i, name in enumerate(names)}
    t0 = run.scenario.start_time
    end = float(rows[-1, 0]) if len(rows) else t0
    result = RunResult("failed", why, end, None, wallclock.perf_counter() - started, [],
                       int(round((end - t0) / run.base_step)))
    return runner.finish(run, out_dir, result, data, {}, started)

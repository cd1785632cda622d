"""A run in a child process under watch: an FMU that crashes, aborts, calls exit() or hangs ends that process,
not the run's results.

``supervise(work)`` forks; the child does ``work`` (a run, as an unsupervised one would do it, with every FMI
call marked in the shared ``beacon`` and its rows also in the shared memory beside it, ``recorder.SharedRows``),
the parent waits and watches:

- the child ends by itself: its exit code is the answer;
- it dies (a signal, or an exit the run did not make), it is inside one FMI call for longer than
  ``call_timeout`` (killed), the run exceeds ``timeout`` (killed), or the parent gets SIGTERM or SIGINT and the
  child has not ended its run itself ``GRACE`` seconds after being passed the signal (killed): ``recover`` then
  writes result.csv again from the shared rows (every whole row up to the last communication point reached),
  and a failed summary.json whose reason names the FMU, the FMI call and the simulated time, with the metrics
  and report.png of those rows, from the run's own scenario.yaml.

The command line forks before it imports anything heavy (``cli``): the child then owns every page it writes,
and the watching parent stays small. A SIGKILL of the parent kills the child with it (Linux' parent-death
signal); what is in the results folder then is scenario.yaml, result.csv up to its last written block
(``flush_seconds`` of wall time at most) and no summary.json.
"""

from __future__ import annotations

import ctypes
import os
import select
import signal
import sys
import threading
import time as wallclock
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from orchestrator import beacon
from orchestrator.errors import UserError

CALL_TIMEOUT = 10.0  # s: an FMI call that has not returned by then hangs (the default of --call-timeout)
GRACE = 5.0  # s: how long a child passed SIGTERM or SIGINT may take to end its run itself
POLL = 0.1  # s: how often the parent looks at the beacon
_PR_SET_PDEATHSIG = 1


@dataclass
class Limits:
    call_timeout: float | None = CALL_TIMEOUT  # None or 0: no limit
    timeout: float | None = None  # the whole run's wall time; None: no limit


@dataclass
class Ended:
    """How a supervised child ended: by itself (``code``), or not (``why``, for ``recover``)."""

    code: int | None
    why: str | None
    page: beacon.Beacon
    started: float


def supervise(work: Callable[[], int], limits: Limits) -> Ended:
    """Runs ``work()`` (which returns an exit code) in a watched child process."""
    page = beacon.Beacon()
    started = wallclock.perf_counter()
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    done_read, done_write = os.pipe()  # the child's end: a byte when its work ended, EOF when it is gone
    pid = os.fork()
    if pid == 0:
        os.close(done_read)
        _child(work, page, done_write)
    os.close(done_write)
    try:
        code, why = _watch(pid, done_read, page, limits, started)
    finally:
        os.close(done_read)
    return Ended(code, why, page, started)


def _child(work: Callable[[], int], page: beacon.Beacon, done: int) -> None:
    """``work`` in the child; never returns."""
    code = 70
    try:
        try:
            ctypes.CDLL(None).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (AttributeError, OSError):
            pass
        signal.signal(signal.SIGINT, signal.default_int_handler)
        beacon.install(page)
        code = work()
        page.state.finished = 1
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        os.write(done, bytes([code & 0xFF]))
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


def _watch(pid: int, done: int, page: beacon.Beacon, limits: Limits, started: float) -> tuple[int | None, str | None]:
    """Waits for the child: (its exit code, None) when it ended by itself, else (None, why)."""
    signals = _Signals()
    seen_seq, seen_at = -1, wallclock.monotonic()
    killed: str | None = None
    passed_at: float | None = None
    try:
        while True:
            if select.select([done], [], [], POLL)[0]:
                answer = os.read(done, 1)
                if answer and killed is None:  # its process ends on its own: reaped meanwhile
                    threading.Thread(target=os.waitpid, args=(pid, 0), daemon=True).start()
                    return answer[0], None
                status = os.waitpid(pid, 0)[1]  # the child is gone
                break
            now = wallclock.monotonic()
            if killed is not None:
                continue
            state = page.state
            if signals.received is not None and passed_at is None:
                passed_at = now
                if signals.received == signal.SIGTERM:  # Ctrl-C reached the child already, from the terminal
                    os.kill(pid, signal.SIGTERM)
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
    return None, _reason(page, status, killed)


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


def recover(ended: Ended) -> dict[str, Any] | None:
    """After a child that did not end by itself: result.csv of every whole row it recorded, and the failed
    summary.json and report.png of those rows, in its results folder (from the folder's scenario.yaml); the
    summary, or None when the run had not reached its folder."""
    from orchestrator import recorder, runner
    from orchestrator.master import RunResult
    from orchestrator.results_folder import claim
    from orchestrator.scenario import load

    assert ended.why is not None
    out_dir = ended.page.results_folder()
    if out_dir is None or not (out_dir / "scenario.yaml").is_file():
        return None
    folder = claim(out_dir, files=())  # the child's lock went with it
    try:
        run = runner.prepare(load(out_dir / "scenario.yaml"))
        try:
            rows = recorder.SharedRows.read(ended.page.rows_memory, len(run.record) + 1)
            recorder.write_csv(out_dir / "result.csv", run.record, rows)
            data = {name: rows[:, i].copy() for i, name in enumerate(["time", *run.record])}
            t0 = run.scenario.start_time
            end = float(rows[-1, 0]) if len(rows) else t0
            result = RunResult("failed", ended.why, end, None, wallclock.perf_counter() - ended.started, [],
                               int(round((end - t0) / run.base_step)))
            return runner.finish(run, out_dir, result, data, {}, ended.started)
        finally:
            runner.cleanup(run)
    finally:
        folder.release()


def guarded(work: Callable[[], int]) -> Callable[[], int]:
    """``work`` whose user mistake (``UserError``) becomes exit code 2, its message kept for the parent."""

    def run() -> int:
        try:
            return work()
        except UserError as exc:
            beacon.user_mistake(str(exc))
            return 2

    return run


def run_watched(run: Callable[[], Any], out_dir: Path, limits: Limits) -> dict[str, Any]:
    """``run()`` (a run into ``out_dir``, writing its summary.json there) in a watched child; its summary. A
    user mistake in the child raises here."""
    from orchestrator.runner import failure_summary, read_summary

    ended = supervise(guarded(lambda: (run(), 0)[1]), limits)
    if ended.why is None:
        if ended.code == 2:
            raise UserError(ended.page.message.value.decode(errors="replace"))
        if ended.code == 0:
            return read_summary(out_dir / "summary.json")
        return failure_summary(f"the run's process failed (exit status {ended.code})")
    return recover(ended) or failure_summary(ended.why)

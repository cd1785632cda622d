"""Supervised worker processes: the sweep's variants and the orbit analysis's map evaluations run on them.

A worker is a spawned interpreter (nothing inherited: no FMU state of the parent) that runs the tasks it is
given, one at a time: ``(index, "module:function", args)``, answering ``(index, function(*args))`` on the
shared results queue. Its owner watches it: a worker whose process died (an FMU that segfaults, aborts or
calls exit()) or that runs a task past a time limit is killed and replaced, and only its task is lost
(``death`` says how it ended).
"""

from __future__ import annotations

import importlib
import signal
import time as wallclock
from dataclasses import dataclass
from typing import Any


def _main(tasks: Any, results: Any, initializer: str | None) -> None:
    if initializer:
        _function(initializer)()
    while True:
        task = tasks.get()
        if task is None:
            return
        index, target, args = task
        results.put((index, _function(target)(*args)))


def _function(target: str) -> Any:
    module, _, name = target.partition(":")
    return getattr(importlib.import_module(module), name)


def death(exitcode: int | None) -> str:
    """How a worker's process ended, for messages."""
    if exitcode is not None and exitcode < 0:
        try:
            return f"crashed ({signal.Signals(-exitcode).name})"
        except ValueError:
            return f"crashed (signal {-exitcode})"
    return f"ended its process (exit status {exitcode})"


@dataclass
class Worker:
    """One worker process, its task queue and what it works on (``job``: the owner's, None when idle)."""

    context: Any  # multiprocessing.get_context("spawn")
    results: Any  # the owner's results queue, shared by its workers
    initializer: str | None = None  # "module:function" run once in the worker before its first task
    tasks: Any = None
    process: Any = None
    job: Any = None
    started: float = 0.0

    def start(self) -> None:
        self.tasks = self.context.Queue()
        self.process = self.context.Process(target=_main, args=(self.tasks, self.results, self.initializer),
                                            daemon=True)
        self.process.start()

    def give(self, job: Any, index: int, target: str, args: tuple) -> None:
        self.job, self.started = job, wallclock.monotonic()
        self.tasks.put((index, target, args))

    def alive(self) -> bool:
        return self.process is not None and self.process.is_alive()

    def stop(self, kill: bool = False) -> None:
        if self.process is None:
            return
        if kill:
            self.process.kill()
        else:
            self.tasks.put(None)
        self.process.join(5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(5)

"""Parameter sweeps: one scenario run once per combination of values, on several worker processes.

``python -m orchestrator sweep SCENARIO --vary KEY=[V1, V2, ...] [--vary ...] [--set ...] [--workers N]``

Every ``--vary`` names a key as ``--set`` does and a YAML list of values; the variants are all combinations, in
the order given (the last key varies fastest). Each variant is the run ``python -m orchestrator run`` would make
with the same ``--set`` arguments (so the same seed gives the same result.csv), written to ``OUT/NNN/``; the
report picture is off unless ``--report``. Every variant is checked (scenario keys, ports, parameters) before
the first one runs, so a bad value stops the sweep with nothing run. ``OUT/sweep.csv`` has one row per
finished variant, in variant order: the varied values, status, fall time, wall time and the gait metrics per
intended speed (``metric@speed``); it is rewritten as each variant finishes, so an interrupted sweep keeps what
it finished.

The variants run in worker processes of our own, one variant at a time each. A worker that dies (an FMU that
segfaults, aborts or calls exit()) or a variant that runs longer than ``timeout`` (a hang; the worker is killed)
fails that variant alone, with the reason in sweep.csv and a failed summary.json in its folder; the worker is
replaced and every other variant runs as it would alone.
"""

from __future__ import annotations

import csv
import itertools
import json
import multiprocessing
import os
import queue
import signal
import time as wallclock
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from orchestrator.errors import ScenarioError, UserError
from orchestrator.workers import Worker, death

TABLE = "sweep.csv"
RUN_COLUMNS = ["status", "end_time", "fall_time", "wall_time", "realtime_factor", "reason", "folder"]


@dataclass(frozen=True)
class Axis:
    """One --vary: a key and its values, each as the text a --set takes."""
    key: str
    values: list[str]


@dataclass(frozen=True)
class Variant:
    index: int
    sets: list[str]       # KEY=VALUE of every axis, in axis order
    values: list[str]     # the values alone, for the table

    @property
    def folder(self) -> str:
        return f"{self.index:03d}"

    @property
    def label(self) -> str:
        return ", ".join(self.sets)


def parse_axis(text: str) -> Axis:
    """``KEY=[V1, V2, ...]`` (a YAML list, at least one value) into an Axis."""
    origin = f"--vary {text}"
    key, sep, raw = text.partition("=")
    key = key.strip()
    expected = "KEY=[V1, V2, ...], e.g. controllers.knee.parameters.body_mass=[60, 75, 90]"
    if not sep or not key:
        raise ScenarioError(origin, "(argument)", "no '=' in the assignment", expected)
    try:
        values = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise ScenarioError(origin, key, f"the values are not YAML ({exc.problem})", expected) from None
    if not isinstance(values, list) or not values:
        raise ScenarioError(origin, key, "the values are not a non-empty list", expected)
    return Axis(key, [_set_text(v) for v in values])


def _set_text(value: Any) -> str:
    """A value as --set text that reads back as the same YAML value."""
    if isinstance(value, str):
        return value
    return yaml.safe_dump(value, default_flow_style=True, width=10**9).strip().removesuffix("...").strip()


def variants(axes: list[Axis]) -> list[Variant]:
    keys = [axis.key for axis in axes]
    if len(set(keys)) != len(keys):
        twice = next(k for k in keys if keys.count(k) > 1)
        raise ScenarioError(f"--vary {twice}=...", twice, "varied twice", "each key in one --vary")
    combos = itertools.product(*(axis.values for axis in axes))
    return [Variant(i, [f"{k}={v}" for k, v in zip(keys, combo)], list(combo)) for i, combo in enumerate(combos)]


def check_variants(scenario: Path, base_sets: list[str], controllers: list[str], todo: list[Variant]) -> str:
    """Loads and wires every variant as a run would (scenario keys, ports, parameters, steps); a problem is a
    UserError naming the variant. Each distinct set of FMU files is opened once. Returns the scenario's name."""
    from orchestrator.fmu import FmuFile
    from orchestrator.runner import close_fmus, open_fmus
    from orchestrator.scenario import load
    from orchestrator.wiring import plan

    opened: dict[tuple[str, ...], tuple[FmuFile, dict[str, FmuFile]]] = {}
    name = ""
    try:
        for variant in todo:
            try:
                loaded = load(scenario, [*base_sets, *variant.sets], controllers)
                files = (str(loaded.plant_fmu), *(f"{n}={c.fmu}" for n, c in sorted(loaded.controllers.items())))
                if files not in opened:
                    opened[files] = open_fmus(loaded)
                plan(loaded, *opened[files])
            except UserError as exc:
                raise UserError(f"sweep variant {variant.folder} ({variant.label}): {exc}") from None
            name = loaded.name
    finally:
        for fmus in opened.values():
            close_fmus(*fmus)
    return name


# Ctrl-C reaches the workers too (one process group). A worker's run in progress ends as an interrupted run (the
# master catches KeyboardInterrupt and keeps its results); variants the worker would start after it are not run.
_stopping = False
_running = False
NOT_RUN = "not run"


def _on_interrupt(signum: int, frame: Any) -> None:
    global _stopping
    _stopping = True
    if _running:
        raise KeyboardInterrupt


def worker_setup() -> None:
    signal.signal(signal.SIGINT, _on_interrupt)


def run_variant(scenario: str, out: str, sets: list[str], controllers: list[str]) -> dict[str, Any]:
    """One variant in a worker process: run_scenario's summary (a UserError becomes a failed summary); after a
    Ctrl-C, {"status": NOT_RUN}. The run is supervised (``supervise``): an FMU that crashes or hangs fails the
    variant with a reason that names it, and the worker goes on."""
    global _running
    from orchestrator.runner import failure_summary, run_scenario
    from orchestrator.supervise import Limits

    if _stopping:
        return {"status": NOT_RUN}
    _running = True
    try:
        return run_scenario(Path(scenario), Path(out), sets, controllers, progress=False, supervised=Limits())
    except UserError as exc:
        return failure_summary(str(exc))
    finally:
        _running = False


def table_row(variant: Variant, summary: dict[str, Any]) -> dict[str, Any]:
    row: dict[str, Any] = {"variant": variant.folder}
    row.update({s.partition("=")[0]: v for s, v in zip(variant.sets, variant.values)})
    for column in RUN_COLUMNS:
        row[column] = variant.folder if column == "folder" else summary.get(column)
    for speed, values in sorted((summary.get("metrics") or {}).items()):
        for metric, value in values.items():
            row[f"{metric}@{speed}"] = value
    return row


def write_table(path: Path, rows: dict[int, dict[str, Any]]) -> None:
    """All finished rows in variant order; the columns are the union (a fallen run has fewer speeds)."""
    ordered = [rows[i] for i in sorted(rows)]
    columns: list[str] = []
    for row in ordered:
        columns += [c for c in row if c not in columns]
    tmp = path.with_suffix(".csv.tmp")
    with tmp.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=columns, restval="")
        writer.writeheader()
        for row in ordered:
            writer.writerow({k: "" if v is None else v for k, v in row.items()})
    os.replace(tmp, path)


@dataclass
class SweepResult:
    folder: Path
    rows: list[dict[str, Any]]  # the finished variants' table rows, in variant order
    total: int                  # variants in the sweep
    interrupted: bool           # stopped by the user (Ctrl-C) before all finished


def _last_time(folder: Path) -> str:
    """", after t = T s (the last row of result.csv)" from the variant's rows so far, or ""."""
    try:
        with (folder / "result.csv").open("rb") as stream:
            stream.seek(0, os.SEEK_END)
            stream.seek(max(0, stream.tell() - 65536))
            lines = [line for line in stream.read().split(b"\n") if line.strip()]
        for line in reversed(lines):
            try:
                return f", after t = {float(line.split(b',')[0]):.3f} s (the last row of result.csv)"
            except ValueError:
                continue
    except OSError:
        pass
    return ""


def run_sweep(scenario: Path, axes: list[Axis], out: Path | None = None, sets: list[str] | None = None,
              controllers: list[str] | None = None, workers: int | None = None, report: bool = False,
              on_done: Callable[[Variant, dict[str, Any], int, int], None] | None = None,
              timeout: float | None = None) -> SweepResult:
    """Checks and runs every variant. ``on_done(variant, summary, finished, total)`` is called as each variant
    finishes. ``timeout``: the wall time after which a variant counts as hung (None: no limit). On Ctrl-C the
    variants not started are dropped, the running ones end as interrupted runs (their workers get the signal
    too) and are tabulated with the others."""
    base = ([] if report else ["report=false"]) + list(sets or [])
    swaps = list(controllers or [])
    todo = variants(axes)
    name = check_variants(scenario, base, swaps, todo)
    target = out if out is not None else Path("results") / f"{name}_sweep"
    target.mkdir(parents=True, exist_ok=True)
    count = max(1, min(workers or os.cpu_count() or 1, len(todo)))
    rows: dict[int, dict[str, Any]] = {}
    interrupted = False

    def finished(variant: Variant, summary: dict[str, Any]) -> None:
        if summary.get("status") == NOT_RUN:
            return
        rows[variant.index] = table_row(variant, summary)
        write_table(target / TABLE, rows)
        if on_done is not None:
            on_done(variant, summary, len(rows), len(todo))

    def lost(worker: Worker, why: str) -> None:
        """The variant of a worker that died or hung: a failed summary in its folder and its table row."""
        assert worker.job is not None
        variant: Variant = worker.job
        folder = target / variant.folder
        summary = {"status": "failed", "reason": f"variant {variant.folder}: the run {why}"
                   f"{_last_time(folder)}", "fall_time": None, "end_time": None, "wall_time": None,
                   "metrics": {}}
        try:
            (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        except OSError:
            pass
        worker.job = None
        finished(variant, summary)

    context = multiprocessing.get_context("spawn")  # a clean interpreter per worker: no inherited FMU state
    results = context.Queue()
    pool = [Worker(context, results, initializer="orchestrator.sweep:worker_setup") for _ in range(count)]
    waiting = list(todo)

    def drain(seconds: float) -> bool:
        """Hands one reported summary to its variant; False when none came within ``seconds``."""
        try:
            index, summary = results.get(timeout=seconds)
        except queue.Empty:
            return False
        for worker in pool:
            if worker.job is not None and worker.job.index == index:
                variant, worker.job = worker.job, None
                finished(variant, summary)
        return True

    try:
        for worker in pool:
            worker.start()
        try:
            while waiting or any(w.job is not None for w in pool):
                for worker in pool:
                    if worker.job is None and waiting:
                        variant = waiting.pop(0)
                        worker.give(variant, variant.index, "orchestrator.sweep:run_variant",
                                    (str(scenario), str(target / variant.folder), [*base, *variant.sets], swaps))
                if drain(0.1):
                    continue
                for worker in pool:
                    if worker.job is None:
                        continue
                    if not worker.alive():
                        while worker.job is not None and drain(0.2):
                            pass  # what it (or another worker) reported before it went
                        if worker.job is not None:
                            lost(worker, death(worker.process.exitcode))
                        worker.stop(kill=True)
                        worker.start()
                    elif timeout is not None and wallclock.monotonic() - worker.started > timeout:
                        worker.stop(kill=True)
                        lost(worker, f"did not finish within {timeout:g} s (killed)")
                        worker.start()
        except KeyboardInterrupt:
            interrupted = True
            waiting.clear()
            deadline = wallclock.monotonic() + 30.0
            while any(w.job is not None for w in pool) and wallclock.monotonic() < deadline:
                drain(0.2)
    except KeyboardInterrupt:  # a second Ctrl-C while the running variants end: keep what finished
        interrupted = True
    finally:
        for worker in pool:
            worker.stop(kill=interrupted)
    write_table(target / TABLE, rows)
    return SweepResult(target, [rows[i] for i in sorted(rows)], len(todo), interrupted)

"""Throughput of N independent runs (one scenario, each in its own folder) on 1 and 2 worker processes."""

from __future__ import annotations

import multiprocessing
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from bench.cases import Case


def _one(case: Case, folder: str, index: int) -> float:
    from bench.timing import run_case

    summary = run_case(case, Path(folder) / f"run{index}")
    return float(summary["wall_time"])


def _warm(_: int) -> int:  # imports FMPy, numpy, the orchestrator in the worker before the clock starts
    import orchestrator.runner  # noqa: F401

    return os.getpid()


def scaling(case: Case, runs: int, workers: tuple[int, ...] = (1, 2)) -> dict[str, Any]:
    out: dict[str, Any] = {"scenario": case.label, "runs": runs, "cpu_count": os.cpu_count()}
    context = multiprocessing.get_context("spawn")
    base: float | None = None
    for n in workers:
        with tempfile.TemporaryDirectory(prefix="bench_scale_") as tmp, \
                ProcessPoolExecutor(max_workers=n, mp_context=context) as pool:
            list(pool.map(_warm, range(n)))
            started = time.perf_counter()
            walls = list(pool.map(_one, [case] * runs, [tmp] * runs, range(runs)))
            elapsed = time.perf_counter() - started
        base = elapsed if base is None else base
        out[f"workers_{n}"] = {"elapsed_s": round(elapsed, 3), "runs_per_s": round(runs / elapsed, 3),
                               "speedup_vs_1": round(base / elapsed, 3),
                               "mean_run_wall_time_s": round(sum(walls) / len(walls), 4)}
    return out

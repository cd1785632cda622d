"""Repetitions and their statistics; one scenario run as the bench times it."""

from __future__ import annotations

import statistics
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bench.cases import Case


def stats(values: list[float], digits: int = 4) -> dict[str, Any]:
    return {"min": round(min(values), digits), "median": round(statistics.median(values), digits),
            "max": round(max(values), digits), "values": [round(v, digits) for v in values]}


def repeat(run: Callable[[], dict[str, Any]], repetitions: int) -> list[dict[str, Any]]:
    return [run() for _ in range(repetitions)]


def run_case(case: Case, out_dir: Path | None = None) -> dict[str, Any]:
    """Runs a case through ``orchestrator.runner.run_scenario``; returns its summary (wall_time is the master's:
    instantiation, initialization, the loop, recording and shutdown)."""
    from orchestrator.runner import run_scenario

    with tempfile.TemporaryDirectory(prefix="bench_") as tmp:
        target = out_dir if out_dir is not None else Path(tmp) / case.name
        return run_scenario(case.scenario, target, list(case.sets), list(case.controllers), progress=False)


def case_entry(case: Case, repetitions: int) -> dict[str, Any]:
    summaries = repeat(lambda: run_case(case), repetitions)
    simulated = [s["end_time"] - s["start_time"] for s in summaries]
    walls = [s["wall_time"] for s in summaries]
    return {
        "scenario": case.label,
        "walking_trial": case.walking,
        **({"note": case.note} if case.note else {}),
        "status": sorted({s["status"] for s in summaries}),
        "simulated_time": simulated[0],
        "steps": summaries[0]["steps"],
        "events": summaries[0]["events"],
        "wall_time": stats(walls),
        "realtime_factor": stats([t / w for t, w in zip(simulated, walls)], 2),
    }

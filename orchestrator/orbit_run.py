"""``python -m orchestrator orbit``: the orbit analysis of a scenario into ``orbit.json`` and ``orbit.png``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable

import numpy as np

from orchestrator import master_state
from orchestrator.errors import ScenarioError
from orchestrator.orbit import OrbitResult, evaluate_here, find_orbit
from orchestrator.orbit_map import SectionMap
from orchestrator.orbit_parallel import MapPool
from orchestrator.results_folder import claim, write_atomic
from orchestrator.runner import cleanup, prepare
from orchestrator.scenario import Scenario, load, resolved_yaml

ORBIT_FILES = ("orbit.json", "orbit.png", "scenario.yaml")
HORIZON = 1.0e4  # s: the analysis walks from the scenario's start as far as it needs, not to stop_time


def _pairs(values: np.ndarray) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in values]


def orbit_summary(scenario: Scenario, result: OrbitResult, warnings: list[str]) -> dict[str, Any]:
    """orbit.json's content."""
    spec = scenario.orbit or {}
    fixed = result.fixed_point
    return {
        "scenario": scenario.name,
        "scenario_file": str(Path(scenario.file).resolve()),
        "verdict": result.verdict,
        "stable": result.verdict == "stable" if result.verdict != "no fixed point found" else None,
        "why": result.why,
        "caution": result.caution,
        "jacobian_consistent": result.jacobian_consistent,
        "fixed_point": {n: float(v) for n, v in zip(result.names, fixed)} if fixed is not None else None,
        "eigenvalues": _pairs(result.eigenvalues),
        "spectral_radius": result.spectral_radius,
        "residual": result.residual if np.isfinite(result.residual) else None,
        "residual_floor": result.residual_floor,
        "spread": result.spread,
        "converged": result.converged,
        "approximate": result.approximate,
        "iterations": result.iterations,
        "newton": result.newton,
        "section": {"output": spec["section"]["output"], "equals": spec["section"]["equals"],
                    "states": result.names, "constraints": spec["constraints"]},
        "period_steps": spec["period"],
        "period_time": result.period_time,
        "step_time": result.period_time / spec["period"] if result.period_time is not None else None,
        "grid_phase": result.grid_phase,
        "scale": {n: float(v) for n, v in zip(result.names, result.scale)},
        "perturbation": spec["perturbation"],
        "perturbation_sweep": result.sweep,
        "removed_singular_values": result.removed_singular_values,
        "all_eigenvalues": _pairs(result.all_eigenvalues),
        "basin": result.basin,
        "failed_state": result.failed_state,
        "map_evaluations": result.evaluations,
        "wall_time": round(result.wall_time, 4),
        "warnings": warnings,
    }


def open_section_map(path: Path | str, sets: list[str] | None = None,
                     controllers: list[str] | None = None) -> tuple[Scenario, SectionMap]:
    """The scenario loaded for the analysis (its orbit: block required, the horizon raised) and its co-simulation
    set up for map evaluations; the analysis and its workers both open it here, so they run the same thing."""
    scenario = load(path, sets, controllers)
    if scenario.orbit is None:
        raise ScenarioError(scenario.file, "orbit", "missing: the scenario names no Poincaré section",
                            "an orbit: block with section, states and period (docs/orbit.md)")
    scenario.stop_time = max(scenario.stop_time, scenario.start_time + HORIZON)
    plan = prepare(scenario)
    try:
        return scenario, SectionMap(plan, scenario.orbit)
    except BaseException:
        cleanup(plan)
        raise


def analyse(path: Path | str, out_dir: Path | str | None = None, sets: list[str] | None = None,
            controllers: list[str] | None = None, basin: int = 0,
            progress: Callable[[str], None] | None = None, workers: int = 1) -> dict[str, Any]:
    """Loads the scenario, runs the analysis (the Jacobians' evaluations on ``workers`` processes when more
    than one and every FMU can serialize its state), writes orbit.json, orbit.png and scenario.yaml; returns
    the summary. User mistakes raise UserError (ScenarioError for the orbit: block)."""
    scenario, smap = open_section_map(path, sets, controllers)
    target = Path(out_dir) if out_dir is not None else Path("results") / f"{scenario.name}_orbit"
    pool: MapPool | None = None
    serial_because = ""
    try:
        folder = claim(target, ORBIT_FILES)
        try:
            write_atomic(target / "scenario.yaml", resolved_yaml(scenario))
            if workers > 1:
                serial_because = master_state.check_serializable(smap.master)
                if not serial_because:
                    pool = MapPool(str(path), list(sets or []), list(controllers or []), workers)
            evaluate = pool.evaluate if pool is not None else evaluate_here
            result = find_orbit(smap, progress, basin_trials=basin, seed=scenario.seed, evaluate=evaluate)
            summary = orbit_summary(scenario, result, smap.plan.warnings)
            summary["workers"] = len(pool.workers) if pool is not None else 1
            if serial_because:
                summary["workers_note"] = f"evaluated in one process: {serial_because}"
            write_atomic(target / "orbit.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
            try:
                from orchestrator.orbit_report import write_orbit_report

                write_orbit_report(target / "orbit.png", scenario.name, result)
            except Exception as exc:  # the report must not hide the analysis
                summary["report_error"] = f"{type(exc).__name__}: {exc}"
                write_atomic(target / "orbit.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
        finally:
            folder.release()
    finally:
        if pool is not None:
            pool.close()
        smap.close()
        cleanup(smap.plan)
    return summary

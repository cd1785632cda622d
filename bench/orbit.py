"""The orbit analysis's benchmark: ``python -m orchestrator orbit`` on one biped model (the fixed point, its
multipliers, the step-size sweep: the whole command's wall time) and on the reduced-order plant's stride map.

Each case is the command as a user runs it, in-process (``orchestrator.orbit_run.analyse``), into a temporary
folder; the wall time is the command's, from loading the scenario to orbit.png.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from bench.cases import FMUS, ROOT, SCENARIOS
from bench.timing import repeat, stats

CASES = {
    "biped_healthy_s2": (SCENARIOS / "biped" / "healthy_s2.yaml", [f"plant.fmu={FMUS / 'biped.fmu'}"]),
    "biped_prosthesis_s3": (SCENARIOS / "biped" / "prosthesis_s3.yaml",
                            [f"plant.fmu={FMUS / 'biped.fmu'}", f"controllers.knee.fmu={FMUS / 'pd_knee.fmu'}"]),
    "stride_damping": (SCENARIOS / "orbit" / "stride_damping_1.1.yaml",
                       [f"plant.fmu={FMUS / 'plant.fmu'}", f"controllers.knee.fmu={FMUS / 'damping_knee.fmu'}"]),
}


def _once(scenario: Path, sets: list[str]) -> dict[str, Any]:
    from orchestrator.orbit_run import analyse

    with tempfile.TemporaryDirectory() as folder:
        started = time.perf_counter()
        summary = analyse(scenario, Path(folder) / "orbit", sets)
        summary["command_wall_time"] = time.perf_counter() - started
    return summary


def orbit(repetitions: int) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, (scenario, sets) in CASES.items():
        if not scenario.exists():
            continue
        label = f"python -m orchestrator orbit {scenario.relative_to(ROOT)}"
        print(f"orbit {name}: {label}", flush=True)
        summaries = repeat(lambda: _once(scenario, sets), max(1, min(repetitions, 3)))
        first = summaries[0]
        out[name] = {"scenario": label, "verdict": sorted({s["verdict"] for s in summaries}),
                     "spectral_radius": first["spectral_radius"], "map_evaluations": first["map_evaluations"],
                     "wall_time": stats([s["command_wall_time"] for s in summaries], 3)}
        print(f"  {first['verdict']}, wall time median {out[name]['wall_time']['median']} s", flush=True)
    return out

"""The save/restore check shared by tests/test_orbit.py and tests/test_orbit_python_controller.py: the biped with
the prosthesis (subject 3) under a given knee controller and a noisy, filtered, delayed knee-angle sensor, saved
at a crossing of the section, taken elsewhere and restored twice."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from conftest import ROOT
from orchestrator import master_state
from orchestrator.orbit_map import SectionMap
from orchestrator.runner import cleanup, prepare
from orchestrator.scenario import load

SCENARIO = ROOT / "scenarios" / "biped" / "prosthesis_s3.yaml"
Crossings = list[tuple[float, np.ndarray]]


def section_map(tmp_path: Path, knee: Path | None = None) -> tuple[SectionMap, object]:
    """prosthesis_s3 with ``knee`` (default: its own pd_knee.fmu) and the sensor chain on the knee angle."""
    data = yaml.safe_load(SCENARIO.read_text())
    data["plant"]["fmu"] = str((SCENARIO.parent / data["plant"]["fmu"]).resolve())
    entry = data["controllers"]["knee"]
    entry["fmu"] = str(knee if knee is not None else (SCENARIO.parent / entry["fmu"]).resolve())
    data["sensors"] = {"prosthesis_knee_angle": [{"type": "noise", "std": 2e-4}, {"type": "lowpass", "cutoff_hz": 60},
                                                 {"type": "delay", "samples": 1}]}
    path = tmp_path / f"p3_{Path(entry['fmu']).stem}.yaml"
    path.write_text(yaml.safe_dump(data))
    scenario = load(path)
    plan = prepare(scenario)
    return SectionMap(plan, scenario.orbit), plan


def crossings(smap: SectionMap, n: int) -> Crossings:
    out = []
    for _ in range(n):
        crossing = smap.walk(1)
        out.append((crossing.time, master_state.get_states(smap.master)))
    return out


def save_walk_restore(tmp_path: Path, knee: Path | None = None) -> list[Crossings]:
    """The crossings after a save, after an excursion elsewhere and a restore, and after a second restore."""
    smap, plan = section_map(tmp_path, knee)
    try:
        smap.walk(3)
        saved = smap.save()
        first = crossings(smap, 4)
        smap.evaluate(saved, saved.crossing.x * 1.01)  # elsewhere, to be undone
        smap.walk(2)
        smap.restore(saved)
        second = crossings(smap, 4)
        smap.restore(saved)
        third = crossings(smap, 4)
        smap.free(saved)
    finally:
        smap.close()
        cleanup(plan)  # type: ignore[arg-type]
    return [first, second, third]

"""Early outcomes of validation runs not covered elsewhere (first seconds of scenarios/validation/steady.yaml)."""

from __future__ import annotations

from pathlib import Path

import yaml

from conftest import ROOT, product_fmu
from orchestrator.recorder import read_csv
from orchestrator.runner import run_scenario
from test_human_walk import heel_strikes


def run_steady(tmp_path: Path, stop_time: float, speed: float, sensors: dict | None = None) -> tuple[dict, dict]:
    product_fmu("plant"), product_fmu("damping_knee")
    data = yaml.safe_load((ROOT / "scenarios" / "validation" / "steady.yaml").read_text())
    data.update(stop_time=stop_time, report=False)
    data["intent"]["speed_cmd"] = [{"at": 0.0, "value": speed}]
    data["sensors"].update(sensors or {})
    data["plant"]["fmu"] = str(ROOT / "fmus" / "plant.fmu")
    data["controllers"]["knee"]["fmu"] = str(ROOT / "fmus" / "damping_knee.fmu")
    path = tmp_path / "steady.yaml"
    path.write_text(yaml.safe_dump(data))
    summary = run_scenario(path, tmp_path / "out", progress=False)
    return summary, read_csv(tmp_path / "out" / "result.csv")


def test_starts_straight_into_1_4_mps_from_standing(tmp_path: Path) -> None:
    summary, data = run_steady(tmp_path, 6.0, 1.4)
    assert summary["status"] == "completed", summary["reason"]
    assert len(heel_strikes(data)) >= 3


def test_heavy_tube_noise_loses_the_gait_early(tmp_path: Path) -> None:
    noise = {"tube_force": [{"type": "noise", "std": 50.0}], "tube_moment": [{"type": "noise", "std": 5.0}]}
    summary, _ = run_steady(tmp_path, 5.0, 1.1, noise)
    assert summary["status"] == "fell" and summary["fall_time"] < 4.0

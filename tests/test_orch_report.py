"""report.png: the panels that the recorded variables allow."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.report import write_report

PNG = b"\x89PNG\r\n\x1a\n"


def _walk(n: int = 2000) -> dict[str, np.ndarray]:
    t = np.arange(n) * 0.005
    phase = 2 * np.pi * t / 1.2
    return {"time": t, "hip_x": 1.1 * t, "hip_y": 0.9 + 0.01 * np.sin(2 * phase),
            "hip_angle": 0.35 * np.sin(phase), "knee_angle": 0.5 * np.maximum(np.sin(phase), 0),
            "trunk_angle": np.full(n, -0.07), "ankle_angle": 0.1 * np.sin(phase),
            "grf_y": 600 * (np.sin(phase) > 0), "slip_force_y": 500 * (np.sin(phase) < 0.3),
            "knee_torque": 50 * np.sin(phase), "speed_cmd": np.full(n, 1.1), "knee.state": np.floor(t) % 5 + 1}


def test_all_panels(tmp_path: Path) -> None:
    panels = write_report(tmp_path / "report.png", _walk(), "walk")
    assert panels == ["stick figure", "speed", "joint angles", "forces", "torques", "controller"]
    assert (tmp_path / "report.png").read_bytes()[:8] == PNG


def test_only_applicable_panels(tmp_path: Path) -> None:
    data = _walk()
    for name in ("hip_x", "hip_angle", "knee_torque", "knee.state"):
        del data[name]
    assert write_report(tmp_path / "r.png", data, "partial") == ["joint angles", "forces"]


def test_fallback_for_other_models(tmp_path: Path) -> None:
    data = {"time": np.linspace(0, 1, 50), "x": np.linspace(1, 0, 50), "ctrl.u": np.zeros(50)}
    assert write_report(tmp_path / "r.png", data, "first order") == ["signals"]
    assert (tmp_path / "r.png").read_bytes()[:8] == PNG

"""A controller made by another exporter (pythonfmu) with its own port names drives a plant through the
scenario's connections, exactly as the closed form says."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import test_fmu
from orchestrator.recorder import read_csv
from orchestrator.runner import run_scenario

DATA = Path(__file__).resolve().parent / "data"
A, B, GAIN, SETPOINT, H, STEPS = 2.0, 3.0, 4.0, 0.5, 0.005, 100


@pytest.fixture(scope="module")
def vendor_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("vendor")
    done = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(DATA / "orch_vendor_controller.py"),
                           "-d", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    return out / "VendorController.fmu"


def test_vendor_controller_through_connections(tmp_path: Path, vendor_fmu: Path) -> None:
    data = {"plant": {"fmu": str(test_fmu("orch_first_order")), "relative_tolerance": 1e-12,
                      "parameters": {"a": A, "b": B}},
            "controllers": {"vendor": {"fmu": str(vendor_fmu), "step": H,
                                       "parameters": {"gain": GAIN, "setpoint": SETPOINT}}},
            "connections": [{"from": "plant.x", "to": "vendor.meas"}, {"from": "vendor.act", "to": "plant.u"}],
            "stop_time": STEPS * H, "report": False}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    summary = run_scenario(path, tmp_path / "out", progress=False)
    assert summary["status"] == "completed", summary["reason"]
    assert summary["fmus"]["vendor"]["generation_tool"].startswith("PythonFMU")
    result = read_csv(tmp_path / "out" / "result.csv")
    phi = math.exp(-A * H)
    x = [1.0]
    for _ in range(STEPS):
        x.append(phi * x[-1] + B / A * (1 - phi) * GAIN * (SETPOINT - x[-1]))
    assert np.max(np.abs(result["x"] - np.array(x))) < 1e-8
    assert np.allclose(result["vendor.act"][:-1], GAIN * (SETPOINT - np.array(x[:-1])), atol=1e-8)


def test_vendor_ports_unknown_without_connections(tmp_path: Path, vendor_fmu: Path) -> None:
    """Auto-connect finds nothing to join by name: the vendor's input stays unconnected (a warning)."""
    data = {"plant": {"fmu": str(test_fmu("orch_first_order"))},
            "controllers": {"vendor": {"fmu": str(vendor_fmu), "step": H}}, "stop_time": 0.01, "report": False}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    summary = run_scenario(path, tmp_path / "out", progress=False)
    assert any("vendor.meas is not connected" in w for w in summary["warnings"])


def test_vendor_controller_drives_the_plant(built_fmus: Path, tmp_path: Path, vendor_fmu: Path) -> None:
    root = Path(__file__).resolve().parent.parent
    data = {"plant": {"fmu": str(root / "fmus" / "plant.fmu"), "parameters": {"knee.device": 1}},
            "controllers": {"vendor": {"fmu": str(vendor_fmu), "step": H,
                                       "parameters": {"gain": -200.0, "setpoint": 0.0}}},
            "auto_connect": False,
            "connections": [{"from": "plant.knee_angle", "to": "vendor.meas"},
                            {"from": "vendor.act", "to": "plant.knee_damping_cmd"}],
            "sensors": {"knee_angle": [{"type": "quantize", "counts_per_rev": 4096}]},
            "record": ["knee_angle", "sensed.knee_angle", "knee_damping_cmd", "vendor.act", "fallen"],
            "stop_time": 1.0, "report": False}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    summary = run_scenario(path, tmp_path / "out", progress=False)
    assert summary["status"] == "completed", summary["reason"]
    result = read_csv(tmp_path / "out" / "result.csv")
    assert np.allclose(result["vendor.act"][:-1], 200.0 * result["sensed.knee_angle"][:-1], atol=1e-9)
    assert np.array_equal(result["knee_damping_cmd"], result["vendor.act"])
    assert np.all(result["vendor.act"] > 0)

"""FMUs that fail mid-run: the run ends with status failed, the reason, and the results up to then."""

from __future__ import annotations

import json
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

ROOT = Path(__file__).resolve().parent.parent


def _scenario(tmp_path: Path, fail_status: int, fail_time: float = 0.1) -> Path:
    data = {"plant": {"fmu": str(test_fmu("orch_first_order"))},
            "controllers": {"ctrl": {"fmu": str(test_fmu("orch_error_controller")),
                                     "parameters": {"fail_time": fail_time, "fail_status": fail_status}}},
            "connections": [{"from": "plant.x", "to": "ctrl.y"}, {"from": "ctrl.u", "to": "plant.u"}],
            "stop_time": 1.0, "report": True}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("fail_status, label", [(3, "fmi2Error"), (2, "fmi2Discard")])
def test_controller_failure_mid_run(tmp_path: Path, fail_status: int, label: str) -> None:
    summary = run_scenario(_scenario(tmp_path, fail_status), tmp_path / "out", progress=False)
    assert summary["status"] == "failed"
    assert label in summary["reason"]
    assert "controller 'ctrl'" in summary["reason"]
    assert "t = 0.1" in summary["reason"]
    assert "deliberate" in summary["reason"]  # the FMU's own log message
    written = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert written["status"] == "failed" and written["reason"] == summary["reason"]
    assert abs(written["end_time"] - 0.1) < 1e-12
    data = read_csv(tmp_path / "out" / "result.csv")
    # every communication point up to the failure is in result.csv, and nothing after it
    assert np.allclose(data["time"], np.arange(21) * 0.005, atol=1e-12)
    assert np.all(np.isfinite(data["x"]))
    assert (tmp_path / "out" / "report.png").stat().st_size > 0


def test_cli_reports_failure_without_traceback(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(_scenario(tmp_path, 3, 0.05)), "--out",
                           str(tmp_path / "out")], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 1
    assert done.stdout.startswith("failed:")
    assert "reason: controller 'ctrl'" in done.stdout and "fmi2Error" in done.stdout
    assert "Traceback" not in done.stdout + done.stderr


def test_cli_scenario_error_exit_code(tmp_path: Path) -> None:
    path = tmp_path / "typo.yaml"
    path.write_text("plant: {fmu: x.fmu}\nstop_tim: 1\n")
    for command in ("run", "validate"):
        done = subprocess.run([sys.executable, "-m", "orchestrator", command, str(path)], capture_output=True,
                              text=True, cwd=tmp_path)
        assert done.returncode == 2
        assert f"{path}: stop_tim: unknown key; did you mean 'stop_time'?" in done.stderr
        assert "Traceback" not in done.stderr


def _plant_only(tmp_path: Path, fmu: str, parameters: dict, stop: float = 1.0, **extra) -> Path:
    data = {"plant": {"fmu": str(test_fmu(fmu)), "parameters": parameters}, "step": 0.005, "stop_time": stop,
            "report": False, **extra}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("interface", ["model_exchange", "co_simulation"])
def test_plant_error_during_integration(tmp_path: Path, interface: str) -> None:
    """x rises from 0 towards b/a*u = 1.5 and the derivative evaluation fails once x > 1; under CVODE the
    failure happens inside the solver's callback and must still end the run cleanly."""
    path = _plant_only(tmp_path, "orch_first_order", {"a": 2.0, "b": 3.0, "x": 0.0, "x_max": 1.0},
                       intent={"u": [{"at": 0.0, "value": 1.0}]})
    data = yaml.safe_load(path.read_text())
    data["plant"]["interface"] = interface
    path.write_text(yaml.safe_dump(data))
    summary = run_scenario(path, tmp_path / "out", progress=False)
    assert summary["status"] == "failed"
    assert "exceeds x_max = 1" in summary["reason"]
    assert summary["reason"].startswith("plant")
    # x(t) = 1.5 (1 - exp(-2 t)) passes 1 at t = ln(3)/2 = 0.549 s
    crossing = math.log(3.0) / 2.0
    assert crossing - 0.005 <= summary["end_time"] <= crossing + 1e-9
    result = read_csv(tmp_path / "out" / "result.csv")
    assert result["time"][-1] <= crossing + 1e-9 and result["time"][-1] >= crossing - 0.0100001
    assert np.all(result["x"][:-1] <= 1.0)


def test_plant_requests_termination(tmp_path: Path) -> None:
    path = _plant_only(tmp_path, "orch_time_event", {"t_first": 0.0123, "period": 0.05, "terminate_after": 3})
    summary = run_scenario(path, tmp_path / "out", progress=False)
    assert summary["status"] == "failed"
    assert "the plant requested termination at t = 0.1123" in summary["reason"]
    assert summary["end_time"] == pytest.approx(0.1123, abs=1e-12)
    result = read_csv(tmp_path / "out" / "result.csv")
    assert result["time"][-1] == pytest.approx(0.1123, abs=1e-12)


def test_plant_falls(tmp_path: Path) -> None:
    path = _plant_only(tmp_path, "orch_time_event", {"t_first": 0.0123, "period": 0.05, "fall_after": 2})
    summary = run_scenario(path, tmp_path / "out", progress=False)
    assert summary["status"] == "fell"
    # fallen turns true at the event at 0.0623 (timed there); the run stops at the next communication point
    assert summary["fall_time"] == pytest.approx(0.0623, abs=1e-12)
    assert summary["end_time"] == pytest.approx(0.065, abs=1e-12)
    path = _plant_only(tmp_path, "orch_time_event", {"t_first": 0.0123, "period": 0.05, "fall_after": 2},
                       stop=0.2, stop_on_fall=False)
    summary = run_scenario(path, tmp_path / "out2", progress=False)
    assert summary["status"] == "fell" and summary["end_time"] == pytest.approx(0.2)
    assert summary["fall_time"] == pytest.approx(0.0623, abs=1e-12)
    path = _plant_only(tmp_path, "orch_time_event", {"t_first": 0.0123, "period": 0.05, "fall_after": 2},
                       record_events=False)
    summary = run_scenario(path, tmp_path / "out3", progress=False)
    assert summary["fall_time"] == pytest.approx(0.0623, abs=1e-12)  # timed at the event without event rows too
    assert 0.0623 not in read_csv(tmp_path / "out3" / "result.csv")["time"]


def test_real_plant_fall_is_a_fall_in_both_interfaces(tmp_path: Path) -> None:
    """Dropped without support the plant falls; ME terminates at the event, CS discards its step there."""
    from conftest import product_fmu

    times = {}
    for interface in ("model_exchange", "co_simulation"):
        data = {"plant": {"fmu": str(product_fmu("plant")), "interface": interface,
                          "parameters": {"init.mode": 0, "init.q.trunk_y": 0.93, "human.enabled": False, "human.support": 0,
                                         "knee.device": 0}},
                "step": 0.005, "stop_time": 3.0, "report": False}
        path = tmp_path / f"{interface}.yaml"
        path.write_text(yaml.safe_dump(data))
        summary = run_scenario(path, tmp_path / interface, progress=False)
        assert summary["status"] == "fell", summary["reason"]
        times[interface] = summary["fall_time"]
        assert read_csv(tmp_path / interface / "result.csv")["time"][-1] <= times[interface] + 1e-9
    assert times["co_simulation"] == pytest.approx(times["model_exchange"], abs=0.01)

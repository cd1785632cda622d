"""A run imports the heavy libraries only when it needs them: scipy.signal for a filter stage, matplotlib for
the report picture (slow imports that every run and every sweep worker would otherwise pay for at start)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import test_fmu

# the run in this process (the CLI's supervised run makes it in a forked child, which imports the same)
PROBE = """
import json, sys
from orchestrator.runner import run_scenario
sets = sys.argv[3:]
code = 0 if run_scenario(sys.argv[1], sys.argv[2], sets, progress=False)["status"] == "completed" else 1
print(json.dumps({"code": code, "loaded": sorted({m.split('.')[0] + '.' + m.split('.')[1] if '.' in m else m
                                                  for m in sys.modules if m.startswith(('scipy', 'matplotlib'))})}))
"""


def loaded_after_run(tmp_path: Path, sets: list[str]) -> list[str]:
    scenario = {"plant": {"fmu": str(test_fmu("orch_first_order")), "relative_tolerance": 1e-8},
                "controllers": {"ctrl": {"fmu": str(test_fmu("orch_p_controller")), "parameters": {"K": 4.0}}},
                "connections": [{"from": "plant.x", "to": "ctrl.y"}, {"from": "ctrl.u", "to": "plant.u"}],
                "stop_time": 0.1}
    path = tmp_path / "scenario.yaml"
    path.write_text(json.dumps(scenario))
    args = [str(path), str(tmp_path / "out"), *sets]
    done = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True, check=True)
    probe = json.loads(done.stdout.strip().splitlines()[-1])
    assert probe["code"] == 0, done.stdout + done.stderr
    return probe["loaded"]


@pytest.mark.parametrize("sets, expected", [
    (["report=false"], []),
    (["report=false", "sensors.x=[{type: butterworth, cutoff_hz: 20}]"], ["scipy.signal"]),
    (["report=true"], ["matplotlib.pyplot"]),
])
def test_heavy_imports_only_when_used(tmp_path: Path, sets: list[str], expected: list[str]) -> None:
    loaded = loaded_after_run(tmp_path, sets)
    for name in expected:
        assert name in loaded
    for name in ("scipy.signal", "matplotlib.pyplot"):
        if name not in expected:
            assert name not in loaded

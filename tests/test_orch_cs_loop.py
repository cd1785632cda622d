"""The master's loop with a Co-Simulation plant in C (orchestrator.csloop) against the same loop in Python.

Both runs happen here, the Python loop by refusing the C loop (``csloop.build`` returns None): result.csv byte
for byte, the summary (status, reason, end and fall time, steps), the progress display's calls. The cases put
every sensor stage, an actuation delay, the intent ramps, the fall (with and without stop_on_fall), failing
controllers and a failing plant on the compared path; the walking trial checks that the C loop is what runs.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml

from conftest import test_fmu
from orchestrator import csloop, plant, recorder
from orchestrator.runner import run_scenario

ROOT = Path(__file__).resolve().parent.parent
STAND = ROOT / "scenarios" / "stand.yaml"
WALK = ROOT / "scenarios" / "walk_40s_damping.yaml"
CS = "plant.interface=co_simulation"
SWING = ["plant.parameters.init.mode=0", "plant.parameters.init.q.hip=0.4", "plant.parameters.init.q.trunk_y=0.95"]
# every kind of sensor stage, recorded (sensed.*) and fed to the controller
SENSORS = ["sensors.knee_angle=[{type: quantize, counts_per_rev: 4096}, {type: delay, samples: 1}]",
           "sensors.tube_force=[{type: noise, std: 5.0}, {type: butterworth, cutoff_hz: 30, order: 3},"
           " {type: delay, samples: 2}, {type: saturate, min: -600.0, max: 600.0}]",
           "sensors.tube_moment=[{type: lowpass, cutoff_hz: 20}, {type: sample_hold, period: 0.015},"
           " {type: bias, value: 0.5}, {type: gain, gain: 1.01, offset: -0.2}]",
           "record=[q.knee, knee_angle, tube_force, sensed.knee_angle, sensed.tube_force, sensed.tube_moment,"
           " knee.knee_damping_cmd, knee.state, knee_damping_cmd, walk, speed_cmd, fallen]"]
CASES: dict[str, tuple[Path, list[str]]] = {
    "sensors": (STAND, [CS, *SWING, *SENSORS, "stop_time=2.0"]),
    "sensors_actuation_delay": (STAND, [CS, *SWING, *SENSORS, "stop_time=2.0", "controllers.knee.actuation_delay=3"]),
    "walk_start": (WALK, [CS, "stop_time=3.0"]),
    # dropped without support: the plant falls; CS discards its step there (stop_on_fall) or walks on fallen
    "fall": (STAND, [CS, "plant.parameters.init.mode=0", "plant.parameters.init.q.trunk_y=0.93",
                     "plant.parameters.human.enabled=false", "plant.parameters.human.support=0", "stop_time=3.0"]),
    "fall_going_on": (STAND, [CS, "plant.parameters.init.mode=0", "plant.parameters.init.q.trunk_y=0.93",
                              "plant.parameters.human.enabled=false", "plant.parameters.human.support=0",
                              "plant.parameters.stop_on_fall=false", "stop_time=2.0", "stop_on_fall=false"]),
}


def _text(path: Path) -> bytes:
    return (path / "result.csv").read_bytes()


def _both(scenario: Path, sets: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
          progress: bool = False) -> tuple[dict[str, Any], dict[str, Any]]:
    """(the C loop's summary, the Python loop's), with result.csv in tmp_path/c and tmp_path/python."""
    ran: list[int] = []
    build = csloop.build

    def counted(master: Any) -> csloop.CsLoop | None:
        loop = build(master)
        ran.append(loop is not None)
        return loop

    monkeypatch.setattr(csloop, "build", counted)
    fast = run_scenario(scenario, tmp_path / "c", ["report=false", *sets], progress=progress)
    assert ran == [True], "the C loop did not run"
    monkeypatch.setattr(csloop, "build", lambda master: None)
    slow = run_scenario(scenario, tmp_path / "python", ["report=false", *sets], progress=progress)
    monkeypatch.undo()
    return fast, slow


def _same(fast: dict[str, Any], slow: dict[str, Any], tmp_path: Path) -> None:
    assert _text(tmp_path / "c") == _text(tmp_path / "python")
    for key in ("status", "reason", "end_time", "fall_time", "steps", "metrics", "events"):
        assert json.dumps(fast[key], sort_keys=True) == json.dumps(slow[key], sort_keys=True), key


@pytest.mark.parametrize("case", sorted(CASES))
def test_c_loop_matches_python_loop(case: str, built_fmus: Path, tmp_path: Path,
                                    monkeypatch: pytest.MonkeyPatch) -> None:
    scenario, sets = CASES[case]
    fast, slow = _both(scenario, sets, tmp_path, monkeypatch)
    _same(fast, slow, tmp_path)
    expected = {"fall": "fell", "fall_going_on": "fell"}.get(case, "completed")
    assert fast["status"] == expected, fast["reason"]
    if case == "fall_going_on":
        assert fast["end_time"] == pytest.approx(2.0) and fast["fall_time"] < 1.5  # walked on fallen
    if case.startswith("sensors"):
        data = (tmp_path / "c" / "result.csv").read_text().splitlines()
        header = data[0].split(",")
        sensed = [row.split(",")[header.index("sensed.tube_force")] for row in data[1:]]
        assert len(set(sensed)) > len(sensed) // 2  # the noise and the filter are on the path


def test_walking_trial_steps_in_c(built_fmus: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The walking trial's loop is C's: Python's doStep is never called, C returns once per block of rows (and
    for the end), and with a recorder that writes after every row (flush_seconds 0) once per row."""
    calls: list[int] = []
    advance = plant.CsPlant.advance
    run = csloop.CsLoop.run

    def python_advance(self: Any, *args: Any) -> Any:
        calls.append(-1)
        return advance(self, *args)

    def c_run(self: csloop.CsLoop, k: int, phase: int) -> Any:
        result = run(self, k, phase)
        calls.append(result[0])
        return result

    monkeypatch.setattr(plant.CsPlant, "advance", python_advance)
    monkeypatch.setattr(csloop.CsLoop, "run", c_run)
    summary = run_scenario(WALK, tmp_path / "c", ["report=false", CS, "stop_time=12.0"], progress=False)
    assert summary["status"] == "completed" and summary["steps"] == 2400
    assert -1 not in calls
    blocks = 2400 // recorder.BLOCK_ROWS
    assert blocks >= 2 and calls.count(csloop.BLOCK) == blocks and calls[-1] == csloop.END and len(calls) == blocks + 1
    calls.clear()
    init = recorder.Recorder.__init__

    def writes_every_row(self: recorder.Recorder, *args: Any, **kwargs: Any) -> None:
        init(self, *args, **kwargs)
        self.flush_seconds = 0.0

    monkeypatch.setattr(recorder.Recorder, "__init__", writes_every_row)
    summary = run_scenario(WALK, tmp_path / "rows", ["report=false", CS, "stop_time=12.0"], progress=False)
    assert calls.count(csloop.BLOCK) == 2400 and calls[-1] == csloop.END
    monkeypatch.undo()
    monkeypatch.setattr(csloop, "build", lambda master: None)
    run_scenario(WALK, tmp_path / "python", ["report=false", CS, "stop_time=12.0"], progress=False)
    assert _text(tmp_path / "c") == _text(tmp_path / "rows") == _text(tmp_path / "python")


def test_progress_calls_are_the_python_loops(built_fmus: Path, tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    from orchestrator import progress as progress_module

    seen: dict[str, list[float]] = {}

    class Spy(progress_module.Progress):
        def __call__(self, t: float, stop: float, wall: float) -> None:
            seen.setdefault(self.label, []).append(t)

    for label in ("c", "python"):
        monkeypatch.setattr("orchestrator.runner.Progress", type("Spy", (Spy,), {"label": label}))
        if label == "python":
            monkeypatch.setattr(csloop, "build", lambda master: None)
        run_scenario(STAND, tmp_path / label, ["report=false", CS, "stop_time=1.0"], progress=True)
    assert seen["c"] == seen["python"] and len(seen["c"]) == 200 // 20


def _scenario(tmp_path: Path, data: dict[str, Any]) -> Path:
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("fail_status", [3, 2])
def test_failing_controller(fail_status: int, built_fmus: Path, tmp_path: Path,
                            monkeypatch: pytest.MonkeyPatch) -> None:
    path = _scenario(tmp_path, {
        "plant": {"fmu": str(test_fmu("orch_first_order")), "interface": "co_simulation"},
        "controllers": {"ctrl": {"fmu": str(test_fmu("orch_error_controller")),
                                 "parameters": {"fail_time": 0.1, "fail_status": fail_status}}},
        "connections": [{"from": "plant.x", "to": "ctrl.y"}, {"from": "ctrl.u", "to": "plant.u"}],
        "stop_time": 1.0})
    fast, slow = _both(path, [], tmp_path, monkeypatch)
    _same(fast, slow, tmp_path)
    assert fast["status"] == "failed" and "controller 'ctrl'" in fast["reason"] and "t = 0.1" in fast["reason"]
    assert "deliberate" in fast["reason"]  # the FMU's log message, through its logger callback from inside C


def test_failing_plant(built_fmus: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The derivative fails once x > 1 inside the plant's doStep."""
    path = _scenario(tmp_path, {
        "plant": {"fmu": str(test_fmu("orch_first_order")), "interface": "co_simulation",
                  "parameters": {"a": 2.0, "b": 3.0, "x": 0.0, "x_max": 1.0}},
        "intent": {"u": [{"at": 0.0, "value": 0.0}, {"ramp": [0.1, 0.3], "value": 1.0}]},
        "step": 0.005, "stop_time": 2.0})
    fast, slow = _both(path, [], tmp_path, monkeypatch)
    _same(fast, slow, tmp_path)
    assert fast["status"] == "failed" and fast["reason"].startswith("plant integration from t = ")


"""Plant events under the master: state events (bouncing ball) and time events, exact to 1e-9, none lost
when one falls on a communication point."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import test_fmu
from orchestrator.recorder import read_csv
from orchestrator.runner import run_scenario

G = 9.81
H = 0.005


def _run(tmp_path: Path, fmu: Path, parameters: dict, stop: float) -> tuple[dict, dict]:
    data = {"plant": {"fmu": str(fmu), "relative_tolerance": 1e-12, "parameters": parameters},
            "step": H, "stop_time": stop, "report": False}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    summary = run_scenario(path, tmp_path / "out", progress=False)
    assert summary["status"] == "completed", summary["reason"]
    return summary, read_csv(tmp_path / "out" / "result.csv")


def _bounce_times(h0: float, e: float, stop: float) -> list[float]:
    t = math.sqrt(2.0 * h0 / G)
    v = G * t
    times = []
    while t < stop and len(times) < 100:
        times.append(t)
        v *= e
        t += 2.0 * v / G
    return times


def _event_times(column: np.ndarray) -> list[float]:
    return [float(v) for v in np.unique(column) if v >= 0]


def test_bouncing_ball_state_events(tmp_path: Path) -> None:
    h0, e, stop = 1.0, 0.7, 2.0
    summary, data = _run(tmp_path, test_fmu("orch_bouncing_ball"), {"h": h0, "e": e}, stop)
    expected = _bounce_times(h0, e, stop)
    measured = _event_times(data["last_bounce"])
    assert len(measured) == len(expected) == int(data["bounces"][-1])
    assert np.max(np.abs(np.array(measured) - np.array(expected))) < 1e-9
    assert summary["events"]["state"] == len(expected)
    # each interior event adds a row at its time
    for t in expected:
        assert np.min(np.abs(data["time"] - t)) < 1e-9


def test_state_events_on_communication_points(tmp_path: Path) -> None:
    # h0 = g*0.1^2/2 hits the ground at t = 0.1; with e = 0.5 the next bounces are at 0.2, 0.25, 0.275
    # (all on the 5 ms grid), then 0.2875 (between points)
    h0, e, stop = G * 0.01 / 2.0, 0.5, 0.29
    expected = _bounce_times(h0, e, stop)
    assert [round(t / H, 6) % 1 == 0 for t in expected[:4]] == [True] * 4
    summary, data = _run(tmp_path, test_fmu("orch_bouncing_ball"), {"h": h0, "e": e}, stop)
    measured = _event_times(data["last_bounce"])
    assert int(data["bounces"][-1]) == len(expected) == 5
    assert np.max(np.abs(np.array(measured) - np.array(expected))) < 1e-9
    assert np.all(data["h"] >= -1e-9)  # no bounce lost: the ball never goes through the floor


@pytest.mark.parametrize("t_first, period", [(0.0123, 0.05), (0.1, 0.025), (0.0, 0.005)])
def test_time_events(tmp_path: Path, t_first: float, period: float) -> None:
    stop = 0.3
    summary, data = _run(tmp_path, test_fmu("orch_time_event"), {"t_first": t_first, "period": period}, stop)
    expected = [t_first + i * period for i in range(1000) if t_first + i * period <= stop + 1e-12]
    measured = _event_times(data["last_event"])
    assert int(data["n"][-1]) == len(expected)
    assert np.max(np.abs(np.array(measured) - np.array(expected))) < 1e-9
    # x integrates n: a late, early or lost event shows here
    x_exact = sum(stop - t for t in expected)
    assert abs(data["x"][-1] - x_exact) < 1e-9
    assert summary["events"]["time"] >= len(expected) - (1 if t_first == 0.0 else 0)
    summary_file = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary_file["status"] == "completed"


def test_input_changes_reach_event_mode(tmp_path: Path) -> None:
    """z = u - level flips because the held input changes at a communication point (CVODE cannot see it);
    armed is a Boolean input, so its change is set in Event Mode."""
    data = {"plant": {"fmu": str(test_fmu("orch_threshold")), "parameters": {"level": 0.5}},
            "intent": {"armed": [{"at": 0.05, "value": True}],
                       "u": [{"at": 0.1, "value": 1.0}, {"at": 0.2, "value": 0.0}, {"at": 0.3, "value": 0.2}]},
            "step": H, "stop_time": 0.4, "report": False}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    summary = run_scenario(path, tmp_path / "out", progress=False)
    assert summary["status"] == "completed", summary["reason"]
    result = read_csv(tmp_path / "out" / "result.csv")
    assert result["armed_at"][-1] == pytest.approx(0.05, abs=1e-12)
    assert int(result["crossings"][-1]) == 2  # up at 0.1, down at 0.2; 0.2 at 0.3 stays below
    assert _event_times(result["last_crossing"]) == pytest.approx([0.1, 0.2], abs=1e-12)
    above = result["above"] > 0.5
    inside = (result["time"] >= 0.1 - 1e-12) & (result["time"] < 0.2 - 1e-12)
    assert np.array_equal(above, inside)
    assert summary["events"]["input"] == 3  # armed at 0.05 (discrete input), the crossings at 0.1 and 0.2


def test_step_event(tmp_path: Path) -> None:
    """completedIntegratorStep is called at the end of each integration segment; the FMU asks for an event at
    its first call from 0.0123 s on, i.e. at the communication point 0.015 s."""
    summary, data = _run(tmp_path, test_fmu("orch_threshold"), {"step_event_after": 0.0123}, 0.05)
    assert summary["events"]["step"] == 1
    assert data["step_event_time"][-1] == pytest.approx(0.015, abs=1e-12)
    assert np.all(data["step_event_time"][data["time"] < 0.015 - 1e-12] == -1)


def test_single_fmu_matches_fmpy_simulate(tmp_path: Path) -> None:
    """The master on a plant alone agrees with FMPy's simulate_fmu, the single-FMU baseline."""
    from fmpy import simulate_fmu

    fmu = test_fmu("orch_bouncing_ball")
    _, data = _run(tmp_path, fmu, {"h": 1.0, "e": 0.7}, 2.0)
    baseline = simulate_fmu(str(fmu), stop_time=2.0, output_interval=H, relative_tolerance=1e-10,
                            start_values={"h": 1.0, "e": 0.7}, output=["h", "v", "bounces"], record_events=False)
    on_grid = np.abs(data["time"] / H - np.round(data["time"] / H)) < 1e-6
    assert np.allclose(data["time"][on_grid], baseline["time"], atol=1e-12)
    assert np.max(np.abs(data["h"][on_grid] - baseline["h"])) < 1e-6
    assert np.array_equal(data["bounces"][on_grid], baseline["bounces"])

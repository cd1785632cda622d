"""The master's fast paths give the same result.csv, byte for byte, as the reference paths.

Fast: FMI calls straight into the FMUs' C functions (orchestrator.fmi, orchestrator.cvode), batched through the
compiled fmicalls module or one by one in Python (orchestrator.batch), CVODE's callbacks (right-hand side, root
function, Newton matrix, linear solver) in C (orchestrator.native) or in Python. Reference
(ORCHESTRATOR_FMI=fmpy): FMPy's wrappers and its CVodeSolver (with the same NewtonSystem). Both runs happen here, on scenarios/stand.yaml as shipped and varied so
that events, noise, filters and delays are on the path too.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from orchestrator import recorder
from orchestrator.runner import run_scenario

ROOT = Path(__file__).resolve().parent.parent
STAND = ROOT / "scenarios" / "stand.yaml"
WALK = ROOT / "scenarios" / "walk_40s_damping.yaml"
# the thigh swung forward and the trunk dropped from 3 cm: contact state events under the controller
SWING = ["plant.parameters.init.mode=0", "plant.parameters.init.q.hip=0.4", "plant.parameters.init.q.trunk_y=0.95"]
SENSORS = ["sensors.tube_force=[{type: noise, std: 5.0}, {type: butterworth, cutoff_hz: 30}, {type: delay, samples: 2}]",
           "sensors.tube_moment=[{type: lowpass, cutoff_hz: 20}, {type: sample_hold, period: 0.01}]"]
CASES = {
    "stand_me": [],
    "stand_cs": ["plant.interface=co_simulation"],
    "swing_me": [*SWING, *SENSORS, "stop_time=3.0"],
    "swing_cs": [*SWING, *SENSORS, "stop_time=3.0", "plant.interface=co_simulation"],
    "swing_cs_delay": [*SWING, *SENSORS, "stop_time=3.0", "plant.interface=co_simulation",
                       "controllers.knee.actuation_delay=2"],
    "swing_me_delay": [*SWING, *SENSORS, "stop_time=3.0", "controllers.knee.actuation_delay=1"],
}


def _run(out: Path, sets: list[str]) -> dict:
    return run_scenario(STAND, out, ["report=false", *sets], progress=False)


@pytest.mark.parametrize("case", sorted(CASES))
def test_fast_paths_match_reference(case: str, built_fmus: Path, tmp_path: Path,
                                    monkeypatch: pytest.MonkeyPatch) -> None:
    sets = CASES[case]
    fast = _run(tmp_path / "fast", sets)
    monkeypatch.setenv("ORCHESTRATOR_FMI", "fmpy")
    reference = _run(tmp_path / "reference", sets)
    assert fast["status"] == reference["status"] == "completed", (fast["reason"], reference["reason"])
    assert fast["events"] == reference["events"]
    if case.startswith("swing_me"):
        assert fast["events"]["count"] > 0  # the events are on the compared path
    fast_csv = (tmp_path / "fast" / "result.csv").read_bytes()
    reference_csv = (tmp_path / "reference" / "result.csv").read_bytes()
    assert fast_csv.count(b"\n") > fast["steps"]  # header + a row per communication point at least
    assert fast_csv == reference_csv
    for key in ("metrics", "end_time", "fall_time"):
        assert json.dumps(fast[key], sort_keys=True) == json.dumps(reference[key], sort_keys=True)


def test_model_exchange_passes_and_input_restarts_run_in_c(built_fmus: Path, tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """On the fast path the ME plant's passes between events and its restarts after input changes run in C
    (``cvode.NativePass``); in the first steps of the walking trial, with the damping command changing every
    sample of the swing, the results are those of the reference path, byte for byte."""
    from orchestrator import cvode

    counts = {"run": 0, "input_restart": 0}
    for name in counts:
        original = getattr(cvode.NativePass, name)

        def counted(self: cvode.NativePass, *args: float, _name: str = name, _original: Any = original) -> Any:
            counts[_name] += 1
            return _original(self, *args)

        monkeypatch.setattr(cvode.NativePass, name, counted)
    sets = ["report=false", "stop_time=3.0"]
    fast = run_scenario(WALK, tmp_path / "fast", sets, progress=False)
    monkeypatch.undo()
    assert counts["run"] >= fast["steps"]  # a pass per interval at least
    assert counts["input_restart"] > 50
    monkeypatch.setenv("ORCHESTRATOR_FMI", "fmpy")
    reference = run_scenario(WALK, tmp_path / "reference", sets, progress=False)
    assert fast["status"] == reference["status"] == "completed"
    assert fast["events"] == reference["events"] and fast["events"]["count"] > 5
    assert (tmp_path / "fast" / "result.csv").read_bytes() == (tmp_path / "reference" / "result.csv").read_bytes()


def _jacobian_after_run(scenario: Path, sets: list[str]) -> tuple[tuple[int, ...], bytes]:
    """(Jacobian requests, computed ones, steps, linear-solver setups, solves, summed LU sizes) and the last kept
    Jacobian of a run's ME plant."""
    from orchestrator.master import Master
    from orchestrator.runner import cleanup, prepare
    from orchestrator.scenario import load

    plan = prepare(load(scenario, ["report=false", *sets]))
    try:
        master = Master(plan, recorder.Recorder(None, plan.record))
        assert master.run().status == "completed"
    finally:
        cleanup(plan)
    newton = master.plant.solver.newton
    c, r = newton.context, newton.linear
    return (c.jac_calls, c.jac_computed, c.steps_base, r.setups, r.solves, r.rest_sum), newton.kept.tobytes()


@pytest.mark.parametrize("own_linear_solver", [True, False])
def test_newton_system_is_the_same_on_both_paths(own_linear_solver: bool, built_fmus: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """The direct path and FMPy's (its CVodeSolver and wrappers) compute the same Jacobians, bit for bit, serve
    restarts from the kept one (fewer computed than CVODE asked for) and factor the same reduced matrices; also
    with SUNDIALS' own dense solver (used should its structure not be as expected)."""
    from orchestrator import cvode

    sets = [*SWING, "stop_time=1.0"]
    layout = None if own_linear_solver else False  # None: checked (and found as expected) on first use
    monkeypatch.setattr(cvode, "_layout", layout)
    runs = {"direct": _jacobian_after_run(STAND, sets)}
    monkeypatch.setenv("ORCHESTRATOR_FMI", "fmpy")
    runs["fmpy"] = _jacobian_after_run(STAND, sets)
    assert runs["direct"] == runs["fmpy"]
    (asked, computed, _steps, setups, _solves, rest_sum), _kept = runs["direct"]
    assert 0 < computed < asked
    if own_linear_solver:
        assert 0 < rest_sum < setups * 52  # the LU is smaller than the plant's 52 states
    else:
        assert setups == 0  # SUNDIALS' dense solver did the work


@pytest.mark.parametrize("own_linear_solver", [True, False])
def test_the_kept_jacobian_is_the_closed_form_one(own_linear_solver: bool, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """On the harmonic oscillator x' = v, v' = -omega^2 x (tests/fmus/glue_oscillator, coupled: an LU of both
    states) the Newton matrix's Jacobian is [[0, 1], [-omega^2, 0]], and the trajectory is cos(omega t)."""
    import numpy as np
    import yaml

    from orchestrator import cvode

    from conftest import test_fmu

    omega = 3.0
    scenario = tmp_path / "oscillator.yaml"
    scenario.write_text(yaml.safe_dump({
        "plant": {"fmu": str(test_fmu("glue_oscillator")), "parameters": {"omega": omega, "switch_time": 10.0},
                  "relative_tolerance": 1e-10},
        "step": 0.005, "stop_time": 2.0, "report": False, "record": ["x", "v"]}))
    monkeypatch.setattr(cvode, "_layout", None if own_linear_solver else False)
    (asked, computed, _steps, setups, _solves, _rest), kept = _jacobian_after_run(scenario, [])
    jacobian = np.frombuffer(kept).reshape(2, 2).T  # kept column by column
    assert np.allclose(jacobian, [[0.0, 1.0], [-omega ** 2, 0.0]], rtol=0, atol=1e-6 * omega ** 2)
    assert computed >= 1 and (setups > 0) == own_linear_solver
    summary = run_scenario(scenario, tmp_path / "out", progress=False)
    columns = recorder.read_csv(tmp_path / "out" / "result.csv")
    assert summary["status"] == "completed"
    assert np.max(np.abs(columns["x"] - np.cos(omega * columns["time"]))) < 1e-6

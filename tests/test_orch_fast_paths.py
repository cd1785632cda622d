"""The master's fast paths give the same result.csv, byte for byte, as the reference paths.

Fast: FMI calls straight into the FMUs' C functions (orchestrator.fmi, orchestrator.cvode), batched through the
compiled fmicalls module or one by one in Python (orchestrator.batch), CVODE's callbacks (right-hand side, root
function, Newton matrix, linear solver) in C (orchestrator.native) or in Python. Reference
(ORCHESTRATOR_FMI=fmpy): FMPy's wrappers and its CVodeSolver (with the same NewtonSystem). Both runs happen here, on scenarios/stand.yaml as shipped and varied so
that events, noise, filters and delays are on the path too.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pytest

from orchestrator import batch, native, recorder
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
    "swing_me_python_callbacks": [*SWING, *SENSORS, "stop_time=3.0"],
    "swing_cs_delay": [*SWING, *SENSORS, "stop_time=3.0", "plant.interface=co_simulation",
                       "controllers.knee.actuation_delay=2"],
    "swing_cs_python_batches": [*SWING, *SENSORS, "stop_time=3.0", "plant.interface=co_simulation"],
    "swing_me_python_batches": [*SWING, *SENSORS, "stop_time=3.0", "controllers.knee.actuation_delay=1"],
}


def _run(out: Path, sets: list[str]) -> dict:
    return run_scenario(STAND, out, ["report=false", *sets], progress=False)


@pytest.mark.parametrize("case", sorted(CASES))
def test_fast_paths_match_reference(case: str, built_fmus: Path, tmp_path: Path,
                                    monkeypatch: pytest.MonkeyPatch) -> None:
    sets = CASES[case]
    if case.endswith("python_callbacks"):
        monkeypatch.setattr(native, "_tried", True)
        monkeypatch.setattr(native, "_loaded", None)
    if case.endswith("python_batches"):  # no compiled fmicalls: its Python fallback
        monkeypatch.setattr(batch, "_looked_up", True)
        monkeypatch.setattr(batch, "_module", None)
    fast = _run(tmp_path / "fast", sets)
    monkeypatch.undo()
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


def _jacobian_after_run(sets: list[str]) -> tuple[tuple[int, ...], bytes]:
    """(Jacobian requests, computed ones, steps, linear-solver setups, solves, summed LU sizes) and the last kept
    Jacobian of a run's ME plant."""
    from orchestrator.master import Master
    from orchestrator.runner import cleanup, prepare
    from orchestrator.scenario import load

    plan = prepare(load(STAND, ["report=false", *sets]))
    try:
        master = Master(plan, recorder.Recorder(None, plan.record))
        assert master.run().status == "completed"
    finally:
        cleanup(plan)
    newton = master.plant.solver.newton
    c, r = newton.context, newton.linear
    return (c.jac_calls, c.jac_computed, c.steps_base, r.setups, r.solves, r.rest_sum), newton.kept.tobytes()


@pytest.mark.parametrize("own_linear_solver", [True, False])
def test_newton_system_is_the_same_on_every_path(own_linear_solver: bool, built_fmus: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """The C Newton system, the Python one and the reference path's compute the same Jacobians, bit for bit,
    serve restarts from the kept one (fewer computed than CVODE asked for) and factor the same reduced
    matrices; also with SUNDIALS' own dense solver (used should its structure not be as expected), then with
    results bit-identical to each other as well."""
    from orchestrator import cvode

    sets = [*SWING, "stop_time=1.0"]
    layout = None if own_linear_solver else False  # None: checked (and found as expected) on first use
    monkeypatch.setattr(cvode, "_layout", layout)
    runs = {"c": _jacobian_after_run(sets)}
    assert native.library() is not None  # else "c" was the Python path too
    monkeypatch.setattr(native, "_tried", True)
    monkeypatch.setattr(native, "_loaded", None)
    runs["python"] = _jacobian_after_run(sets)
    monkeypatch.undo()
    monkeypatch.setattr(cvode, "_layout", layout)
    monkeypatch.setenv("ORCHESTRATOR_FMI", "fmpy")
    runs["reference"] = _jacobian_after_run(sets)
    assert runs["c"] == runs["python"] == runs["reference"]
    (asked, computed, _steps, setups, _solves, rest_sum), _kept = runs["c"]
    assert 0 < computed < asked
    if own_linear_solver:
        assert 0 < rest_sum < setups * 52  # the LU is smaller than the plant's 52 states
    else:
        assert setups == 0  # SUNDIALS' dense solver did the work



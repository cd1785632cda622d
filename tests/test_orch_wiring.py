"""Wiring checks before the first step: every error names the key and what was expected."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from conftest import test_fmu
from orchestrator.errors import ScenarioError
from orchestrator.runner import cleanup, prepare
from orchestrator.scenario import load
from orchestrator.units import conversion, parse_unit


@pytest.fixture(scope="module")
def fmus() -> dict[str, Path]:
    return {name: test_fmu(f"orch_{name}") for name in
            ("first_order", "p_controller", "probe", "bouncing_ball")}


def _scenario(fmus: dict[str, Path], **changes) -> dict:
    data = {"plant": {"fmu": str(fmus["first_order"])},
            "controllers": {"ctrl": {"fmu": str(fmus["p_controller"])}},
            "connections": [{"from": "plant.x", "to": "ctrl.y"}, {"from": "ctrl.u", "to": "plant.u"}],
            "stop_time": 0.1, "report": False}
    data.update(changes)
    return data


def _plan(tmp_path: Path, data: dict):
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    run = prepare(load(path))
    cleanup(run)
    return run


def _error(tmp_path: Path, data: dict) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        _plan(tmp_path, data)
    assert str(tmp_path / "scenario.yaml") in str(info.value)
    return info.value


def _with_connections(fmus: dict[str, Path], *connections: dict, **controllers) -> dict:
    data = _scenario(fmus, connections=list(connections))
    data["controllers"].update({k: {"fmu": str(fmus[v])} for k, v in controllers.items()})
    return data


def test_valid_plan(tmp_path: Path, fmus: dict[str, Path]) -> None:
    run = _plan(tmp_path, _scenario(fmus))
    assert [link.label for link in run.links] == ["plant.x -> ctrl.y", "ctrl.u -> plant.u"]
    assert run.base_step == 0.005 and run.n_steps == 20


def test_source_must_be_an_output(tmp_path: Path, fmus: dict[str, Path]) -> None:
    error = _error(tmp_path, _with_connections(fmus, {"from": "plant.u", "to": "ctrl.y"}))
    assert error.key == "connections[0].from" and "is a input, not an output" in error.problem


def test_target_must_be_an_input(tmp_path: Path, fmus: dict[str, Path]) -> None:
    error = _error(tmp_path, _with_connections(fmus, {"from": "ctrl.u", "to": "plant.x"}))
    assert error.key == "connections[0].to" and "not an input" in error.problem


def test_unknown_port_and_instance_suggest(tmp_path: Path, fmus: dict[str, Path]) -> None:
    error = _error(tmp_path, _with_connections(fmus, {"from": "plant.xx", "to": "ctrl.y"}))
    assert "has no port 'xx'" in error.problem and error.suggestion == "x"
    error = _error(tmp_path, _with_connections(fmus, {"from": "plant.x", "to": "ctrll.y"}))
    assert "unknown instance 'ctrll'" in error.problem and error.suggestion == "ctrl"
    error = _error(tmp_path, _with_connections(fmus, {"from": "plantx", "to": "ctrl.y"}))
    assert "INSTANCE.PORT" in error.problem


def test_type_mismatch(tmp_path: Path, fmus: dict[str, Path]) -> None:
    error = _error(tmp_path, _with_connections(fmus, {"from": "probe.out_bool", "to": "plant.u"}, probe="probe"))
    assert "type mismatch, Boolean output into Real input" in error.problem
    error = _error(tmp_path, _with_connections(fmus, {"from": "plant.x", "to": "probe.in_int"}, probe="probe"))
    assert "Real output into Integer input" in error.problem


def test_integer_into_real_is_fine(tmp_path: Path, fmus: dict[str, Path]) -> None:
    run = _plan(tmp_path, _with_connections(fmus, {"from": "probe.out_int", "to": "plant.u"}, probe="probe"))
    assert run.links[0].label == "probe.out_int -> plant.u"


def test_unit_mismatch_and_declared_conversion(tmp_path: Path, fmus: dict[str, Path]) -> None:
    error = _error(tmp_path, _with_connections(fmus, {"from": "plant.x", "to": "probe.in_rad"}, probe="probe"))
    assert "unit mismatch, 'm' does not convert to 'rad'" in error.problem
    assert "declared conversion" in error.expected
    run = _plan(tmp_path, _with_connections(
        fmus, {"from": "plant.x", "to": "probe.in_rad", "conversion": {"gain": 2.0, "offset": 0.1}}, probe="probe"))
    assert (run.links[0].gain, run.links[0].offset) == (2.0, 0.1)


def test_convertible_units(tmp_path: Path, fmus: dict[str, Path]) -> None:
    run = _plan(tmp_path, _with_connections(fmus, {"from": "p1.out_torque", "to": "p2.in_energy"},
                                            p1="probe", p2="probe"))
    assert (run.links[0].gain, run.links[0].offset) == (1.0, 0.0)  # N.m -> J
    assert conversion(parse_unit("mm"), parse_unit("m")) == (0.001, 0.0)
    assert conversion(parse_unit("rpm"), parse_unit("rad/s"))[0] == pytest.approx(0.10471975511965977)
    assert conversion(parse_unit("N"), parse_unit("N.m")) is None


def test_input_driven_twice(tmp_path: Path, fmus: dict[str, Path]) -> None:
    error = _error(tmp_path, _with_connections(fmus, {"from": "ctrl.u", "to": "plant.u"},
                                               {"from": "ctrl2.u", "to": "plant.u"}, ctrl2="p_controller"))
    assert "plant.u is driven twice" in error.problem and error.key == "connections[1]"
    data = _scenario(fmus, intent={"u": [{"at": 0.0, "value": 1.0}]})
    error = _error(tmp_path, data)
    assert "driven twice: by intent.u" in error.problem


def test_step_not_a_multiple_of_base_step(tmp_path: Path, fmus: dict[str, Path]) -> None:
    data = _with_connections(fmus, probe="probe")
    data["step"] = 0.003
    error = _error(tmp_path, data)
    assert error.key == "controllers.ctrl.step" and "not an integer multiple of the base step 0.003" in error.problem
    data["step"] = 0.005  # probe at 0.01 = 2 base steps is fine
    run = _plan(tmp_path, data)
    assert run.controllers["probe"].ratio == 2


def test_fixed_step_fmu_refuses_other_step(tmp_path: Path, fmus: dict[str, Path]) -> None:
    data = _scenario(fmus)
    data["controllers"]["ctrl"]["step"] = 0.01
    error = _error(tmp_path, data)
    assert "runs only at its fixed step 0.005" in error.problem
    assert "canHandleVariableCommunicationStepSize=false" in error.problem


def test_stop_time_off_grid(tmp_path: Path, fmus: dict[str, Path]) -> None:
    error = _error(tmp_path, _scenario(fmus, stop_time=0.0123))
    assert error.key == "stop_time" and "not on the communication grid" in error.problem


def test_parameters_checked(tmp_path: Path, fmus: dict[str, Path]) -> None:
    data = _scenario(fmus)
    data["plant"]["parameters"] = {"aa": 1.0}
    error = _error(tmp_path, data)
    assert error.key == "plant.parameters.aa" and error.suggestion == "a"
    data["plant"]["parameters"] = {"der(x)": 1.0}
    assert "cannot be set" in _error(tmp_path, data).problem
    data["plant"]["parameters"] = {"a": True}
    assert _error(tmp_path, data).expected == "a number"
    data["plant"]["parameters"] = {"a": "2 rad"}
    assert "does not convert" in _error(tmp_path, data).problem
    data["plant"]["parameters"] = {"a": "120 min-1"}
    assert _plan(tmp_path, data).plant_parameters == {"a": pytest.approx(2.0)}


def test_intent_sensor_record_names(tmp_path: Path, fmus: dict[str, Path]) -> None:
    data = _scenario(fmus, connections=[{"from": "plant.x", "to": "ctrl.y"}], intent={"uu": [{"at": 0, "value": 1}]})
    error = _error(tmp_path, data)
    assert error.key == "intent.uu" and error.suggestion == "u"
    data = _scenario(fmus, intent={"x": [{"at": 0, "value": 1}]})
    assert "is a output" in _error(tmp_path, data).problem
    data = _scenario(fmus, sensors={"xx": [{"type": "noise", "std": 0.1}]})
    error = _error(tmp_path, data)
    assert error.key == "sensors.xx" and error.suggestion == "x"
    data = _scenario(fmus, record=["x", "ctrl.uu"])
    assert _error(tmp_path, data).suggestion == "u"
    data = _scenario(fmus, record=["xx"])
    assert _error(tmp_path, data).suggestion == "x"


def test_interfaces_checked(tmp_path: Path, fmus: dict[str, Path]) -> None:
    data = _scenario(fmus, controllers={}, connections=[], step=0.005)
    data["plant"] = {"fmu": str(fmus["bouncing_ball"]), "interface": "co_simulation"}
    assert "has no Co-Simulation interface" in _error(tmp_path, data).problem
    data = _scenario(fmus)
    data["controllers"]["ball"] = {"fmu": str(fmus["bouncing_ball"]), "step": 0.005}
    error = _error(tmp_path, data)
    assert error.key == "controllers.ball.fmu" and "has no Co-Simulation interface" in error.problem


def test_auto_connect_by_name(tmp_path: Path, fmus: dict[str, Path]) -> None:
    data = _scenario(fmus, connections=[{"from": "plant.x", "to": "ctrl.y"}])
    run = _plan(tmp_path, data)
    assert "ctrl.u -> plant.u" in [link.label for link in run.links]  # same name: connected automatically
    data["auto_connect"] = False
    assert [link.label for link in _plan(tmp_path, data).links] == ["plant.x -> ctrl.y"]

"""The controllers as FMI 2.0 components: bad calls give an error status and a message, states round-trip."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi2 import fmi2Error

from fmu_driver import FmuDriver

H = 0.005
CONTROLLERS = ["damping_knee_fmu", "powered_knee_fmu"]
COMMAND = {"damping_knee_fmu": "knee_damping_cmd", "powered_knee_fmu": "knee_current_cmd"}


@pytest.fixture(params=CONTROLLERS)
def controller(request: pytest.FixtureRequest) -> tuple[str, Path]:
    return request.param, request.getfixturevalue(request.param)


@pytest.fixture
def driver(controller: tuple[str, Path]):
    d = FmuDriver(controller[1])
    d.initialize({"knee_angle": 0.1})
    yield d
    d.close()


def test_wrong_step_size_is_an_error_with_a_reason(driver: FmuDriver) -> None:
    status, message = driver.error_of(driver.fmu.doStep, 0.0, 0.01)
    assert status == fmi2Error
    assert "0.01" in message and "0.005" in message and "fixed step" in message


def test_step_from_the_wrong_time_is_an_error(driver: FmuDriver) -> None:
    status, message = driver.error_of(driver.fmu.doStep, 1.0, H)
    assert status == fmi2Error and "t = 1" in message


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_rejected_and_changes_nothing(driver: FmuDriver, bad: float) -> None:
    status, message = driver.error_of(driver.fmu.setReal, [driver.vr("tube_force")], [bad])
    assert status == fmi2Error and "tube_force" in message and "finite" in message
    assert driver.get("tube_force") == 0.0
    driver.fmu.doStep(0.0, H)  # the instance goes on


def test_unknown_value_reference_is_an_error(driver: FmuDriver) -> None:
    status, message = driver.error_of(driver.fmu.getReal, [12345])
    assert status == fmi2Error and "unknown value reference 12345" in message
    status, message = driver.error_of(driver.fmu.setInteger, [77], [1])
    assert status == fmi2Error and "unknown value reference 77" in message


def test_fixed_parameter_cannot_be_set_after_initialization(driver: FmuDriver) -> None:
    status, message = driver.error_of(driver.fmu.setInteger, [driver.vr("initial_state")], [2])
    assert status == fmi2Error and "initial_state" in message and "fixed parameter" in message
    assert driver.get("state") == 1


def test_outputs_cannot_be_set(driver: FmuDriver, controller: tuple[str, Path]) -> None:
    status, message = driver.error_of(driver.fmu.setReal, [driver.vr(COMMAND[controller[0]])], [1.0])
    assert status == fmi2Error and "computed by the FMU" in message


def test_out_of_range_parameter_is_rejected(controller: tuple[str, Path]) -> None:
    d = FmuDriver(controller[1])
    try:
        status, message = d.error_of(d.fmu.setInteger, [d.vr("initial_state")], [7])
        assert status == fmi2Error and "outside its range [1, 5]" in message
    finally:
        d.close()


def test_unknown_log_category_is_an_error(driver: FmuDriver) -> None:
    status, message = driver.error_of(driver.fmu.setDebugLogging, True, ["logNoSuchThing"])
    assert status == fmi2Error and "logNoSuchThing" in message


def test_transitions_are_logged_as_events(damping_knee_fmu: Path) -> None:
    d = FmuDriver(damping_knee_fmu)
    try:
        d.initialize({"initial_state": 5, "knee_angle": 0.05})
        d.set({"tube_force": 500.0})
        d.fmu.doStep(0.0, H)
        assert d.get("state") == 1
        assert any(cat == "logEvents" and "state 5 -> 1" in msg and "T51" in msg for _, cat, msg in d.messages)
    finally:
        d.close()


def gait_samples(n: int) -> list[dict[str, float]]:
    """Deterministic, varied inputs: a sinusoidal knee angle with loads that drive the FSM around."""
    t = np.arange(n) * H
    angle = 0.5 * (1 - np.cos(2 * np.pi * t / 1.1))
    force = np.where(np.sin(2 * np.pi * t / 1.1) < 0.3, 700.0, 0.0)
    moment = 60 * np.sin(2 * np.pi * t / 1.1)
    velocity = 100 * np.gradient(angle, H)
    return [{"knee_angle": a, "tube_force": f, "tube_moment": m, "motor_velocity": v}
            for a, f, m, v in zip(angle, force, moment, velocity)]


def run_steps(d: FmuDriver, samples: list[dict[str, float]], start: int, command: str) -> list[tuple[float, int]]:
    out = []
    for k, sample in enumerate(samples):
        d.set({name: value for name, value in sample.items() if name in d.variables})
        d.fmu.doStep((start + k) * H, H)
        out.append((d.get(command), d.get("state"), d.get("knee_velocity_estimate")))
    return out


def test_serialized_state_continues_bit_identically_in_a_new_instance(controller: tuple[str, Path]) -> None:
    name, path = controller
    samples = gait_samples(400)
    original = FmuDriver(path, instance_name="original")
    copy = FmuDriver(path, instance_name="copy")
    try:
        original.initialize({k: v for k, v in samples[0].items() if k in original.variables})
        first = run_steps(original, samples[:300], 0, COMMAND[name])
        assert len({state for _, state, _ in first}) >= 3, "the snapshot should be taken mid-cycle"
        state = original.fmu.getFMUstate()
        serialized = bytes(original.fmu.serializeFMUstate(state))
        original.fmu.freeFMUstate(state)

        copy.initialize({"knee_angle": 0.0})
        restored = copy.fmu.deSerializeFMUstate(serialized)
        copy.fmu.setFMUstate(restored)
        copy.fmu.freeFMUstate(restored)
        continued = run_steps(original, samples[300:], 300, COMMAND[name])
        replayed = run_steps(copy, samples[300:], 300, COMMAND[name])
        assert len(continued) == 100
        assert continued == replayed  # exact equality of every double and state
    finally:
        original.close()
        copy.close()


def test_state_of_another_fmu_is_refused(damping_knee_fmu: Path, powered_knee_fmu: Path) -> None:
    damping, powered = FmuDriver(damping_knee_fmu), FmuDriver(powered_knee_fmu)
    try:
        damping.initialize()
        powered.initialize()
        state = damping.fmu.getFMUstate()
        serialized = bytes(damping.fmu.serializeFMUstate(state))
        status, message = powered.error_of(powered.fmu.deSerializeFMUstate, serialized)
        assert status == fmi2Error and "not a serialized state of this FMU" in message
        damping.fmu.freeFMUstate(state)
    finally:
        damping.close()
        powered.close()


def test_get_and_set_state_rewinds_an_instance(driver: FmuDriver, controller: tuple[str, Path]) -> None:
    samples = gait_samples(200)
    run_steps(driver, samples[:120], 0, COMMAND[controller[0]])
    state = driver.fmu.getFMUstate()
    ahead = run_steps(driver, samples[120:], 120, COMMAND[controller[0]])
    driver.fmu.setFMUstate(state)
    again = run_steps(driver, samples[120:], 120, COMMAND[controller[0]])
    driver.fmu.freeFMUstate(state)
    assert ahead == again

"""Human-intent schedules: steps and linear ramps."""

from __future__ import annotations

from orchestrator.intent import Schedule, start_value
from orchestrator.scenario import IntentEvent


def test_steps_and_ramps() -> None:
    speed = Schedule(0.0, [IntentEvent(0.0, 0.0, 1.1), IntentEvent(10.0, 15.0, 1.4), IntentEvent(20.0, 20.0, 0.8),
                           IntentEvent(30.0, 32.0, 1.0)])
    assert speed(0.0) == 1.1
    assert speed(9.99) == 1.1
    assert speed(10.0) == 1.1
    assert abs(speed(12.5) - 1.25) < 1e-12
    assert speed(15.0) == 1.4
    assert speed(19.99) == 1.4
    assert speed(20.0) == 0.8
    assert abs(speed(31.0) - 0.9) < 1e-12
    assert speed(40.0) == 1.0


def test_boolean_step_and_initial_value() -> None:
    walk = Schedule(start_value("Boolean", "false"), [IntentEvent(1.0, 1.0, True), IntentEvent(30.0, 30.0, False)])
    assert walk(0.0) is False
    assert walk(0.995) is False
    assert walk(1.0) is True
    assert walk(29.9) is True
    assert walk(30.0) is False
    assert start_value("Real", "0.7") == 0.7
    assert start_value("Integer", None) == 0

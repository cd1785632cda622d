"""Each FSM transition rule of both knee controllers at its threshold.

With the filter cut-offs raised to 1 MHz the velocity (and moment-rate) estimates are the plain backward
differences of the samples, so every condition of a rule can be put on either side of its threshold.
A sample sequence on the firing side by a small margin must transition; on the other side it must not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from fmu_driver import FmuDriver

DEG = math.pi / 180.0
H = 0.005
MASS, G = 75.0, 9.81
TINY = 1e-9  # rad per sample: a rate of 2e-7 rad/s, negligible next to every angle threshold
UNFILTERED = {"angle_filter_frequency": 1e6, "velocity_filter_frequency": 1e6}


@dataclass
class Case:
    name: str
    source: int
    target: int
    fires: list[dict[str, float]]  # samples, one per doStep; the first also initializes the filters
    holds: list[dict[str, float]]
    parameters: dict[str, float] = field(default_factory=dict)


def ramp(start: float, step: float, n: int, **constant: float) -> list[dict[str, float]]:
    return [{"knee_angle": start + k * step, **constant} for k in range(n)]


STANCE = {"tube_force": 700.0, "tube_moment": 0.0}
T12 = 15 * DEG
T23_MOMENT = 0.5 * MASS
T34_FORCE = 0.05 * MASS * G

DAMPING_CASES = [
    Case("T12 angle", 1, 2, ramp(T12 - 1e-7, -TINY, 13, **STANCE), ramp(T12 + 1e-7, -TINY, 13, **STANCE)),
    # duration(theta_k < 15 deg) > 0.05 s: 12 samples below span 0.055 s; 11 span exactly 0.05 s
    Case("T12 duration", 1, 2, ramp(10 * DEG, -TINY, 13, **STANCE), ramp(10 * DEG, -TINY, 12, **STANCE)),
    Case("T12 velocity", 1, 2, ramp(10 * DEG, -TINY, 13, **STANCE), ramp(10 * DEG, 0.0, 13, **STANCE)),
    Case("T23 moment", 2, 3, ramp(5 * DEG, TINY, 23, tube_force=700.0, tube_moment=T23_MOMENT + 1e-6),
         ramp(5 * DEG, TINY, 23, tube_force=700.0, tube_moment=T23_MOMENT - 1e-6)),
    # duration > 0.1 s: 22 samples below span 0.105 s; 21 span exactly 0.1 s
    Case("T23 duration", 2, 3, ramp(5 * DEG, TINY, 23, tube_force=700.0, tube_moment=40.0),
         ramp(5 * DEG, TINY, 22, tube_force=700.0, tube_moment=40.0)),
    Case("T23 velocity", 2, 3, ramp(5 * DEG, TINY, 23, tube_force=700.0, tube_moment=40.0),
         ramp(5 * DEG, 0.0, 23, tube_force=700.0, tube_moment=40.0)),
    Case("T23 angle", 2, 3, ramp(T12 - 1e-6, TINY, 23, tube_force=700.0, tube_moment=40.0),
         ramp(T12 + 1e-6, TINY, 23, tube_force=700.0, tube_moment=40.0)),
    Case("T34 force", 3, 4, ramp(10 * DEG, 0.0, 2, tube_force=T34_FORCE - 1e-6, tube_moment=0.0),
         ramp(10 * DEG, 0.0, 2, tube_force=T34_FORCE + 1e-6, tube_moment=0.0)),
    Case("T34 angle", 3, 4, ramp(T12 + 1e-9, 0.0, 2, **STANCE), ramp(T12 - 1e-9, 0.0, 2, **STANCE)),
    Case("T45 velocity", 4, 5, ramp(50 * DEG, -TINY, 2, tube_force=0.0, tube_moment=0.0),
         ramp(50 * DEG, 0.0, 2, tube_force=0.0, tube_moment=0.0)),
    Case("T51 force", 5, 1, ramp(3 * DEG, 0.0, 2, tube_force=T34_FORCE + 1e-6, tube_moment=0.0),
         ramp(3 * DEG, 0.0, 2, tube_force=T34_FORCE - 1e-6, tube_moment=0.0)),
    # the stance exit (ours): unloaded in early or mid stance for longer than stance_exit_duration (0.1 s:
    # 22 samples below span 0.105 s, 21 exactly 0.1 s); the knee flexing, so that T12 cannot fire
    *(Case(f"T{source}4 duration", source, 4, ramp(20 * DEG, TINY, 23, tube_force=T34_FORCE - 1e-6, tube_moment=0.0),
           ramp(20 * DEG, TINY, 22, tube_force=T34_FORCE - 1e-6, tube_moment=0.0)) for source in (1, 2)),
    *(Case(f"T{source}4 force", source, 4, ramp(20 * DEG, TINY, 23, tube_force=T34_FORCE - 1e-6, tube_moment=0.0),
           ramp(20 * DEG, TINY, 23, tube_force=T34_FORCE + 1e-6, tube_moment=0.0)) for source in (1, 2)),
]


def moments(values: list[float], angle: float = 10 * DEG, step: float = 0.0) -> list[dict[str, float]]:
    return [{"knee_angle": angle + k * step, "tube_force": 700.0, "tube_moment": m} for k, m in enumerate(values)]


# T34 needs the moment rate below -2 N.m/(kg.s): a drop of 2 * 75 * 0.005 = 0.75 N.m in one sample
RATE_DROP = 2.0 * MASS * H
POWERED_CASES = [
    Case("T12 moment", 1, 2, moments([0.0, 0.25 * MASS + 1e-6]), moments([0.0, 0.25 * MASS - 1e-6])),
    Case("T23 moment", 2, 3, moments([0.0, 0.75 * MASS + 1e-6]), moments([0.0, 0.75 * MASS - 1e-6])),
    Case("T34 moment", 3, 4, moments([40.0, 0.4 * MASS - 1e-6]), moments([40.0, 0.4 * MASS + 1e-6])),
    Case("T34 moment rate", 3, 4, moments([20.0, 20.0 - RATE_DROP * (1 + 1e-6)]),
         moments([20.0, 20.0 - RATE_DROP * (1 - 1e-6)])),
    Case("T45 angle", 4, 5, ramp(50 * DEG + 1e-7, -TINY, 2, tube_force=0.0, tube_moment=0.0),
         ramp(50 * DEG - 1e-7, -TINY, 2, tube_force=0.0, tube_moment=0.0)),
    Case("T45 velocity", 4, 5, ramp(60 * DEG, -TINY, 2, tube_force=0.0, tube_moment=0.0),
         ramp(60 * DEG, 0.0, 2, tube_force=0.0, tube_moment=0.0)),
    Case("T51 moment", 5, 1, moments([0.0, -0.1 * MASS - 1e-6]), moments([0.0, -0.1 * MASS + 1e-6])),
]
POWERED_UNFILTERED = {**UNFILTERED, "moment_filter_frequency": 1e6, "moment_rate_filter_frequency": 1e6}


def final_state(fmu: Path, case: Case, samples: list[dict[str, float]], parameters: dict[str, float]) -> list[int]:
    driver = FmuDriver(fmu)
    try:
        driver.initialize({"initial_state": case.source, **parameters, **samples[0]})
        states = []
        for k, sample in enumerate(samples[1:]):
            driver.set(sample)
            driver.fmu.doStep(k * H, H)
            states.append(driver.get("state"))
        return states
    finally:
        driver.close()


def check(fmu: Path, case: Case, parameters: dict[str, float]) -> None:
    fired = final_state(fmu, case, case.fires, parameters)
    held = final_state(fmu, case, case.holds, parameters)
    assert fired[-1] == case.target and all(s == case.source for s in fired[:-1]), f"{case.name}: fired too early or not"
    assert set(held) == {case.source}, f"{case.name}: transition on the non-firing side"


@pytest.mark.parametrize("case", DAMPING_CASES, ids=[c.name for c in DAMPING_CASES])
def test_damping_rule_at_threshold(damping_knee_fmu: Path, case: Case) -> None:
    check(damping_knee_fmu, case, UNFILTERED)


@pytest.mark.parametrize("case", POWERED_CASES, ids=[c.name for c in POWERED_CASES])
def test_powered_rule_at_threshold(powered_knee_fmu: Path, case: Case) -> None:
    check(powered_knee_fmu, case, POWERED_UNFILTERED)


def test_stance_exit_is_off_at_zero_duration(damping_knee_fmu: Path) -> None:
    unloaded = ramp(20 * DEG, TINY, 60, tube_force=0.0, tube_moment=0.0)
    for source in (1, 2):
        states = final_state(damping_knee_fmu, Case("off", source, source, [], []), unloaded,
                             {**UNFILTERED, "stance_exit_duration": 0.0})
        assert set(states) == {source}


def stance_command(fmu: Path, state: int, angle: float, parameters: dict[str, float]) -> tuple[int, float]:
    """The state and damping command after one sample at a fixed, loaded knee angle."""
    driver = FmuDriver(fmu)
    try:
        driver.initialize({"initial_state": state, **UNFILTERED, **parameters, "knee_angle": angle, **STANCE})
        driver.fmu.doStep(0.0, H)
        return driver.get("state"), driver.get("knee_damping_cmd")
    finally:
        driver.close()


@pytest.mark.parametrize("state", [1, 2])
def test_stance_damping_rises_with_flexion_past_the_stance_flexion_angle(damping_knee_fmu: Path, state: int) -> None:
    gain, angle, base = 400.0, 25 * DEG, 15.0
    parameters = {"stance_flexion_gain": gain, "stance_flexion_angle": angle,
                  "damping_early_stance": base, "damping_mid_stance": base}
    for knee, expected in ((angle - 1e-6, base), (angle, base), (40 * DEG, base + gain * (15 * DEG) ** 2)):
        assert stance_command(damping_knee_fmu, state, knee, parameters) == pytest.approx((state, expected), rel=1e-12)
    # off at zero gain
    assert stance_command(damping_knee_fmu, state, 40 * DEG, {**parameters, "stance_flexion_gain": 0.0}) == (state, base)


def test_thresholds_are_tunable_between_steps(damping_knee_fmu: Path) -> None:
    driver = FmuDriver(damping_knee_fmu)
    try:
        driver.initialize({"initial_state": 3, "knee_angle": 10 * DEG, "tube_force": 700.0})
        driver.set({"t34_angle": 5 * DEG})  # tuned in step-complete state: 10 deg is now above it
        driver.fmu.doStep(0.0, H)
        assert driver.get("state") == 4
    finally:
        driver.close()

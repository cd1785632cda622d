"""The plant as an FMU: validation, both interfaces under fmpy, ME against CS, FMU states, falls, errors."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from plant_helpers import JOINTS, MEPlant, cs_run, plant_fmu

DROP = {"init.mode": 0, "init.q.trunk_y": 0.95}  # 3 cm above the ground, support on: drop and settle
ANGLES = ["q.trunk_rot", "q.hip", "q.knee", "q.ankle"]


def test_fmpy_validate_is_clean() -> None:
    assert validate_fmu(str(plant_fmu())) == []
    done = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(plant_fmu())],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_both_interfaces_declared_with_state_support() -> None:
    md = read_model_description(str(plant_fmu()))
    for block in (md.modelExchange, md.coSimulation):
        assert block is not None
        assert block.canGetAndSetFMUstate and block.canSerializeFMUstate
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    names = {v.name for v in md.modelVariables}
    for port in ["knee_damping_cmd", "knee_current_cmd", "walk", "speed_cmd", "trunk_force_x_ext",
                 "trunk_force_y_ext", "knee_angle", "knee_velocity", "ankle_angle", "hip_angle", "trunk_angle",
                 "tube_force", "tube_moment", "knee_torque", "damper_torque", "actuator_torque", "ankle_torque",
                 "motor_current", "motor_velocity", "electrical_power", "hip_x", "hip_y", "heel_x", "heel_y",
                 "ball_x", "ball_y", "grf_x", "grf_y", "slip_force_x", "slip_force_y", "human_state", "fallen",
                 "energy.residual", *[f"q.{j}" for j in JOINTS], *[f"qd.{j}" for j in JOINTS]]:
        assert port in names, port


@pytest.mark.parametrize("interface", ["ModelExchange", "CoSimulation"])
def test_fmpy_simulate_runs_the_plant_alone_for_5_s(interface: str) -> None:
    result = simulate_fmu(str(plant_fmu()), fmi_type=interface, stop_time=5.0, output_interval=0.01,
                          output=["hip_y", "fallen", "energy.residual"])
    assert result["time"][-1] == pytest.approx(5.0)
    assert not result["fallen"].any()
    assert abs(result["energy.residual"]).max() < 1e-3
    done = subprocess.run([sys.executable, "-m", "fmpy", "simulate", str(plant_fmu()),
                           "--interface-type", interface, "--stop-time", "5"], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_model_exchange_and_co_simulation_agree_on_a_drop_and_settle() -> None:
    names = ANGLES + ["q.trunk_y", "grf_y"]
    me = simulate_fmu(str(plant_fmu()), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8,
                      stop_time=3.0, output_interval=0.01, start_values=DROP, output=names)
    t, cs, status = cs_run({**DROP, "cs.rel_tol": 1e-8, "cs.abs_tol": 1e-10}, 3.0, 0.01, names)
    assert status == "ok"
    assert cs["grf_y"].max() > 500  # it did land
    for name in ANGLES:
        me_on_cs = np.interp(t, me["time"], me[name])
        assert np.max(np.abs(me_on_cs - cs[name])) < 1e-3, name
    assert np.interp(3.0, me["time"], me["q.trunk_y"]) == pytest.approx(cs["q.trunk_y"][-1], abs=1e-4)


def _cs_slave(integers: dict[str, int], reals: dict[str, float], booleans: dict[str, bool]) -> tuple[Any, dict]:
    """The plant's Co-Simulation interface, initialized with these start values; and its value references."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    path = plant_fmu()
    md = read_model_description(str(path))
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier="plant", instanceName="a")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s.instantiate()
    s.setupExperiment(startTime=0)
    for setter, values in ((s.setInteger, integers), (s.setReal, reals), (s.setBoolean, booleans)):
        if values:
            setter([vr[n] for n in values], list(values.values()))
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s, vr


def _three_continuations(s: Any, run: Callable[[int, int], list], k0: int, k1: int) -> list:
    """Runs to k0, gets and serializes the FMU state, runs k0..k1 three times: on, after setting the state back,
    after restoring the serialized copy; asserts the three are bit-identical and returns the first."""
    run(0, k0)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    first = run(k0, k1)
    s.setFMUstate(state)
    again = run(k0, k1)
    restored = s.deSerializeFMUstate(blob)
    s.setFMUstate(restored)
    third = run(k0, k1)
    assert first == again == third
    s.freeFMUstate(state)
    s.freeFMUstate(restored)
    s.terminate()
    s.freeInstance()
    return first


def test_event_indicators_come_from_the_state_alone() -> None:
    """fmi2GetEventIndicators does not evaluate the plant first (model_exchange: event_indicators_from_states):
    at a set of states the indicators are the same whether they are read before an output (which evaluates
    the model) or after it, and the first two, the heel's and the ball's contact indicators, are the heel_y and
    ball_y outputs there."""
    plant = MEPlant({"init.mode": 0, "init.q.hip": 0.4, "init.q.trunk_y": 0.95})
    try:
        x0 = plant.states()
        rng = np.random.default_rng(7)
        heels = set()
        for _ in range(5):
            plant.set_states(x0 + rng.normal(0.0, 0.02, x0.shape))
            before = plant.indicators()
            heel, ball = plant.get("heel_y"), plant.get("ball_y")
            after = plant.indicators()
            assert before.tobytes() == after.tobytes()
            assert (before[0], before[1]) == (heel, ball)
            heels.add(heel)
        assert len(heels) == 5  # five different states
    finally:
        plant.free()


def test_co_simulation_fmu_state_round_trip_is_bit_identical() -> None:
    s, vr = _cs_slave({"init.mode": 0}, {"init.q.trunk_y": 0.95}, {})
    watch = [vr[n] for n in ANGLES + ["energy.residual", "tube_force"]]

    def run(k0: int, k1: int) -> list:
        rows = []
        for k in range(k0, k1):
            s.doStep(k * 0.005, 0.005)
            rows.append(s.getReal(watch))
        return rows

    _three_continuations(s, run, 20, 60)


def test_co_simulation_fmu_state_round_trip_while_walking_is_bit_identical() -> None:
    """Walking, with a damping command that steps every 7 samples: CVODE goes on across some communication
    points and restarts at others (inputs, heel strikes, contact events); every continuation from the state
    starts the same way."""
    s, vr = _cs_slave({"init.mode": 2, "knee.device": 1}, {"init.speed": 1.1, "speed_cmd": 1.1}, {"walk": True})
    watch = [vr[n] for n in ANGLES + ["q.trunk_x", "qd.knee", "energy.residual", "grf_y"]]

    def run(k0: int, k1: int) -> list:
        rows = []
        for k in range(k0, k1):
            s.setReal([vr["knee_damping_cmd"]], [0.5 + 0.2 * ((k // 7) % 3)])
            s.doStep(k * 0.005, 0.005)
            rows.append(s.getReal(watch))
        return rows

    first = _three_continuations(s, run, 150, 300)
    grf = [row[-1] for row in first]
    assert min(grf) == 0.0 and max(grf) > 500  # the residual foot lifted off and struck in the compared part


def test_a_fall_sets_fallen_and_terminates() -> None:
    no_support = {"init.mode": 0, "init.q.trunk_y": 0.93, "human.enabled": False, "human.support": 0, "knee.device": 0}
    # ME: the host is asked to terminate at the fall event (FMPy stops without recording that event)
    me = simulate_fmu(str(plant_fmu()), fmi_type="ModelExchange", stop_time=5.0, output_interval=0.01,
                      start_values=no_support, output=["fallen", "hip_y"])
    assert me["time"][-1] < 4.0 and not me["fallen"][0]
    t, out, status = cs_run(no_support, 5.0, 0.01, ["fallen", "fall_cause", "hip_y"])
    assert status == "discard" and out["fallen"][-1] and not out["fallen"][0]
    # no support: the body folds onto the flexed knee and the hip sinks through fall.hip_height first
    assert out["fall_cause"][0] == 0 and out["fall_cause"][-1] == 1 and out["hip_y"][-1] <= 0.6 + 1e-9
    assert t[-1] == pytest.approx(me["time"][-1], abs=0.02)
    for interface in ("ModelExchange", "CoSimulation"):
        goes_on = simulate_fmu(str(plant_fmu()), fmi_type=interface, stop_time=5.0, output_interval=0.01,
                               start_values={**no_support, "stop_on_fall": False}, output=["fallen"])
        assert goes_on["time"][-1] == pytest.approx(5.0) and goes_on["fallen"][-1] and not goes_on["fallen"][0]


def test_bad_calls_are_errors_not_crashes() -> None:
    plant = MEPlant({})
    try:
        with pytest.raises(FMICallException):
            plant.fmu.setReal([10_000], [1.0])
        with pytest.raises(FMICallException):
            plant.fmu.setReal([plant.vars["knee_current_cmd"].valueReference], [float("nan")])
        with pytest.raises(FMICallException):  # a fixed parameter after initialization
            plant.fmu.setInteger([plant.vars["knee.device"].valueReference], [2])
    finally:
        plant.fmu.freeInstance()
    with pytest.raises(FMICallException):  # out of its range 0..2
        MEPlant({"knee.device": 3})
    with pytest.raises(FMICallException):  # the human drives the trunk and hip: they must be forward joints
        MEPlant({"human.enabled": True, "joint.hip.mode": 2})
    with pytest.raises(FMICallException):  # standing needs the foot on the ground: no equilibrium in the air
        MEPlant({"init.mode": 1, "joint.trunk_y.mode": 1, "init.q.trunk_y": 3.0})

"""Energy audit with contact and devices, the socket springs, the initial conditions and ME FMU states."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plant_helpers import JOINTS, MEPlant, cs_run, deg

ENERGY = ["energy.residual", "energy.kinetic", "energy.potential", "energy.stored", "energy.ground_normal",
          "energy.ground_tangential", "energy.knee_dissipated", "energy.ankle_dissipated", "energy.motor_work",
          "energy.human_work", "energy.prescribed_work", "energy.external_work", "energy.socket_dissipated"]


@pytest.mark.parametrize("device,inputs", [(0, {}), (1, {"knee_damping_cmd": 5.0}), (2, {"knee_current_cmd": 2.0})],
                         ids=["none", "damper", "powered"])
def test_energy_audit_balances_through_a_drop_with_contact(device: int, inputs: dict) -> None:
    params = {"init.mode": 0, "init.q.trunk_y": 0.95, "knee.device": device, "socket.enabled": True,
              "cs.rel_tol": 1e-9, "cs.abs_tol": 1e-10}
    t, out, status = cs_run(params, 1.5, 0.005, ENERGY, inputs=lambda _t: inputs)
    assert status == "ok"
    moved = out["energy.ground_normal"][-1] + abs(out["energy.human_work"][-1]) + abs(out["energy.motor_work"][-1])
    assert out["energy.ground_normal"][-1] > 1.0  # the landing dissipated energy in the ground
    assert np.all(np.diff(out["energy.ground_normal"]) >= -1e-9)  # dissipation never decreases
    assert np.all(np.diff(out["energy.knee_dissipated"]) >= -1e-9)
    assert np.max(np.abs(out["energy.residual"])) < 1e-5 * moved
    if device == 2:
        assert abs(out["energy.motor_work"][-1]) > 1e-3


def test_socket_springs_carry_the_load() -> None:
    k = 73575.0
    t, out, status = cs_run({"init.mode": 1, "socket.enabled": True}, 2.0, 0.01,
                            ["q.socket_y", "q.socket_rot", "grf_y", "torque.socket_y", "hip_y"])
    assert status == "ok"
    below = (2.8 + 0.7) * 9.81  # calf and foot hang below the socket joints
    assert k * out["q.socket_y"][-1] == pytest.approx(out["grf_y"][-1] - below, rel=1e-3)
    assert out["torque.socket_y"][-1] == pytest.approx(-k * out["q.socket_y"][-1], rel=1e-9)
    assert np.ptp(out["hip_y"]) < 1e-4


def test_cyclic_walking_start_conditions() -> None:
    names = ["knee_angle", "ankle_angle", "trunk_angle", "hip_angle", "heel_y", "ball_y", "qd.trunk_x"]
    t, out, status = cs_run({"init.mode": 2, "init.speed": 1.1, "stop_on_fall": False}, 0.005, 0.005, names)
    assert out["knee_angle"][0] == pytest.approx(deg(6.0), rel=1e-12)
    assert out["ankle_angle"][0] == pytest.approx(0.0, abs=1e-15)
    assert out["trunk_angle"][0] == pytest.approx(deg(-4.0), rel=1e-12)
    assert out["hip_angle"][0] == pytest.approx(deg(25.0), rel=1e-12)
    assert out["heel_y"][0] == pytest.approx(0.0, abs=1e-12)  # heel on the ground, ball above
    assert out["ball_y"][0] > 0.01
    assert out["qd.trunk_x"][0] == pytest.approx(1.2 * 1.1, rel=1e-12)


def test_model_exchange_fmu_state_round_trip() -> None:
    plant = MEPlant({"init.mode": 0, "init.q.trunk_y": 0.95})
    try:
        x0 = plant.states()
        d0 = plant.derivatives()
        state = plant.fmu.getFMUstate()
        blob = plant.fmu.serializeFMUstate(state)
        x = x0.copy()
        x[:10] += 0.1
        plant.set_states(x)
        assert not np.array_equal(plant.derivatives(), d0)
        plant.fmu.setFMUstate(state)
        assert np.array_equal(plant.states(), x0) and np.array_equal(plant.derivatives(), d0)
        plant.set_states(x)
        restored = plant.fmu.deSerializeFMUstate(blob)
        plant.fmu.setFMUstate(restored)
        assert np.array_equal(plant.states(), x0) and np.array_equal(plant.derivatives(), d0)
        plant.fmu.freeFMUstate(state)
        plant.fmu.freeFMUstate(restored)
    finally:
        plant.free()


def test_a_fall_onto_the_fall_points_keeps_the_audit() -> None:
    """Without support the leg buckles and the body lands on its hip: the fall points' contact and
    friction work like the foot's and the energy books still balance."""
    params = {"init.mode": 0, "init.q.trunk_y": 0.93, "human.enabled": False, "human.support": 0, "knee.device": 0, "stop_on_fall": False,
              "cs.rel_tol": 1e-8, "cs.abs_tol": 1e-9}
    names = ["energy.residual", "energy.ground_normal", "contact.hip.normal_force", "fallen", "energy.kinetic",
             "hip_y"]
    t, out, status = cs_run(params, 5.0, 0.005, names)
    assert status == "ok" and out["fallen"][-1]
    assert out["contact.hip.normal_force"].max() > 1000  # landed on the hip point
    assert out["hip_y"][-1] < 0 and out["energy.kinetic"][-1] < 1e-6  # lies still on the ground
    assert np.max(np.abs(out["energy.residual"])) < 1e-5 * out["energy.ground_normal"][-1]

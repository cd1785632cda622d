"""Plant dynamics against an independent symbolic oracle (casadi, Lagrange's equations from Table 1),
hybrid (forward/inverse/locked) consistency, and energy conservation in free flight."""

from __future__ import annotations

import numpy as np
import pytest

from plant_helpers import JOINTS, ChainOracle, MEPlant, cs_run

N = len(JOINTS)
# no ground contact (30 m up), no devices, no human: only the chain and the torque_ext inputs act
FREE = {"init.mode": 0, "init.q.trunk_y": 30.0, "human.enabled": False, "human.support": 0, "knee.device": 0,
        "knee.end_stop.torque_half": 0.0, "ankle.stiffness": 0.0, "ankle.damping": 0.0,
        "socket.stiffness": 0.0, "socket.damping": 0.0, "socket.rot_stiffness": 0.0, "socket.rot_damping": 0.0}
ALL_FORWARD = {**FREE, "socket.enabled": True, **{f"joint.{j}.mode": 0 for j in JOINTS}}


@pytest.fixture(scope="module")
def oracle() -> ChainOracle:
    return ChainOracle()


def random_state(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    q = rng.uniform(-1.0, 1.0, N)
    q[JOINTS.index("trunk_y")] = 30.0 + rng.uniform(-1, 1)
    for j in ("socket_y", "tube_y"):
        q[JOINTS.index(j)] = rng.uniform(-0.05, 0.05)
    qd = rng.uniform(-3.0, 3.0, N)
    return q, qd


def test_forward_accelerations_match_the_symbolic_oracle(oracle: ChainOracle) -> None:
    plant = MEPlant(ALL_FORWARD)
    rng = np.random.default_rng(1)
    try:
        for _ in range(25):
            q, qd = random_state(rng)
            tau = rng.uniform(-50.0, 50.0, N)
            x = plant.states()
            x[:N], x[N:2 * N] = q, qd
            plant.set_states(x)
            plant.set({f"torque_ext.{j}": tau[k] for k, j in enumerate(JOINTS)})
            qdd = plant.derivatives()[N:2 * N]
            H, bias = oracle.mass_bias(q, qd)
            expected = np.linalg.solve(H, tau - bias)
            np.testing.assert_allclose(qdd, expected, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(expected).max()))
    finally:
        plant.free()


def test_default_modes_partitioned_dynamics_and_locked_joint_torques(oracle: ChainOracle) -> None:
    """Default configuration: trunk_rot inverse, tube joints locked, socket locked (disabled)."""
    plant = MEPlant(FREE)
    modes = {"trunk_rot": 1, "socket_y": 2, "socket_rot": 2, "tube_y": 2, "tube_rot": 2}
    fwd = [k for k, j in enumerate(JOINTS) if j not in modes]
    known = [k for k, j in enumerate(JOINTS) if j in modes]
    rng = np.random.default_rng(2)
    try:
        for _ in range(20):
            q, qd = random_state(rng)
            qdd_known = np.zeros(N)
            for k, j in enumerate(JOINTS):
                if modes.get(j) == 2:
                    q[k] = qd[k] = 0.0
            qdd_known[JOINTS.index("trunk_rot")] = rng.uniform(-5, 5)
            tau = rng.uniform(-50.0, 50.0, N)
            x = plant.states()
            x[:N], x[N:2 * N] = q, qd
            plant.set_states(x)
            plant.set({f"torque_ext.{j}": tau[k] for k, j in enumerate(JOINTS)})
            plant.set({"qdd_ref.trunk_rot": qdd_known[JOINTS.index("trunk_rot")]})
            qdd = plant.derivatives()[N:2 * N]
            H, bias = oracle.mass_bias(q, qd)
            rhs = tau[fwd] - bias[fwd] - H[np.ix_(fwd, known)] @ qdd_known[known]
            expected_f = np.linalg.solve(H[np.ix_(fwd, fwd)], rhs)
            np.testing.assert_allclose(qdd[fwd], expected_f, rtol=1e-9, atol=1e-9 * max(1, abs(expected_f).max()))
            full = qdd_known.copy()
            full[fwd] = expected_f
            tau_known = H[known] @ full + bias[known]
            got = np.array([plant.get(f"torque.{JOINTS[k]}") for k in known])
            np.testing.assert_allclose(got, tau_known, rtol=1e-9, atol=1e-8 * max(1, abs(tau_known).max()))
            assert plant.get("tube_force") == pytest.approx(-tau_known[known.index(JOINTS.index("tube_y"))], rel=1e-9)
            assert plant.get("tube_moment") == pytest.approx(-tau_known[known.index(JOINTS.index("tube_rot"))],
                                                             rel=1e-9, abs=1e-9)
    finally:
        plant.free()


def test_inverse_joints_fed_forward_accelerations_reproduce_the_torques() -> None:
    forward = MEPlant(ALL_FORWARD)
    inverse = MEPlant({**ALL_FORWARD, **{f"joint.{j}.mode": 1 for j in JOINTS}})
    rng = np.random.default_rng(3)
    try:
        for _ in range(20):
            q, qd = random_state(rng)
            tau = rng.uniform(-50.0, 50.0, N)
            for plant in (forward, inverse):
                x = plant.states()
                x[:N], x[N:2 * N] = q, qd
                plant.set_states(x)
            forward.set({f"torque_ext.{j}": tau[k] for k, j in enumerate(JOINTS)})
            qdd = forward.derivatives()[N:2 * N]
            inverse.set({f"qdd_ref.{j}": qdd[k] for k, j in enumerate(JOINTS)})
            np.testing.assert_allclose(inverse.derivatives()[N:2 * N], qdd, rtol=0, atol=0)
            got = np.array([inverse.get(f"torque.{j}") for j in JOINTS])
            np.testing.assert_allclose(got, tau, rtol=1e-9, atol=1e-8)
    finally:
        forward.free()
        inverse.free()


def test_energy_is_conserved_in_free_flight(oracle: ChainOracle) -> None:
    qd0 = {"trunk_x": 0.5, "trunk_y": 1.0, "trunk_rot": 0.8, "hip": -2.0, "knee": 3.0, "ankle": -4.0}
    q0 = {"trunk_rot": 0.1, "hip": 0.4, "knee": -0.6, "ankle": 0.2}
    params = {**FREE, "joint.trunk_rot.mode": 0, "cs.rel_tol": 1e-12, "cs.abs_tol": 1e-12,
              **{f"init.q.{j}": v for j, v in q0.items()}, **{f"init.qd.{j}": v for j, v in qd0.items()}}
    names = [f"q.{j}" for j in JOINTS] + [f"qd.{j}" for j in JOINTS] + ["energy.residual", "energy.kinetic",
                                                                        "energy.potential"]
    t, out, status = cs_run(params, 2.0, 0.01, names)
    assert status == "ok"
    q = np.array([out[f"q.{j}"] for j in JOINTS]).T
    qd = np.array([out[f"qd.{j}"] for j in JOINTS]).T
    assert np.ptp(q[:, JOINTS.index("knee")]) > 1.0  # the joints really move
    energy = np.array([oracle.total_energy(a, b) for a, b in zip(q, qd)])
    e0 = energy[0]
    assert np.max(np.abs(energy - e0)) / abs(e0) < 1e-6
    # the FMU's own audit agrees with the independent energy
    assert np.max(np.abs(out["energy.residual"])) / abs(e0) < 1e-6
    np.testing.assert_allclose(out["energy.kinetic"] + out["energy.potential"], energy, rtol=1e-9)

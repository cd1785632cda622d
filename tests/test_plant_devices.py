"""Prosthesis devices: Neo-Hookean knee end stops, powered drive train stall torque and back-EMF limit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plant_helpers import cs_run, deg

# the leg hangs 5 m up (no ground), every joint locked except the knee, which is prescribed (inverse)
HANGING = {"init.mode": 0, "human.enabled": False, "human.support": 0, "joint.trunk_x.mode": 2, "joint.trunk_y.mode": 1,
           "init.q.trunk_y": 5.0, "joint.trunk_rot.mode": 2, "joint.hip.mode": 2, "joint.ankle.mode": 2,
           "joint.knee.mode": 1}
T_HALF, T_C, D, EXT, FLX = 100.0, 0.01, deg(2.0), deg(3.0), deg(115.0)


def neo_hookean_torque(pen: np.ndarray, pen_rate: float) -> np.ndarray:
    """(2/7) T_half (f + t_c dlambda/dt f'), f = l - l^-2, l = 1 - pen/d (compression l < 1): the magnitude
    of the torque pushing out of the stop (section 5.2.1)."""
    lam = 1.0 - pen / D
    lam_rate = -pen_rate / D
    f = lam - lam ** -2
    df = 1.0 + 2.0 * lam ** -3
    return -(2.0 / 7.0) * T_HALF * (f + T_C * lam_rate * df)


@pytest.mark.parametrize("rate", [0.0, 0.05])
def test_extension_end_stop_follows_the_neo_hookean_law(rate: float) -> None:
    # knee prescribed from theta_k = 3.2 deg towards extension (q5 increasing) through 1.4 deg of the stop
    q0 = -(EXT + deg(0.2))
    if rate == 0.0:
        samples = []
        for pen in np.linspace(0.0, deg(1.4), 8):
            _, out, _ = cs_run({**HANGING, "knee.device": 0, "init.q.knee": -EXT + pen}, 0.01, 0.01, ["knee_torque"])
            samples.append((pen, out["knee_torque"][-1]))
        pen, torque = np.array(samples).T
    else:
        t, out, status = cs_run({**HANGING, "knee.device": 0, "init.q.knee": q0, "init.qd.knee": rate}, 0.5, 0.005,
                                ["knee_torque", "q.knee"])
        assert status == "ok"
        pen, torque = out["q.knee"] + EXT, out["knee_torque"]
    engaged = pen > 0
    assert engaged.sum() >= 5 and (~engaged).sum() >= 1
    np.testing.assert_allclose(torque[~engaged], 0.0, atol=1e-12)
    # extension stop pushes towards flexion: negative tau_5
    np.testing.assert_allclose(-torque[engaged], neo_hookean_torque(pen[engaged], rate), rtol=1e-9, atol=1e-9)
    if rate == 0.0:
        # T_half at half compression (1 deg)
        _, out, _ = cs_run({**HANGING, "knee.device": 0, "init.q.knee": -EXT + deg(1.0)}, 0.01, 0.01, ["knee_torque"])
        assert -out["knee_torque"][-1] == pytest.approx(T_HALF, rel=1e-9)


def test_flexion_end_stop_follows_the_neo_hookean_law() -> None:
    rate = -0.05  # q5 decreasing: flexing into the stop at 115 deg
    t, out, status = cs_run({**HANGING, "knee.device": 0, "init.q.knee": -(FLX - deg(0.2)), "init.qd.knee": rate},
                            0.5, 0.005, ["knee_torque", "q.knee", "knee_angle"])
    assert status == "ok"
    pen = out["knee_angle"] - FLX
    engaged = pen > 0
    assert engaged.sum() >= 5
    np.testing.assert_allclose(torque := out["knee_torque"][engaged], neo_hookean_torque(pen[engaged], -rate),
                               rtol=1e-9, atol=1e-9)
    assert (torque > 0).all()  # pushes towards extension (q5 increasing)
    np.testing.assert_allclose(out["knee_torque"][~engaged], 0.0, atol=1e-12)


K_TAU, R, I_MAX, U_MAX, N_GEAR = 0.0369, 0.608, 6.4, 24.0, 100.0
POWERED_LOCKED = {**HANGING, "joint.knee.mode": 2, "knee.device": 2}


def test_powered_stall_torque_with_saturated_current() -> None:
    """Knee locked, current command far above I_max: the actuator holds k_tau I_max n less friction."""
    names = ["actuator_torque", "motor_current", "motor_velocity", "knee_torque"]
    for command, sign in ((20.0, -1.0), (-20.0, 1.0)):  # flexion torque is negative tau_5
        t, out, status = cs_run({**POWERED_LOCKED, "knee_current_cmd": command}, 15.0, 0.01, names,
                                inputs=lambda _t: {"knee_current_cmd": command})
        assert status == "ok"
        assert out["motor_current"][-1] == pytest.approx(-sign * I_MAX, rel=1e-9)
        assert abs(out["motor_velocity"][-1]) < 1e-3
        ideal = K_TAU * I_MAX * N_GEAR  # 23.6 N m
        friction = N_GEAR * 0.023 + (1 / 0.8 - 1) * ideal  # stiction and the load-dependent gear loss
        stall = sign * out["actuator_torque"][-1]
        assert ideal - friction <= stall <= ideal * (1 + 1e-6)
        assert stall == pytest.approx(ideal, rel=0.2)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_back_emf_limits_the_current_at_speed(direction: float) -> None:
    """The knee driven at 6 rad/s in the commanded direction: the rotor turns at 600 rad/s and the supply
    voltage leaves (U_max - k_tau w)/R ~ 3.1 A of the commanded 6.4 A."""
    speed = 6.0 * direction  # d(theta_k)/dt
    params = {**HANGING, "knee.device": 2, "init.q.knee": 0.0, "init.qd.knee": -speed}
    names = ["motor_current", "motor_velocity", "motor_voltage", "knee_velocity", "electrical_power"]
    t, out, status = cs_run(params, 1.0, 0.01, names, inputs=lambda _t: {"knee_current_cmd": direction * I_MAX})
    assert status == "ok"
    w = out["motor_velocity"][-1]
    assert w == pytest.approx(N_GEAR * speed, rel=1e-3)  # rotor follows the knee (flexion positive)
    assert out["knee_velocity"][-1] == pytest.approx(speed, rel=1e-12)
    limit = (U_MAX - K_TAU * abs(w)) / R
    assert 0 < limit < I_MAX
    assert abs(out["motor_current"][-1]) == pytest.approx(limit, rel=1e-9)
    assert math.copysign(1, out["motor_current"][-1]) == direction
    assert abs(out["motor_voltage"][-1]) == pytest.approx(U_MAX, rel=1e-9)
    # at low speed the full current is available
    t, out, _ = cs_run({**params, "init.qd.knee": -0.5 * direction}, 0.5, 0.01, names,
                       inputs=lambda _t: {"knee_current_cmd": direction * I_MAX})
    assert abs(out["motor_current"][-1]) == pytest.approx(I_MAX, rel=1e-12)


def test_gear_friction_depends_on_the_drive_direction() -> None:
    """Constant flexion current, knee prescribed at 1 rad/s: driven forward (the motor moves the knee in
    its torque's direction) the joint gets eta n (k_tau I - C - b w); driven backward it gets
    n (k_tau I + C + b w) / eta (friction on the motor side, load-dependent through the efficiency)."""
    current, speed, eta, coulomb, viscous = 3.0, 1.0, 0.8, 0.02237, 1.206e-5
    w = N_GEAR * speed
    results = {}
    for label, direction in (("forward", 1.0), ("backward", -1.0)):
        params = {**HANGING, "knee.device": 2, "init.q.knee": 0.0, "init.qd.knee": -direction * speed}
        _, out, status = cs_run(params, 0.6, 0.01, ["actuator_torque", "motor_velocity"],
                                inputs=lambda _t: {"knee_current_cmd": current})
        assert status == "ok"
        assert out["motor_velocity"][-1] == pytest.approx(direction * w, rel=1e-3)
        results[label] = -out["actuator_torque"][-1]  # flexion torque on the joint
    assert results["forward"] == pytest.approx(eta * N_GEAR * (K_TAU * current - coulomb - viscous * w), rel=2e-3)
    assert results["backward"] == pytest.approx(N_GEAR * (K_TAU * current + coulomb + viscous * w) / eta, rel=2e-3)

"""The human controller in the plant, in closed loop with damping_knee.fmu through the orchestrator.

Gait quantities are measured here from the recorded signals (heel strikes from the residual ground
force, speed from the hip travel), or by the orchestrator's metrics module; the bands are the
reduced-order paper's (sections 5.2.2 and 5.2.3).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import product_fmu
from orchestrator.recorder import read_csv
from orchestrator.runner import run_scenario

STRIKE_FORCE = 36.8  # N: 0.05 body weights


def walk_scenario(tmp_path: Path, name: str, speed: float, stop_time: float, *, stop_at: float | None = None,
                  interface: str = "model_exchange", parameters: dict[str, float] | None = None) -> Path:
    walk = [{"at": 0.0, "value": False}, {"at": 1.0, "value": True}]
    if stop_at is not None:
        walk.append({"at": stop_at, "value": False})
    data = {
        "name": name,
        "plant": {"fmu": str(product_fmu("plant")), "interface": interface, "relative_tolerance": 1e-6,
                  "parameters": {"knee.device": 1, "init.mode": 1, **(parameters or {})}},
        "controllers": {"knee": {"fmu": str(product_fmu("damping_knee"))}},
        "sensors": {"knee_angle": [{"type": "quantize", "counts_per_rev": 4096}]},
        "intent": {"walk": walk, "speed_cmd": [{"at": 0.0, "value": speed}]},
        "stop_time": stop_time, "seed": 1, "report": False,
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def run(path: Path, out: Path) -> tuple[dict, dict[str, np.ndarray]]:
    summary = run_scenario(path, out, progress=False)
    return summary, read_csv(out / "result.csv")


def heel_strikes(data: dict[str, np.ndarray]) -> np.ndarray:
    """Times where the residual foot's ground force rises through 0.05 body weights after a swing."""
    loaded = data["grf_y"] > STRIKE_FORCE
    time = data["time"]
    strikes, last_off = [], -np.inf
    for i in range(1, len(time)):
        if loaded[i - 1] and not loaded[i]:
            last_off = time[i]
        if loaded[i] and not loaded[i - 1] and time[i] - last_off > 0.15:
            strikes.append(time[i])
    return np.array(strikes)


def stride_speeds(data: dict[str, np.ndarray], strikes: np.ndarray) -> np.ndarray:
    """Each stride's speed (hip travel over time) between consecutive heel strikes."""
    hip = np.interp(strikes, data["time"], data["hip_x"])
    return np.diff(hip) / np.diff(strikes)


def stride_speed_after(data: dict[str, np.ndarray], strikes: np.ndarray, skip: int) -> float:
    """Mean speed (hip travel over time) from the skip-th heel strike to the last."""
    t0, t1 = strikes[skip], strikes[-1]
    x0, x1 = np.interp([t0, t1], data["time"], data["hip_x"])
    return float((x1 - x0) / (t1 - t0))


@pytest.fixture(scope="module")
def walk_1_1(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict[str, np.ndarray]]:
    tmp = tmp_path_factory.mktemp("walk11")
    return run(walk_scenario(tmp, "walk11", 1.1, 31.0), tmp / "out")


def test_walking_at_1_1_tracks_the_intended_speed(walk_1_1: tuple[dict, dict[str, np.ndarray]]) -> None:
    summary, data = walk_1_1
    assert summary["status"] == "completed", summary["reason"]
    strikes = heel_strikes(data)
    assert len(strikes) >= 12
    speed = stride_speed_after(data, strikes, skip=5)
    assert speed == pytest.approx(1.1, rel=0.05)


def test_gait_at_1_1_is_in_the_paper_bands(walk_1_1: tuple[dict, dict[str, np.ndarray]]) -> None:
    summary, _ = walk_1_1
    m = summary["metrics"]["1.10"]
    assert m["strides"] >= 8
    assert abs(m["stance_fraction_residual"] - 0.53) <= 0.05
    assert abs(m["stance_fraction_intact"] - 0.57) <= 0.05
    assert 50.0 <= m["knee_flexion_peak_swing_deg"] <= 70.0
    assert m["knee_flexion_peak_stance_deg"] <= 20.0
    assert abs(m["hip_height_peak_residual_stance_mm"] - 902.0) <= 10.0
    assert abs(m["hip_height_peak_intact_stance_mm"] - 900.0) <= 10.0
    assert 0.7 <= m["knee_torque_peak_Nm_per_kg"] <= 1.3
    assert 1.0 <= m["ankle_torque_peak_Nm_per_kg"] <= 2.0


def test_residual_ground_force_has_the_double_hump(walk_1_1: tuple[dict, dict[str, np.ndarray]]) -> None:
    _, data = walk_1_1
    strikes = heel_strikes(data)
    humps = 0
    for t0, t1 in zip(strikes[5:-1], strikes[6:]):
        window = (data["time"] >= t0) & (data["time"] < t1) & (data["grf_y"] > STRIKE_FORCE)
        force = data["grf_y"][window]
        force = force[: np.argmax(force < STRIKE_FORCE)] if np.any(force < STRIKE_FORCE) else force
        half = len(force) // 2
        first, second = force[:half].max(), force[half:].max()
        valley = force[np.argmax(force[:half]): half + np.argmax(force[half:])].min()
        humps += valley < 0.95 * min(first, second)
    assert humps >= 4  # in (nearly) every steady stance: loading peak, mid-stance valley, push-off peak


ALLOWED = {  # human_state transitions of Fig. 3 (0 Stand; 100 + 10 residual + intact)
    (0, 111),
    (111, 112), (112, 122), (112, 124), (111, 121),  # start step: intact touches down, residual strikes
    (122, 124), (124, 121), (121, 122), (122, 121),  # cycle: DoSupport at strike, lift-off, touchdown
    (124, 134), (122, 134), (121, 131), (112, 134), (134, 131), (131, 132), (132, 131), (132, 134),
    (134, 0), (131, 0), (132, 0),  # stop step ends at the residual strike
    (112, 121), (121, 124),  # a residual strike while the intact leg swings; touchdown into double support
}


def transitions(states: np.ndarray) -> list[tuple[int, int]]:
    changes = np.nonzero(np.diff(states) != 0)[0]
    return [(int(states[i]), int(states[i + 1])) for i in changes]


def test_walk_and_stop_follow_the_state_machine_and_end_standing_still(tmp_path: Path) -> None:
    summary, data = run(walk_scenario(tmp_path, "stop", 1.1, 16.0, stop_at=8.0), tmp_path / "out")
    assert summary["status"] == "completed", summary["reason"]
    seen = transitions(data["human_state"])
    illegal = [pair for pair in seen if pair not in ALLOWED]
    assert illegal == []
    visited = {int(s) for s in data["human_state"]}
    assert {0, 111, 121, 122, 124}.issubset(visited) and visited & {131, 132, 134}
    assert seen[0] == (0, 111) and seen[-1][1] == 0
    # at rest and standing at the end
    end = data["time"] > 14.0
    assert np.all(data["human_state"][end] == 0)
    assert np.max(np.abs(data["qd.trunk_x"][end])) < 0.01
    assert np.max(np.abs(data["qd.trunk_y"][end])) < 0.01
    assert np.all(data["hip_y"][end] > 0.88)
    assert np.all(data["contact.heel.normal_force"][end] + data["contact.ball.normal_force"][end] > 100.0)


@pytest.mark.parametrize("slow_down", [True, False])
def test_a_stop_from_1_4_slows_down_first_and_ends_standing(tmp_path: Path, slow_down: bool) -> None:
    """Walk ends at 1.4 m/s: strides at human.stop.slow_speed until one is no faster than human.stop.max_speed
    (1.1 m/s), then the stop step. The stop step straight from 1.4 m/s (max_speed 0) falls."""
    stop_at = 16.0
    parameters = {} if slow_down else {"human.stop.max_speed": 0.0}
    summary, data = run(walk_scenario(tmp_path, "stop14", 1.4, 26.0, stop_at=stop_at, parameters=parameters),
                        tmp_path / "out")
    if not slow_down:
        assert summary["status"] == "fell"
        return
    assert summary["status"] == "completed", summary["reason"]
    time, states = data["time"], data["human_state"]
    stop_step = time[np.argmax((time > stop_at) & np.isin(states, (131, 132, 134)))]
    strikes = heel_strikes(data)
    slowing = strikes[(strikes > stop_at) & (strikes < stop_step - 0.05)]
    assert len(slowing) >= 1  # at least one stride of slowing down before the stop step
    last = strikes[strikes < stop_step + 0.05][-2:]  # the stride that ended where the stop step began
    assert stride_speeds(data, last)[0] <= 1.15
    end = time > 24.0
    assert np.all(states[end] == 0)
    assert np.max(np.abs(data["qd.trunk_x"][end])) < 0.02 and np.all(data["hip_y"][end] > 0.88)


@pytest.mark.parametrize("accelerate_once", [True, False])
def test_a_speed_up_to_1_4_adds_its_energy_once(tmp_path: Path, accelerate_once: bool) -> None:
    """A ramp 1.1 -> 1.4 m/s over 5-8 s. With human.thrust.accelerate_once the accelerate force alone supplies
    the rise: K_thrust climbs by less than a tenth, no stride is more than 5 % faster than 1.4 m/s, and the walker
    holds 1.4 m/s. With the paper's eq. 2 against the new target the rise goes into K_thrust as well: K_thrust climbs
    by a quarter and a stride overshoots 1.4 m/s by more than a tenth."""
    path = walk_scenario(tmp_path, "speed_up", 1.1, 25.0,
                         parameters={"human.thrust.accelerate_once": accelerate_once})
    data = yaml.safe_load(path.read_text())
    data["intent"]["speed_cmd"].append({"ramp": [5.0, 8.0], "value": 1.4})
    path.write_text(yaml.safe_dump(data))
    summary, result = run(path, tmp_path / "out")
    time, k_thrust = result["time"], result["k_thrust"]
    at_start = float(np.interp(5.0, time, k_thrust))
    during = k_thrust[(time > 5.0) & (time < 12.0)]
    assert summary["status"] == "completed", summary["reason"]
    strikes = heel_strikes(result)
    fastest = float(np.max(stride_speeds(result, strikes)))
    if accelerate_once:
        assert np.max(during) <= 1.1 * at_start
        assert fastest <= 1.05 * 1.4
        assert stride_speed_after(result, strikes[strikes > 8.0], skip=5) == pytest.approx(1.4, rel=0.05)
    else:
        assert np.max(during) >= 1.25 * at_start
        assert fastest >= 1.1 * 1.4


@pytest.mark.parametrize("speed, strides", [(0.8, 18), (1.4, 25)])
def test_steady_walking_for_30_s(tmp_path: Path, speed: float, strides: int) -> None:
    summary, data = run(walk_scenario(tmp_path, f"walk{speed}", speed, 31.0), tmp_path / "out")
    assert summary["status"] == "completed", summary["reason"]
    strikes = heel_strikes(data)
    assert len(strikes) >= strides
    assert stride_speed_after(data, strikes, skip=5) == pytest.approx(speed, rel=0.05)


def test_a_start_below_0_9_takes_its_first_strides_at_0_9(tmp_path: Path) -> None:
    """A start from standing at 0.8 m/s: the intended speed is human.start.min_speed (0.9 m/s) for the first
    human.start.strides residual strides, then speed_cmd; without the rule the first swing stubs the toe and falls."""
    summary, data = run(walk_scenario(tmp_path, "start08", 0.8, 12.0), tmp_path / "out")
    assert summary["status"] == "completed", summary["reason"]
    time, target = data["time"], data["speed_target"]
    assert np.max(target[(time > 1.0) & (time < 5.0)]) == pytest.approx(0.9, abs=1e-9)
    assert np.all(np.abs(target[time > 9.0] - 0.8) < 1e-9)
    strikes = heel_strikes(data)
    assert stride_speed_after(data, strikes[strikes > 6.0], skip=1) == pytest.approx(0.8, rel=0.05)
    summary, _ = run(walk_scenario(tmp_path, "start08_off", 0.8, 12.0, parameters={"human.start.min_speed": 0.0}),
                     tmp_path / "out_off")
    assert summary["status"] == "fell"


def test_intact_touchdown_happens_where_its_indicator_crosses_zero(walk_1_1: tuple[dict, dict[str, np.ndarray]]) -> None:
    """The SLIP touches down when the trunk height reaches l_p0 cos(alpha_p) (or when the 0.2 s guard after
    lift-off ends, the trunk already lower). At the root of that event indicator the state handed to the event
    update has the height exactly on the threshold: the transition must fire there, not at the next event."""
    from fmpy import read_model_description

    start = {v.name: float(v.start) for v in read_model_description(str(product_fmu("plant"))).modelVariables
             if v.name in ("human.leg_length", "human.attack_angle", "human.min_state_time")}
    height = start["human.leg_length"] * np.cos(start["human.attack_angle"])
    _, data = walk_1_1
    time, intact, trunk_y = data["time"], data["human_state"].astype(int) % 10, data["q.trunk_y"]
    lift_offs = time[1:][(intact[1:] == 1) & (intact[:-1] != 1)]
    touchdowns = np.nonzero((intact[1:] == 2) & (intact[:-1] == 1))[0] + 1
    checked = 0
    for i in touchdowns:
        if time[i] < 2.0:  # the first step of the start
            continue
        since = time[i] - lift_offs[lift_offs < time[i]][-1]
        if abs(since - start["human.min_state_time"]) < 1e-6:  # the guard ended below the threshold
            assert trunk_y[i] < height
        else:
            assert abs(trunk_y[i] - height) < 1e-6, (time[i], trunk_y[i] - height)
            checked += 1
    assert checked >= 10


def test_the_40_s_trial_completes_tracks_each_speed_and_ends_standing(tmp_path: Path) -> None:
    """scenarios/walk_40s_damping.yaml as shipped: steps and ramps 1.1 -> 1.4 -> 0.8, stop at 40 s."""
    from conftest import ROOT

    product_fmu("plant"), product_fmu("damping_knee")
    summary, data = run(ROOT / "scenarios" / "walk_40s_damping.yaml", tmp_path / "out")
    assert summary["status"] == "completed", summary["reason"]
    for key, metrics in summary["metrics"].items():  # steady strides at each constant intended speed
        assert metrics["mean_speed_mps"] == pytest.approx(float(key), rel=0.05), key
    assert {"1.10", "1.40", "0.80"} <= set(summary["metrics"])
    # after 5 strides at a constant intended speed (1.1 m/s from 1 s, 1.4 m/s from 15 s, 0.8 m/s from 30 s)
    strikes = heel_strikes(data)
    for speed, start, end in ((1.1, 1.0, 10.0), (1.4, 15.0, 24.0), (0.8, 30.0, 40.0)):
        held = strikes[(strikes > start) & (strikes <= end)]
        assert len(held) >= 7, speed
        assert stride_speed_after(data, held, skip=5) == pytest.approx(speed, rel=0.05), speed
    end = data["time"] > 44.0  # stopped at the residual heel strike after 40 s, still settling
    assert np.all(data["human_state"][end] == 0)
    assert np.max(np.abs(data["qd.trunk_x"][end])) < 0.2 and np.all(data["hip_y"][end] > 0.88)


def test_model_exchange_and_co_simulation_walk_alike(tmp_path: Path) -> None:
    results = {}
    for interface in ("model_exchange", "co_simulation"):
        summary, data = run(walk_scenario(tmp_path, interface, 1.1, 9.0, interface=interface), tmp_path / interface)
        assert summary["status"] == "completed", summary["reason"]
        strikes = heel_strikes(data)
        results[interface] = (len(strikes), stride_speed_after(data, strikes, skip=2))
    (n_me, v_me), (n_cs, v_cs) = results["model_exchange"], results["co_simulation"]
    assert abs(n_me - n_cs) <= 1
    assert v_cs == pytest.approx(v_me, rel=0.02)


def test_walking_summary_reports_step_to_step_outputs(walk_1_1: tuple[dict, dict[str, np.ndarray]]) -> None:
    _, data = walk_1_1
    late = data["time"] > 10.0
    # v_cyc, stride length/time and the cycle-time estimate are consistent with each other and the speed
    assert np.allclose(data["stride_length"][late] / data["stride_time"][late], 1.1, rtol=0.05)
    assert np.allclose(data["cycle_time_estimate"][late], data["stride_length"][late] / 1.1, rtol=0.05)
    assert np.allclose(data["v_cyc"][late], 1.1, rtol=0.06)
    assert np.all(data["k_thrust"][late] > 0.0)
    json.dumps(float(data["k_thrust"][-1]))


@pytest.mark.parametrize("interface", ["model_exchange", "co_simulation"])
def test_a_stalled_walk_is_a_fall_with_its_cause(tmp_path: Path, interface: str) -> None:
    # the start step takes about one cycle (1.2 s at 1.1 m/s): with human.stall_time 0.5 s the first residual
    # heel strike comes too late, so the walk counts as stalled 0.5 s after the start; with 0 (off) it walks on
    path = walk_scenario(tmp_path, "stall", 1.1, 4.0, interface=interface)
    data = yaml.safe_load(path.read_text())
    data["plant"]["parameters"]["human.stall_time"] = 0.5
    data["record"] = ["fallen", "fall_cause", "hip_y", "human_state"]
    path.write_text(yaml.safe_dump(data))
    summary, d = run(path, tmp_path / "stall")
    assert summary["status"] == "fell" and "walking stalled" in summary["reason"], summary["reason"]
    assert summary["fall_time"] == pytest.approx(1.5, abs=1e-6)
    assert d["fall_cause"][-1] == 3 and d["hip_y"][-1] > 0.8  # upright: no height criterion fired
    data["plant"]["parameters"]["human.stall_time"] = 0.0
    path.write_text(yaml.safe_dump(data))
    summary, d = run(path, tmp_path / "no_stall")
    assert summary["status"] == "completed" and d["fall_cause"].max() == 0


# knee-flexing torque pulses (N.m on q_knee, flexion negative; start, end in s) in the swing before the heel strike
# at 5.71 s: the heel strikes on a flexed knee, which without the recovery rules does not extend in time
STUMBLES = [(-9.0, 5.54, 5.72), (-16.0, 5.58, 5.72)]
RECOVERY_OFF = {"stance_exit_duration": 0.0, "stance_flexion_gain": 0.0}


def stumble_outcome(tmp_path: Path, pulse: tuple[float, float, float], knee: dict[str, float]) -> str:
    torque, start, end = pulse
    path = walk_scenario(tmp_path, "stumble", 1.1, 12.0)
    data = yaml.safe_load(path.read_text())
    data["intent"]["torque_ext.knee"] = [{"at": 0.0, "value": 0.0}, {"at": start, "value": torque},
                                         {"at": end, "value": 0.0}]
    data["controllers"]["knee"]["parameters"] = knee
    data["record"] = ["fallen", "knee_angle"]
    path.write_text(yaml.safe_dump(data))
    summary, _ = run(path, tmp_path / f"stumble_{torque:g}_{len(knee)}")
    return summary["status"]


def test_damping_knee_recovery_rules_recover_a_stumble_that_falls_without_them(tmp_path: Path) -> None:
    with_rules = [stumble_outcome(tmp_path, pulse, {}) for pulse in STUMBLES]
    without = [stumble_outcome(tmp_path, pulse, RECOVERY_OFF) for pulse in STUMBLES]
    assert with_rules == ["completed"] * len(STUMBLES), with_rules
    assert "fell" in without, without  # the pulses are strong enough to matter


# The human controller's continuous states, last in the state vector: the eq. 1 filters, the values it carries
# from stride to stride (held: derivative 0) and its two floor points relative to the trunk (derivative
# -qd.trunk_x). States, so that fmi2SetContinuousStates (a Poincare map's perturbation) sets all the flow depends on.
HUMAN_STATES = ["human.trunk_ref", "human.trunk_ref_rate", "human.hip_ref", "human.hip_ref_rate", "human.thrust_gain",
                "human.stride_estimate", "human.accelerate_force", "human.intact_foot_offset", "human.strike_offset"]
HELD = ["human.thrust_gain", "human.stride_estimate", "human.accelerate_force"]
FLOOR = ["human.intact_foot_offset", "human.strike_offset"]


def test_the_per_stride_values_are_continuous_states_that_act_on_the_flow() -> None:
    """At the cyclic walking start (intact leg in double support): the states in order, their start values and
    derivatives, and a perturbation through fmi2SetContinuousStates that the right-hand side sees."""
    from plant_helpers import MEPlant

    plant = MEPlant({"init.mode": 2, "knee.device": 1})
    try:
        names = [d.variable.derivative.name for d in plant.md.derivatives]
        assert names[-len(HUMAN_STATES):] == HUMAN_STATES
        at = {n: names.index(n) for n in names}
        x, dx = plant.states(), plant.derivatives()
        assert x[at["human.thrust_gain"]] == 50.0 and x[at["human.stride_estimate"]] == 1.33  # the parameters' starts
        assert x[at["human.accelerate_force"]] == 0.0
        assert all(dx[at[n]] == 0.0 for n in HELD)
        assert all(dx[at[n]] == -x[at["qd.trunk_x"]] for n in FLOOR)
        # the absolute positions are the trunk's x plus the offsets: the intact foot trails, the heel has struck
        assert plant.get("slip_foot_x") == x[at["q.trunk_x"]] + x[at["human.intact_foot_offset"]] < x[at["q.trunk_x"]]
        assert plant.get("heel_x") - plant.get("q.trunk_x") == pytest.approx(x[at["human.strike_offset"]], abs=1e-15)
        assert plant.get("k_thrust") == x[at["human.thrust_gain"]]
        assert plant.get("cycle_time_estimate") == pytest.approx(1.33 / 1.1, rel=1e-15)  # x_cyc / v

        def perturbed(name: str, delta: float) -> np.ndarray:
            plant.set_states(x + delta * np.eye(len(x))[at[name]])
            try:
                return plant.derivatives()
            finally:
                plant.set_states(x)

        # the thrust (and the accelerate force) push the trunk forward: F_x = K_thrust v^2 + F_acc, 12.1 N more
        # on about 75 kg
        d_gain, d_force = perturbed("human.thrust_gain", 10.0), perturbed("human.accelerate_force", 12.1)
        assert d_gain[at["qd.trunk_x"]] > dx[at["qd.trunk_x"]] + 0.1
        np.testing.assert_allclose(d_force[at["qd.trunk_x"]], d_gain[at["qd.trunk_x"]], rtol=1e-12)  # 10 * 1.1^2 N
        # the stride estimate sets the cycle time, and with it the filter's delay
        d_stride = perturbed("human.stride_estimate", 0.1)
        assert d_stride[at["human.hip_ref_rate"]] != dx[at["human.hip_ref_rate"]]
        plant.set_states(x + 0.1 * np.eye(len(x))[at["human.stride_estimate"]])
        assert plant.get("cycle_time_estimate") == pytest.approx(1.43 / 1.1, rel=1e-15)
        plant.set_states(x)
        # the intact foot moved under the hip compresses the SLIP: it pushes the trunk up
        d_foot = perturbed("human.intact_foot_offset", 0.1)
        assert d_foot[at["qd.trunk_y"]] > dx[at["qd.trunk_y"]] + 1.0
        # the last strike's place acts only at the next strike (the stride length)
        d_strike = perturbed("human.strike_offset", 0.1)
        np.testing.assert_array_equal(d_strike, dx)
    finally:
        plant.free()


def strikes_and_touchdowns(data: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Rows where the residual heel strike (human_state becomes 124) and the intact touchdown (intact 2) are first
    seen (in Model Exchange the event's own row, after its update)."""
    state = data["human_state"].astype(int)
    strikes = np.nonzero((state[1:] == 124) & (state[:-1] != 124))[0] + 1
    touchdowns = np.nonzero((state[1:] % 10 == 2) & (state[:-1] % 10 == 1))[0] + 1
    return strikes, touchdowns


@pytest.mark.parametrize("interface", ["model_exchange", "co_simulation"])
def test_the_per_stride_states_are_held_between_their_events_and_reset_at_them(tmp_path: Path,
                                                                               interface: str) -> None:
    summary, data = run(walk_scenario(tmp_path, interface, 1.1, 10.0, interface=interface), tmp_path / "out")
    assert summary["status"] == "completed", summary["reason"]
    strikes, touchdowns = strikes_and_touchdowns(data)
    assert len(strikes) >= 6 and len(touchdowns) >= 6
    x = data["q.trunk_x"]
    for a, b in zip(strikes[:-1], strikes[1:]):
        for name in HELD:  # integrated with derivative 0 (Co-Simulation: not integrated): bit-exact
            assert np.ptp(data[name][a:b]) == 0.0, (name, data["time"][a])
        # the last strike's x stays where the heel struck: the trunk's x plus the offset, to rounding
        assert np.ptp(x[a:b] + data["human.strike_offset"][a:b]) < 1e-9
    # reset at each strike: the stride is the heel's travel between strikes; K_thrust and x_cyc adapt
    heel = x[strikes] + data["human.strike_offset"][strikes]
    np.testing.assert_allclose(data["stride_length"][strikes[1:]], np.diff(heel), rtol=0, atol=1e-9)
    if interface == "model_exchange":  # the strike's own row: the heel there
        np.testing.assert_allclose(heel, data["heel_x"][strikes], rtol=0, atol=1e-12)
    assert np.all(np.diff(data["human.thrust_gain"][strikes]) != 0.0)
    assert np.all(np.diff(data["human.stride_estimate"][strikes]) != 0.0)
    # x_cyc = x_cyc + 0.3 (stride - x_cyc) at each strike from the second on (the first follows the start step)
    before, after = data["human.stride_estimate"][strikes[1:-1]], data["human.stride_estimate"][strikes[2:]]
    np.testing.assert_allclose(after, before + 0.3 * (data["stride_length"][strikes[2:]] - before), rtol=1e-12)
    assert np.all(data["human.accelerate_force"] == 0.0)  # a constant intended speed
    for a, b in zip(touchdowns[:-1], touchdowns[1:]):
        # the intact foot stays where it touched down
        assert np.ptp(data["slip_foot_x"][a:b]) < 1e-9
        np.testing.assert_allclose(data["slip_foot_x"][a:b], x[a:b] + data["human.intact_foot_offset"][a:b],
                                   rtol=0, atol=1e-12)
    if interface == "model_exchange":  # at the touchdown l_p0 sin(alpha_p) ahead of the hip (y = l_p0 cos(alpha_p))
        np.testing.assert_allclose(data["human.intact_foot_offset"][touchdowns], 0.92 * np.sin(np.radians(20.6)),
                                   rtol=1e-6)
    np.testing.assert_array_equal(data["k_thrust"], data["human.thrust_gain"])
    late = data["time"] > strikes_time(data, strikes, 4)
    np.testing.assert_allclose(data["cycle_time_estimate"][late], data["human.stride_estimate"][late] / 1.1,
                               rtol=1e-15)


def strikes_time(data: dict[str, np.ndarray], strikes: np.ndarray, k: int) -> float:
    return float(data["time"][strikes[k]])

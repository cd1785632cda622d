"""The biped plant (fmus/biped.fmu) against independent oracles: the dynamics against Newton's law projected on
the masses (tests/biped_oracle.py), energy without control, angular momentum through the impact, the relabelling,
the guard, the subjects' defaults, bad input, and the two interfaces against each other."""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from biped_oracle import Biped
from conftest import ROOT, product_fmu
from fmu_driver import FmuDriver

sys.path.insert(0, str(ROOT / "fmu_common"))
from build_fmu import CFLAGS  # noqa: E402

STATES = ["q0", "q_stk", "q_hip", "q_swk", "qd0", "qd_stk", "qd_hip", "qd_swk"]  # q, qd: what the oracles see
# the FMU's continuous states: q, qd and the phase origin (hip x relative to the stance foot at the step's start;
# derivative 0, reset at each impact), a state so that fmi2SetContinuousStates sets everything the flow depends on
CONTINUOUS_STATES = [*STATES, "phase_origin"]
SUBJECTS = yaml.safe_load((ROOT / "plant_src" / "biped" / "subjects.yaml").read_text())


@pytest.fixture(scope="module")
def biped_fmu() -> Path:
    return product_fmu("biped")


def oracle(subject: int = 1) -> Biped:
    s = SUBJECTS["subjects"][subject]
    return Biped(s["hip_mass"], s["thigh_mass"], s["calf_mass"], s["thigh_length"], s["calf_length"])


def model_exchange(fmu: Path, values: dict) -> FmuDriver:
    driver = FmuDriver(fmu, "ModelExchange")
    driver.initialize(values)
    while driver.fmu.newDiscreteStates()[0]:
        pass
    driver.fmu.enterContinuousTimeMode()
    return driver


def derivatives(driver: FmuDriver, x: np.ndarray) -> np.ndarray:
    state = np.ascontiguousarray(x, dtype=float)
    driver.fmu.setContinuousStates(state.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), len(state))
    out = np.zeros(len(state))
    driver.fmu.getDerivatives(out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), len(out))
    return out


def test_generated_code_is_current() -> None:
    done = subprocess.run([sys.executable, str(ROOT / "plant_src" / "biped" / "derive.py"), "--check"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_defaults_are_subject_1(biped_fmu: Path) -> None:
    table = {v["name"]: v for v in yaml.safe_load((ROOT / "plant_src" / "biped" / "model.yaml").read_text())["variables"]}
    body = SUBJECTS["subjects"][1]
    for name in ("hip_mass", "thigh_mass", "calf_mass", "thigh_length", "calf_length"):
        assert table[name]["start"] == body[name], name
    functions = SUBJECTS["functions"][1]
    for function, coefficients in functions.items():
        for k, value in enumerate(coefficients):
            assert table[f"human.{function}.a{k + 1}"]["start"] == value, (function, k)
    for name, value in zip(STATES, SUBJECTS["fixed_points"]["H1"]):  # the healthy model is the default
        assert table[name]["start"] == value, name


def test_fmu_validates(biped_fmu: Path) -> None:
    assert validate_fmu(str(biped_fmu)) == []


@pytest.mark.parametrize("subject", [1, 3])
def test_dynamics_match_newtons_law(biped_fmu: Path, subject: int) -> None:
    """Passive dynamics plus a knee torque on the prosthetic knee (q_swk in HU) at random states."""
    rng = np.random.default_rng(7)
    model = oracle(subject)
    driver = model_exchange(biped_fmu, {"subject": subject, "human.enabled": False, "prosthesis.enabled": True,
                                        "stop_on_fall": False, "fall.step_timeout": 0.0})
    try:
        for _ in range(50):
            q = np.array([rng.uniform(-0.7, 0.7), rng.uniform(-1.2, 0.2), rng.uniform(-4.2, -2.0),
                          rng.uniform(-1.2, 0.2)])
            qd = rng.uniform(-6.0, 6.0, 4)
            torque = rng.uniform(-50.0, 50.0)
            driver.set({"knee_torque_cmd": torque})
            dx = derivatives(driver, np.concatenate([q, qd, [rng.uniform(-0.5, 0.5)]]))  # the 9th: phase origin
            expected = model.accelerations(q, qd, np.array([0.0, 0.0, 0.0, torque]))
            np.testing.assert_allclose(dx[:4], qd, rtol=0, atol=0)
            np.testing.assert_allclose(dx[4:8], expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
            assert dx[8] == 0.0
    finally:
        driver.close()


def test_phase_origin_is_the_ninth_continuous_state(biped_fmu: Path) -> None:
    """The states in order, derivative 0; at the start the origin is the hip's x (phase 0), and a perturbation of
    the state vector through fmi2SetContinuousStates moves the phase with it: sigma = (x_hip - origin) / vbar."""
    description = FmuDriver(biped_fmu, "ModelExchange")
    try:
        states = [d.variable.derivative.name for d in description.model_description.derivatives]
        assert states == CONTINUOUS_STATES and description.model_description.numberOfContinuousStates == 9
    finally:
        description.close()
    driver = model_exchange(biped_fmu, {"prosthesis.enabled": False})
    try:
        x = np.zeros(9)
        driver.fmu.getContinuousStates(x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), len(x))
        hip = driver.get("hip_x") - driver.get("stance_foot_x")
        assert x[8] == driver.get("phase_origin") == hip and driver.get("phase") == 0.0
        vbar = driver.get("human.p_hip.a6")
        before = derivatives(driver, x)
        assert before[8] == 0.0
        shifted = derivatives(driver, x + np.eye(9)[8] * 0.01)
        assert driver.get("phase_origin") == x[8] + 0.01
        assert driver.get("phase") == pytest.approx((hip - (x[8] + 0.01)) / vbar, abs=1e-15)
        assert shifted[8] == 0.0 and np.max(np.abs(shifted[4:8] - before[4:8])) > 1e-3  # the control saw it
        np.testing.assert_array_equal(shifted[:4], before[:4])
    finally:
        driver.close()


def test_phase_origin_is_constant_in_a_step_and_reset_at_each_impact(biped_fmu: Path) -> None:
    result = simulate_fmu(str(biped_fmu), fmi_type="ModelExchange", stop_time=3.0, output_interval=0.001,
                          relative_tolerance=1e-8, start_values={"prosthesis.enabled": False},
                          output=["step_count", "phase", "phase_origin", "hip_x", "stance_foot_x"])
    count, origin, phase = result["step_count"], result["phase_origin"], result["phase"]
    assert count[-1] >= 5
    vbar = yaml.safe_load((ROOT / "plant_src" / "biped" / "model.yaml").read_text())
    vbar = next(v["start"] for v in vbar["variables"] if v["name"] == "human.p_hip.a6")
    np.testing.assert_allclose(phase, (result["hip_x"] - result["stance_foot_x"] - origin) / vbar, rtol=0,
                               atol=1e-12)
    for step in range(int(count[-1]) + 1):
        rows = np.nonzero(count == step)[0]
        assert np.ptp(origin[rows]) == 0.0, step  # integrated with derivative 0: bit-exact between impacts
        assert phase[rows[0]] == pytest.approx(0.0, abs=1e-12), step  # reset to the hip's x at the step's start


def test_energy_is_conserved_without_control(biped_fmu: Path) -> None:
    """No human, no prosthesis torque, the swing foot kept above ground: the total energy stays."""
    q = np.array([0.02, -0.02, -4.6, -1.5])  # upright on the stance leg, the swing thigh raised forward
    qd = np.array([0.2, 0.0, 1.0, 0.5])
    start = dict(zip(STATES, [*q, *qd]))
    result = simulate_fmu(str(biped_fmu), fmi_type="CoSimulation", stop_time=0.15, output_interval=0.001,
                          start_values={"human.enabled": False, "stop_on_fall": False, "fall.step_timeout": 0.0,
                                        "cs.rel_tol": 1e-12, "cs.abs_tol": 1e-12, **start},
                          output=["energy.total", "swing_foot_y", "step_count", "q0"])
    assert result["step_count"][-1] == 0 and result["swing_foot_y"].min() > 0.01
    assert np.ptp(result["q0"]) > 0.05  # it moved
    energy = result["energy.total"]
    assert np.max(np.abs(energy - energy[0])) <= 1e-8 * abs(energy[0])
    kinetic, potential = oracle().energy(q, qd)
    assert energy[0] == pytest.approx(kinetic + potential, rel=1e-12)


def guard_state(model: Biped) -> tuple[np.ndarray, np.ndarray]:
    """A pre-impact state: stance leg leaning forward, the swing foot ahead on the ground, moving down."""
    from scipy.optimize import brentq

    q = np.array([0.33, -0.08, 0.0, -0.12])
    qd = np.array([1.4, -0.6, 1.8, -1.1])
    q[2] = brentq(lambda hip: model.points(np.array([q[0], q[1], hip, q[3]]))["swing_foot"][1], -4.2, -3.3)
    return q, qd


def test_impact_conserves_angular_momentum_about_the_impact_point(biped_fmu: Path) -> None:
    model = oracle()
    q, qd = guard_state(model)
    before = model.points(q)
    driver = model_exchange(biped_fmu, {"human.enabled": False, "prosthesis.enabled": True, "stop_on_fall": False,
                                        "fall.step_timeout": 0.0, **dict(zip(STATES, [*q, *qd]))})
    try:
        assert driver.get("step_count") == 1  # the initial event iteration found the state on the guard
        assert driver.get("domain") == 2
        after = np.array([driver.get(n) for n in STATES])
    finally:
        driver.close()
    impact_point = before["swing_foot"]
    moment_before = model.angular_momentum(q, qd, impact_point)
    moment_after = model.angular_momentum(after[:4], after[4:], impact_point, foot=impact_point)
    assert abs(moment_after - moment_before) <= 1e-9 * abs(moment_before)
    # the relabelling only renames: every point stays where it was
    relabelled = model.points(after[:4], foot=impact_point)
    np.testing.assert_allclose(relabelled["hip"], before["hip"], atol=1e-12)
    np.testing.assert_allclose(relabelled["swing_knee"], before["stance_knee"], atol=1e-12)
    np.testing.assert_allclose(relabelled["swing_foot"], [0.0, 0.0], atol=1e-12)
    # plastic: the new stance foot stops, and energy is lost
    assert sum(model.energy(after[:4], after[4:])) < sum(model.energy(q, qd))


def test_relabelling_twice_is_the_identity(tmp_path: Path) -> None:
    compiler = shutil.which("gcc")
    if compiler is None:
        pytest.fail("gcc is needed to build the plant; it is not on PATH")
    folder = ROOT / "plant_src" / "biped"
    flags = [f for f in CFLAGS if f not in ("-fPIC", "-fvisibility=hidden")]
    program = tmp_path / "biped_relabel_check"
    subprocess.run([compiler, *flags, f"-I{folder}", f"-I{folder / 'functions'}",
                    str(ROOT / "tests" / "c" / "biped_relabel_check.c"), str(folder / "control.c"),
                    str(folder / "biped_gen.c"), "-lm", "-o", str(program)], check=True, capture_output=True,
                   text=True)
    done = subprocess.run([str(program)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout
    assert done.stdout.strip() == "checked 1000"


def test_guard_fires_once_per_step(biped_fmu: Path) -> None:
    result = simulate_fmu(str(biped_fmu), fmi_type="ModelExchange", stop_time=6.0, output_interval=0.001,
                          relative_tolerance=1e-8, start_values={"prosthesis.enabled": False},
                          output=["step_count", "swing_foot_y", "swing_foot_x", "stance_foot_x", "step_time"])
    count = result["step_count"]
    jumps = np.diff(count)
    assert set(np.unique(jumps)) <= {0, 1} and count[-1] >= 10
    impacts = np.nonzero(jumps)[0] + 1
    # between two impacts the swing foot lifts clear of the ground and lands ahead of the stance foot
    for first, second in zip(impacts[:-1], impacts[1:]):
        assert result["swing_foot_y"][first:second].max() > 0.02
        assert result["step_time"][second] > 0.1
    assert np.all(np.diff(result["stance_foot_x"][impacts]) > 0.05)


def test_subject_defaults_give_way_to_set_values(biped_fmu: Path) -> None:
    driver = FmuDriver(biped_fmu, "CoSimulation")
    try:
        driver.initialize({"subject": 2, "thigh_mass": 5.0, "prosthesis.enabled": True})
        body = SUBJECTS["subjects"][2]
        assert driver.get("thigh_mass") == 5.0
        assert driver.get("hip_mass") == body["hip_mass"] and driver.get("calf_length") == body["calf_length"]
        assert driver.get("human.p_hip.a6") == SUBJECTS["functions"][2]["p_hip"][5]
        assert [driver.get(n) for n in STATES] == SUBJECTS["fixed_points"]["P2"]
    finally:
        driver.close()


@pytest.mark.parametrize("values, expected", [
    ({"human.p_hip.a6": 0.0}, "must be positive"),
    ({"human.theta_swk.a3": 0.0}, "width must not be 0"),
    ({"q_swk": 0.4}, "below the ground"),
    ({"prosthesis.enabled": False, "init.domain": 2}, "needs prosthesis.enabled"),
    ({"phase_origin": 0.1}, "phase_origin is calculated"),
])
def test_bad_input_is_refused_at_initialization(biped_fmu: Path, values: dict, expected: str) -> None:
    driver = FmuDriver(biped_fmu, "CoSimulation")
    try:
        driver.fmu.setupExperiment(startTime=0.0)
        driver.set(values)
        driver.fmu.enterInitializationMode()
        _, message = driver.error_of(driver.fmu.exitInitializationMode)
        assert expected in message
    finally:
        driver.close()


@pytest.mark.parametrize("name, value", [("subject", 5), ("subject", 0), ("hip_mass", -1.0), ("calf_length", 0.0)])
def test_values_out_of_range_are_refused(biped_fmu: Path, name: str, value: float) -> None:
    driver = FmuDriver(biped_fmu, "CoSimulation")
    try:
        setter = driver.fmu.setInteger if isinstance(value, int) else driver.fmu.setReal
        _, message = driver.error_of(setter, [driver.vr(name)], [value])
        assert name in message and "outside its range" in message
    finally:
        driver.close()


def test_model_exchange_and_co_simulation_agree(biped_fmu: Path) -> None:
    runs = {kind: simulate_fmu(str(biped_fmu), fmi_type=kind, stop_time=5.0, output_interval=0.01,
                               relative_tolerance=1e-9, start_values={"prosthesis.enabled": False, "cs.abs_tol": 1e-10},
                               output=["step_count", "hip_x", "q0"])
            for kind in ("ModelExchange", "CoSimulation")}
    assert runs["ModelExchange"]["step_count"][-1] == runs["CoSimulation"]["step_count"][-1] >= 10
    me, cs = runs["ModelExchange"], runs["CoSimulation"]  # ME has extra rows at events; hip_x is continuous
    np.testing.assert_allclose(np.interp(cs["time"], me["time"], me["hip_x"]), cs["hip_x"], atol=1e-5)


def test_fmu_state_round_trip_is_bit_identical(biped_fmu: Path) -> None:
    driver = FmuDriver(biped_fmu, "CoSimulation")
    try:
        driver.initialize({"prosthesis.enabled": False})
        t, h = 0.0, 0.005
        for _ in range(60):
            driver.fmu.doStep(t, h)
            t += h
        saved, saved_time = driver.fmu.getFMUstate(), t
        first = []
        for _ in range(100):
            driver.fmu.doStep(t, h)
            t += h
            first.append([driver.get(n) for n in STATES])
        driver.fmu.setFMUstate(saved)
        t, second = saved_time, []
        for _ in range(100):
            driver.fmu.doStep(t, h)
            t += h
            second.append([driver.get(n) for n in STATES])
        driver.fmu.freeFMUstate(saved)
        assert first == second
    finally:
        driver.close()

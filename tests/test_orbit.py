"""The orbit analysis (orchestrator/orbit.py, orbit_map.py, master_state.py, orbit_run.py).

Ground truth: the rimless wheel (tests/fmus/orbit_rimless_wheel), whose step map has a closed-form fixed point
and multiplier. The biped's fixed point is checked by an independent path: the FMU initialized from it (the
phase origin then comes from the FMU's own initialization, not from a saved state) walks one step back to it,
and a Jacobian from such fresh initializations gives the same multipliers.
"""

from __future__ import annotations

import json
import math
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import ROOT, product_fmu, test_fmu
from orbit_checks import save_walk_restore
from orchestrator import master_state
from orchestrator.cli import main
from orchestrator.errors import ScenarioError
from orchestrator.orbit import find_orbit, reduce_to_section
from orchestrator.orbit_map import OrbitError, SectionMap
from orchestrator.runner import cleanup, prepare
from orchestrator.scenario import load

PNG = b"\x89PNG\r\n\x1a\n"
BIPED_STATES = ["q0", "q_stk", "q_hip", "q_swk", "qd0", "qd_stk", "qd_hip", "qd_swk", "phase_origin"]


def wheel_scenario(tmp_path: Path, alpha: float = 0.4, gamma: float = 0.08, length: float = 1.0,
                   **orbit: object) -> Path:
    spec = {"section": {"output": "step_count"}, "states": ["theta", "omega"], "constraints": 1, "settle": 2,
            "tolerance": 1e-12, "perturbation": 1e-3, **orbit}
    data = {"name": "wheel", "plant": {"fmu": str(test_fmu("orbit_rimless_wheel")), "relative_tolerance": 1e-12,
                                       "parameters": {"alpha": alpha, "gamma": gamma, "l": length}},
            "stop_time": 100.0, "step": 0.01, "orbit": spec}
    path = tmp_path / "wheel.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def wheel_closed_form(alpha: float, gamma: float, length: float, g: float = 9.81) -> tuple[float, float]:
    """The post-impact omega* and the multiplier of omega -> omega' (tests/fmus/orbit_rimless_wheel/README.md)."""
    c = 2.0 * g / length * (math.cos(gamma - alpha) - math.cos(gamma + alpha))
    k = math.cos(2.0 * alpha) ** 2
    return math.sqrt(k * c / (1.0 - k)), k


def analyse(path: Path, sets: list[str] | None = None, controllers: list[str] | None = None):
    scenario = load(path, sets, controllers)
    scenario.stop_time = max(scenario.stop_time, 1e4)
    plan = prepare(scenario)
    smap = SectionMap(plan, scenario.orbit)
    try:
        return find_orbit(smap), smap
    finally:
        smap.close()
        cleanup(plan)


@pytest.mark.parametrize("alpha, gamma, length", [(0.4, 0.08, 1.0), (0.3, 0.05, 0.8)])
def test_rimless_wheel_fixed_point_and_multiplier_match_the_closed_form(tmp_path: Path, alpha: float, gamma: float,
                                                                          length: float) -> None:
    result, _ = analyse(wheel_scenario(tmp_path, alpha, gamma, length))
    omega_star, multiplier = wheel_closed_form(alpha, gamma, length)
    assert result.verdict == "stable" and result.converged
    assert result.fixed_point[0] == pytest.approx(gamma - alpha, abs=1e-12)  # theta, fixed by the section
    assert result.fixed_point[1] == pytest.approx(omega_star, abs=1e-7)
    assert len(result.eigenvalues) == 1  # theta's direction is removed: the map on the section is 1-D
    assert abs(result.eigenvalues[0] - multiplier) < 1e-6
    assert result.removed_singular_values[0] < 1e-9


def test_the_reduction_removes_the_direction_the_section_fixes(tmp_path: Path) -> None:
    """Without the reduction, theta (reset to gamma - alpha at every impact) gives DP an eigenvalue 0 beside the
    multiplier; the reduced map has the multiplier alone. On a matrix built to have a known restriction."""
    full, _ = analyse(wheel_scenario(tmp_path, constraints=0))
    _omega, multiplier = wheel_closed_form(0.4, 0.08, 1.0)
    values = sorted(np.abs(full.eigenvalues))
    assert values[0] < 1e-8 and values[1] == pytest.approx(multiplier, abs=1e-6)
    # a map onto the plane z = 0 whose restriction has the eigenvalues 0.5 and -0.25
    restricted = np.array([[0.5, 0.0], [0.0, -0.25]])
    onto = np.zeros((3, 3))
    onto[:2, :2] = restricted
    onto[:2, 2] = [3.0, -1.0]  # what leaves the plane is mapped into it
    rotation = np.linalg.qr(np.random.default_rng(3).standard_normal((3, 3)))[0]
    eigenvalues, removed = reduce_to_section(rotation @ onto @ rotation.T, 1)
    assert sorted(eigenvalues.real) == pytest.approx([-0.25, 0.5], abs=1e-12)
    assert removed[0] < 1e-12


def test_restoring_a_saved_state_and_going_on_is_bit_identical(tmp_path: Path) -> None:
    """The biped with the 200 Hz prosthesis controller (its held torque) and a noisy, filtered, delayed sensor
    chain on the knee angle (generator position, filter and delay memories). Its last sample rides along too,
    but at a crossing the controller restarts its rate anyway (the domain changed): a controller that forgets
    its own state is caught by tests/test_orbit_python_controller.py, which saves inside a step."""
    first, second, third = save_walk_restore(tmp_path)
    for (t1, x1), (t2, x2), (t3, x3) in zip(first, second, third):
        assert t1 == t2 == t3
        assert np.array_equal(x1, x2) and np.array_equal(x1, x3)
    assert not np.array_equal(first[0][1], first[1][1])  # the crossings differ: the comparison can fail


def _one_step_from(x: dict[str, float], tolerance: float = 1e-10) -> np.ndarray:
    """The post-impact state after the first impact of the healthy S2 biped initialized at x (a fresh FMU:
    phase_origin is computed by its initialization), through FMPy alone."""
    from fmpy import simulate_fmu

    start = {name: value for name, value in x.items() if name != "phase_origin"}
    start["subject"] = 2
    result = simulate_fmu(str(product_fmu("biped")), fmi_type="ModelExchange", start_values=start,
                          stop_time=1.0, relative_tolerance=tolerance, output=BIPED_STATES + ["step_count"],
                          record_events=True, output_interval=0.002)
    after = np.flatnonzero(result["step_count"] >= 1)[0]
    return np.array([result[name][after] for name in BIPED_STATES])


def test_the_biped_fixed_point_walks_back_to_itself_from_a_fresh_initialization() -> None:
    result, _ = analyse(ROOT / "scenarios/biped/healthy_s2.yaml",
                        ["plant.relative_tolerance=1e-10"])
    assert result.verdict == "stable"
    fixed = dict(zip(result.names, result.fixed_point))
    image = _one_step_from(fixed)
    assert np.max(np.abs(image - result.fixed_point) / result.scale) < 1e-6
    # the multipliers from a Jacobian of fresh initializations (central differences of the one-step map over
    # the 8 shape states; phase_origin follows from the configuration), as the paper computes them
    step = 1e-5
    columns = []
    for name in BIPED_STATES[:8]:
        plus, minus = dict(fixed), dict(fixed)
        plus[name] += step * max(abs(fixed[name]), 1.0)
        minus[name] -= step * max(abs(fixed[name]), 1.0)
        columns.append((_one_step_from(plus)[:8] - _one_step_from(minus)[:8]) / (2 * step * max(abs(fixed[name]), 1.0)))
    jacobian = np.array(columns).T
    oracle = np.sort(np.abs(np.linalg.eigvals(jacobian)))[::-1]
    assert oracle[0] == pytest.approx(result.spectral_radius, abs=2e-3)
    assert oracle[1] == pytest.approx(abs(result.eigenvalues[1]), abs=2e-3)


def test_a_co_simulation_plant_is_refused(tmp_path: Path) -> None:
    with pytest.raises(OrbitError, match="Model Exchange"):
        analyse(wheel_scenario(tmp_path), ["plant.interface=co_simulation"])


def test_an_fmu_that_cannot_save_its_state_is_named(tmp_path: Path) -> None:
    source = product_fmu("pd_knee")
    stateless = tmp_path / "stateless_knee.fmu"
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(stateless, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            content = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                content = content.replace(b'canGetAndSetFMUstate="true"', b'canGetAndSetFMUstate="false"')
            zout.writestr(item, content)
    with pytest.raises(master_state.StateError, match="controller 'knee' \\(stateless_knee.fmu\\)"):
        analyse(ROOT / "scenarios/biped/prosthesis_s3.yaml", controllers=[f"knee={stateless}"])


def test_no_crossing_within_the_limit_is_no_fixed_point(tmp_path: Path) -> None:
    result, _ = analyse(wheel_scenario(tmp_path), ["orbit.section.output=energy", "orbit.section.equals=-5",
                                                   "orbit.max_period_time=2"])
    assert result.verdict == "no fixed point found"
    assert "no crossing of the section (energy becomes -5) within 2 s" in result.why


def test_a_fall_during_the_search_is_no_orbit_with_its_time_and_state() -> None:
    result, _ = analyse(ROOT / "scenarios/biped/prosthesis_s2.yaml")
    assert result.verdict == "no fixed point found"
    assert "the plant fell at t = " in result.why
    assert set(BIPED_STATES) <= set(result.failed_state)


def test_newton_that_does_not_converge_says_so_with_its_iterations(tmp_path: Path) -> None:
    result, _ = analyse(wheel_scenario(tmp_path, max_iterations=1, tolerance=1e-15, settle=1))
    assert not result.converged and result.iterations == 1
    assert "in 1 iterations" in result.why
    assert len(result.newton) == 2 and result.newton[1]["residual"] < result.newton[0]["residual"]


def test_orbit_block_mistakes_name_the_key(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"orbit.states\[1\]: 'omegaa' is not a continuous state"):
        analyse(wheel_scenario(tmp_path, states=["theta", "omegaa"]))
    with pytest.raises(ScenarioError, match="orbit.section.output: 'nothing' is not an output"):
        analyse(wheel_scenario(tmp_path, section={"output": "nothing"}))
    with pytest.raises(ScenarioError, match="orbit.constraints: 2 constraints on 2 states"):
        analyse(wheel_scenario(tmp_path, constraints=2))


def test_the_command_writes_orbit_json_and_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["orbit", str(wheel_scenario(tmp_path)), "--out", str(out), "--basin", "3"]) == 0
    summary = json.loads((out / "orbit.json").read_text())
    for key in ("fixed_point", "eigenvalues", "spectral_radius", "stable", "residual", "iterations", "section",
                "period_steps", "step_time", "perturbation_sweep", "basin"):
        assert key in summary
    assert summary["stable"] is True and summary["fixed_point"]["omega"] > 0
    trials = summary["basin"]["trials"]
    assert [row["size"] for row in trials] == pytest.approx([1e-3, math.sqrt(1e-3 * 0.3), 0.3])
    assert trials[0]["outcome"] == "returned"
    # a wheel pushed below the speed that carries it over the vertical rolls back: no crossing
    assert trials[-1]["outcome"].startswith("no orbit: no crossing")
    prefix = [row["size"] for row in trials[:next(i for i, r in enumerate(trials) if r["outcome"] != "returned")]]
    assert summary["basin"]["radius"] == prefix[-1]
    assert (out / "orbit.png").read_bytes()[:8] == PNG
    assert "stable: wheel, spectral radius 0.4854" in capsys.readouterr().out
    bare = tmp_path / "bare.yaml"
    data = yaml.safe_load(wheel_scenario(tmp_path).read_text())
    del data["orbit"]
    bare.write_text(yaml.safe_dump(data))
    assert main(["orbit", str(bare), "--out", str(out)]) == 2
    assert "orbit: missing" in capsys.readouterr().err
    shutil.rmtree(out)


def test_multipliers_that_depend_on_the_step_are_flagged() -> None:
    """A map with steps in it (what a quantized sensor makes of a smooth one): slope 0.5 within a stair of 2e-4,
    0.8 across many. With the finite-difference step inside one stair, the sweep's larger steps see 0.8:
    the result says that the multipliers depend on the step. A smooth map is not flagged."""
    from types import SimpleNamespace

    from orchestrator.orbit import OrbitResult, _multipliers

    def fake(stair: float) -> SimpleNamespace:
        def evaluate(saved: object, x: np.ndarray) -> SimpleNamespace:
            return SimpleNamespace(x=0.5 * x + (0.3 * stair * np.floor(x / stair) if stair else 0.3 * x))
        return SimpleNamespace(spec={"perturbation": 1e-5, "constraints": 0}, evaluate=evaluate)

    x, scale = np.array([0.43215]), np.ones(1)  # mid-stair: the step stays inside, 10 times it does not
    stairs = OrbitResult(names=["x"], scale=scale)
    _multipliers(fake(2e-4), None, x, scale, stairs)
    assert stairs.spectral_radius == pytest.approx(0.5, abs=1e-9)
    assert stairs.jacobian_consistent is False and "depend on the finite-difference step" in stairs.caution
    smooth = OrbitResult(names=["x"], scale=scale)
    _multipliers(fake(0.0), None, x, scale, smooth)
    assert smooth.spectral_radius == pytest.approx(0.8, abs=1e-9)
    assert smooth.jacobian_consistent is True and smooth.caution == ""


def test_the_jacobian_on_worker_processes_is_bit_identical(tmp_path: Path) -> None:
    """The biped with the 200 Hz controller: its columns evaluated on two workers (each restoring the saved
    crossing from bytes) give exactly the numbers of one process."""
    from orchestrator.orbit_run import analyse as analyse_command

    scenario = ROOT / "scenarios/biped/prosthesis_s3.yaml"
    sets = ["orbit.settle=4", "orbit.max_iterations=2"]
    one = analyse_command(scenario, tmp_path / "one", sets, workers=1)
    two = analyse_command(scenario, tmp_path / "two", sets, workers=2)
    assert two["workers"] == 2 and one["workers"] == 1
    for key in ("fixed_point", "eigenvalues", "perturbation_sweep", "newton", "residual", "verdict"):
        assert one[key] == two[key], key


def _walk_decay(tmp_path: Path, scenario: Path, signal: str = "k_thrust") -> float:
    """The per-stride decay of a plain walk of the scenario towards its steady gait: the median ratio of
    successive deviations of ``signal`` from its last value, sampled just after each residual heel strike
    (the orbit's section); no finite differences, no Newton."""
    from orchestrator.recorder import read_csv
    from orchestrator.runner import run_scenario

    out = tmp_path / scenario.stem
    run_scenario(scenario, out, ["stop_time=70", "report=false"], progress=False)
    data = read_csv(out / "result.csv")
    state = data["human_state"]
    strikes = np.flatnonzero((state[1:] == 124) & (state[:-1] != 124)) + 1
    values = data[signal][strikes]
    deviation = values - values[-1]
    ratios = deviation[1:] / deviation[:-1]
    window = (np.abs(deviation[:-1]) > 1e-3 * np.max(np.abs(deviation))) & (np.arange(len(ratios)) > 10)
    return float(np.median(ratios[window][: 25]))


@pytest.mark.parametrize("knee, band", [("damping", 0.08), ("powered", 0.15)])
def test_the_stride_map_of_the_reduced_order_plant_matches_the_walks_own_decay(tmp_path: Path, knee: str,
                                                                             band: float) -> None:
    """At a constant 1.1 m/s under damping_knee.fmu and powered_knee.fmu: the stride map's spectral radius is the
    rate at which a plain walk settles on its gait (the slow mode: the human controller's thrust adaptation).
    The powered knee's map is rougher (its rotor and current loop), hence the wider band. Without the adaptation
    among the map's states the radius was 0.34 against the walk's 0.83."""
    scenario = ROOT / f"scenarios/orbit/stride_{knee}_1.1.yaml"
    result, _ = analyse(scenario)
    assert result.verdict == "stable"
    assert abs(result.spectral_radius - abs(_walk_decay(tmp_path, scenario))) < band

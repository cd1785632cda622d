"""Sampled-data correctness: a first-order plant under a proportional controller against the closed form.

Plant xdot = -a*x + b*u (Model Exchange, integrated by the master with CVODE; or its own Co-Simulation
interface with the exact update), controller u_k = K*(r - y_k) computed in doStep(t_k, h) from the input at
t_k, held over [t_k, t_k+1). Over one step the exact solution is x_(k+1) = phi*x_k + gamma*v_k with
phi = exp(-a*h), gamma = b/a*(1 - phi) and v_k the input the plant holds: v_k = u_k without delay, and
v_k = u_(k-1) (v_0 = the controller's output after initialization, its start value) with one step of delay.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import test_fmu
from orchestrator.recorder import read_csv
from orchestrator.runner import run_scenario

A, B, K, R, H, X0 = 2.0, 3.0, 4.0, 0.5, 0.005, 1.0
STEPS = 200


@pytest.fixture(scope="module")
def fmus() -> dict[str, Path]:
    return {"plant": test_fmu("orch_first_order"), "ctrl": test_fmu("orch_p_controller")}


def _scenario(tmp_path: Path, fmus: dict[str, Path], interface: str, delay: int) -> Path:
    data = {
        "plant": {"fmu": str(fmus["plant"]), "interface": interface, "relative_tolerance": 1e-12,
                  "parameters": {"a": A, "b": B}},
        "controllers": {"ctrl": {"fmu": str(fmus["ctrl"]), "parameters": {"K": K, "r": R},
                                 "actuation_delay": delay}},
        "connections": [{"from": "plant.x", "to": "ctrl.y"}, {"from": "ctrl.u", "to": "plant.u"}],
        "stop_time": STEPS * H,
        "record": ["x", "u", "ctrl.u"],
        "report": False,
    }
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _closed_form(delay: int, u_initial: float) -> tuple[np.ndarray, np.ndarray]:
    phi = math.exp(-A * H)
    gamma = B / A * (1.0 - phi)
    x = np.empty(STEPS + 1)
    v = np.empty(STEPS)
    x[0] = X0
    u_previous = u_initial
    for k in range(STEPS):
        u_k = K * (R - x[k])
        v[k] = u_k if delay == 0 else u_previous
        u_previous = u_k
        x[k + 1] = phi * x[k] + gamma * v[k]
    return x, v


@pytest.mark.parametrize("interface", ["model_exchange", "co_simulation"])
@pytest.mark.parametrize("delay", [0, 1])
def test_matches_exact_discrete_solution(tmp_path: Path, fmus: dict[str, Path], interface: str, delay: int) -> None:
    summary = run_scenario(_scenario(tmp_path, fmus, interface, delay), tmp_path / "out", progress=False)
    assert summary["status"] == "completed", summary["reason"]
    data = read_csv(tmp_path / "out" / "result.csv")
    assert np.allclose(data["time"], np.arange(STEPS + 1) * H, rtol=0, atol=1e-12)
    x_exact, v_exact = _closed_form(delay, u_initial=0.0)
    assert np.max(np.abs(data["x"] - x_exact)) < 1e-8
    # the plant input recorded at t_k is the value held over [t_k, t_k+1)
    assert np.max(np.abs(data["u"][:-1] - v_exact)) < 1e-8


def test_delay_changes_the_trajectory(tmp_path: Path, fmus: dict[str, Path]) -> None:
    """The two closed forms differ by far more than the tolerance, so each test above can fail."""
    x0, _ = _closed_form(0, 0.0)
    x1, _ = _closed_form(1, 0.0)
    assert np.max(np.abs(x0 - x1)) > 1e-3

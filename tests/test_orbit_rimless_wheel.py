"""The rimless wheel (tests/fmus/orbit_rimless_wheel) against its closed-form step map: the Poincare ground truth.

Stance theta'' = (g/l) sin(theta) from theta = gamma - alpha to the impact at theta = gamma + alpha, where
omega -> cos(2 alpha) omega. On the section "just after an impact" (theta = gamma - alpha) the step map is
omega_{n+1}^2 = cos^2(2 alpha) (omega_n^2 + c), c = (2 g/l) (cos(gamma - alpha) - cos(gamma + alpha)): fixed
point omega*^2 = cos^2(2 alpha) c / (1 - cos^2(2 alpha)), multiplier of omega -> omega_{n+1} exactly
cos^2(2 alpha). Every expected value here comes from these formulas (and a quadrature for the step times), none
from the FMU.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import quad

from conftest import test_fmu
from fmu_driver import FmuDriver

DEFAULTS = {"g": 9.81, "l": 1.0, "alpha": 0.4, "gamma": 0.08}
OTHER = {"g": 9.81, "l": 0.8, "alpha": 0.3, "gamma": 0.05}  # a second wheel: theta's default follows gamma - alpha
OUTPUTS = ["theta", "omega", "step_count", "energy", "last_impact", "omega_after_impact"]
RTOL = 1e-10


@pytest.fixture(scope="module")
def wheel_fmu() -> Path:
    return test_fmu("orbit_rimless_wheel")


class ClosedForm:
    """The step map of a wheel with parameters p."""

    def __init__(self, p: dict[str, float]) -> None:
        self.g, self.l, self.alpha, self.gamma = p["g"], p["l"], p["alpha"], p["gamma"]
        self.c = 2 * self.g / self.l * (math.cos(self.gamma - self.alpha) - math.cos(self.gamma + self.alpha))
        self.k2 = math.cos(2 * self.alpha) ** 2  # the multiplier
        self.omega_star = math.sqrt(self.k2 * self.c / (1 - self.k2))
        self.omega_min = math.sqrt(2 * self.g / self.l * (1 - math.cos(self.gamma - self.alpha)))  # over the top

    def step(self, omega: float) -> float:
        return math.cos(2 * self.alpha) * math.sqrt(omega * omega + self.c)

    def iterates(self, omega0: float, n: int) -> np.ndarray:
        out = [omega0]
        for _ in range(n):
            out.append(self.step(out[-1]))
        return np.array(out)

    def step_time(self, omega: float) -> float:
        """Stance time from theta = gamma - alpha with omega to theta = gamma + alpha (energy: theta' > 0)."""
        a, b = self.gamma - self.alpha, self.gamma + self.alpha
        return quad(lambda th: 1 / math.sqrt(omega**2 + 2 * self.g / self.l * (math.cos(a) - math.cos(th))), a, b,
                    epsabs=1e-13, epsrel=1e-13)[0]


def impacts(wheel_fmu: Path, params: dict[str, float], omega0: float, n_steps: int, cf: ClosedForm):
    """Model Exchange with fmpy's CVODE at rtol 1e-10, events recorded: the rows just before and just after each
    impact (fmpy records both at the event time)."""
    stop = sum(cf.step_time(w) for w in cf.iterates(omega0, n_steps)[:-1]) + 0.5 * cf.step_time(cf.omega_star)
    result = simulate_fmu(str(wheel_fmu), fmi_type="ModelExchange", relative_tolerance=RTOL, record_events=True,
                          stop_time=stop, output_interval=0.05, start_values={**params, "omega": omega0},
                          output=OUTPUTS)
    k = np.nonzero(np.diff(result["step_count"]))[0]
    assert len(k) == n_steps and np.all(np.diff(result["step_count"][k + 1]) == 1)
    return result[k], result[k + 1]


def test_the_defaults_are_the_documented_ones(wheel_fmu: Path) -> None:
    cf = ClosedForm(DEFAULTS)
    assert cf.omega_star == pytest.approx(1.0732508, abs=1e-7) and cf.k2 == pytest.approx(0.48540024, abs=1e-8)
    assert cf.omega_min < cf.omega_star < 1.5  # the default start (1.5) and the fixed point walk
    assert validate_fmu(str(wheel_fmu)) == []


@pytest.mark.parametrize("params", [DEFAULTS, OTHER], ids=["defaults", "other"])
@pytest.mark.parametrize("offset", [5e-3, -5e-3])
def test_poincare_section_fixed_point_and_multiplier(wheel_fmu: Path, params: dict[str, float],
                                                     offset: float) -> None:
    cf = ClosedForm(params)
    n = 30
    omega0 = cf.omega_star + offset
    pre, post = impacts(wheel_fmu, params, omega0, n, cf)

    # (a) the section: theta just after each impact is gamma - alpha; just before it, gamma + alpha
    np.testing.assert_array_equal(pre["time"], post["time"])
    np.testing.assert_allclose(post["theta"], cf.gamma - cf.alpha, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pre["theta"], cf.gamma + cf.alpha, rtol=0, atol=1e-8)
    np.testing.assert_allclose(post["omega"], math.cos(2 * cf.alpha) * pre["omega"], rtol=1e-12)  # the impact law
    np.testing.assert_array_equal(post["omega_after_impact"], post["omega"])
    np.testing.assert_array_equal(post["last_impact"], post["time"])

    # (b) omega after the impacts converges to the closed-form omega*
    omega = np.concatenate([[omega0], post["omega"]])
    dev = omega - cf.omega_star
    assert np.all(np.abs(dev[1:12]) < np.abs(dev[:11]))  # monotone while above the integration error
    closed_form_dev = cf.iterates(omega0, n)[-1] - cf.omega_star  # multiplier^n |offset| (to first order)
    assert abs(closed_form_dev) < 1e-4 * abs(offset)
    assert abs(dev[-1]) < abs(closed_form_dev) + 3e-8  # the integration error moves the fixed point ~1e-8
    assert np.all(np.sign(dev[1:12]) == np.sign(offset))  # a positive multiplier: no overshoot

    # (c) the ratio of successive deviations is the multiplier cos^2(2 alpha) (to first order in the deviation:
    # ratio = k2 + f''(omega*)/(2 f'(omega*)) * f'(omega*) dev, |dev| <= 5e-3 keeps that below 1e-3)
    usable = np.abs(dev[:-1]) >= 1e-5  # above the integration error (~5e-9)
    assert usable.sum() >= 9
    ratios = dev[1:][usable] / dev[:-1][usable]
    np.testing.assert_allclose(ratios, cf.k2, rtol=0, atol=1e-3)
    # and it approaches the multiplier as the deviation shrinks, by the second-order term f''/2 dev =
    # k2 (1 - k2) / (2 omega*) dev (checked where the integration error, ~3e-9 per step, is below 3e-5 of it)
    second = cf.k2 * (1 - cf.k2) / (2 * cf.omega_star)
    large = np.abs(dev[:-1]) >= 1e-4
    assert large.sum() >= 5
    np.testing.assert_allclose(dev[1:][large] / dev[:-1][large] - cf.k2, second * dev[:-1][large], rtol=0,
                               atol=5e-5)

    # the step times agree with the quadrature of the stance energy integral
    times = np.cumsum([cf.step_time(w) for w in omega[:-1]])
    np.testing.assert_allclose(post["time"], times, rtol=0, atol=1e-6)


@pytest.mark.parametrize("params", [DEFAULTS, OTHER], ids=["defaults", "other"])
def test_omega_squared_follows_the_exact_recurrence(wheel_fmu: Path, params: dict[str, float]) -> None:
    cf = ClosedForm(params)
    omega0 = 1.5 * cf.omega_star  # farther out: the map is affine in omega^2 for any deviation
    pre, post = impacts(wheel_fmu, params, omega0, 25, cf)
    omega = np.concatenate([[omega0], post["omega"]])
    expected = cf.k2 * (omega[:-1] ** 2 + cf.c)  # one step of the map from the FMU's own previous value
    np.testing.assert_allclose(omega[1:] ** 2, expected, rtol=1e-8, atol=0)
    np.testing.assert_allclose(omega, cf.iterates(omega0, 25), rtol=1e-8, atol=0)  # and the whole orbit
    # the energy relative to the stance foot is conserved in stance: m (l^2 omega^2 / 2 + g l cos theta)
    energy = 0.5 * cf.l**2 * pre["omega"] ** 2 + cf.g * cf.l * np.cos(pre["theta"])
    np.testing.assert_allclose(pre["energy"], energy, rtol=1e-12)
    np.testing.assert_allclose(pre["energy"][1:], post["energy"][:-1], rtol=1e-8)


def test_the_default_experiment_walks_to_the_fixed_point(wheel_fmu: Path) -> None:
    """From the start values (theta = gamma - alpha, omega = 1.5) for the default 40 s."""
    cf = ClosedForm(DEFAULTS)
    result = simulate_fmu(str(wheel_fmu), fmi_type="ModelExchange", relative_tolerance=RTOL, record_events=True,
                          output=OUTPUTS)
    assert result["theta"][0] == cf.gamma - cf.alpha and result["omega"][0] == 1.5
    k = np.nonzero(np.diff(result["step_count"]))[0]
    omega = np.concatenate([[1.5], result["omega"][k + 1]])
    n = len(k)
    expected_n = np.searchsorted(np.cumsum([cf.step_time(w) for w in cf.iterates(1.5, 60)[:-1]]), 40.0)
    assert n == result["step_count"][-1] == expected_n
    np.testing.assert_allclose(omega, cf.iterates(1.5, n), rtol=1e-8, atol=0)
    assert omega[-1] == pytest.approx(cf.omega_star, abs=1e-7)


def test_co_simulation_gives_the_same_step_map(wheel_fmu: Path) -> None:
    """doStep (the CVODE driver inside the FMU, rel_tol 1e-10): omega_after_impact at every step."""
    cf = ClosedForm(OTHER)
    omega0, dt = cf.omega_star + 0.05, 0.05  # steps last about 0.9 s: at most one impact per doStep
    d = FmuDriver(wheel_fmu)
    try:
        d.initialize({**OTHER, "omega": omega0})
        assert d.get("theta") == cf.gamma - cf.alpha
        seen, impact_times = [], []
        for k in range(int(15.0 / dt)):
            d.fmu.doStep(k * dt, dt)
            if d.get("step_count") > len(seen):
                seen.append(d.get("omega_after_impact"))
                impact_times.append(d.get("last_impact"))
        n = len(seen)
        assert n == d.get("step_count") >= 12
        np.testing.assert_allclose(seen, cf.iterates(omega0, n)[1:], rtol=1e-8, atol=0)
        times = np.cumsum([cf.step_time(w) for w in cf.iterates(omega0, n)[:-1]])
        np.testing.assert_allclose(impact_times, times, rtol=0, atol=1e-6)
    finally:
        d.close()

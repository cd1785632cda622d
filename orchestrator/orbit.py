"""Periodic orbits: the fixed point of the Poincaré map, its eigenvalues and the stability verdict
(``python -m orchestrator orbit``; docs/orbit.md).

- **Scales.** Every state has a scale, max(|x_i|, 1) at the settled crossing (rad, rad/s, m, m/s: the state's
  own unit); perturbations, residuals and the basin's sizes are in these units.
- **Fixed point.** Newton's method on r(x) = P(x) - x with the Jacobian DP by central differences, steps
  ``perturbation`` x scale; a step that does not lower the residual is halved (up to 6 times). The saved
  crossing the map starts from moves to the newest iterate's crossing after each step, so that what rides
  along (discrete states, controller states, the grid phase) is the orbit's own.
- **Reduction to the section.** P maps onto the section, a surface of dimension n - m (m = ``constraints``:
  the functions of the states the section fixes, e.g. the swing foot's height), so DP has m eigenvalues that
  are zero by construction. In scaled coordinates, the range of DP is that surface's tangent space: with U its
  first n - m left singular vectors, the reduced map's derivative is A = U^T DP U, and its eigenvalues are the
  orbit's multipliers. The m singular values left out are reported (they are ~0 when m is right).
- **Verdict.** stable when Newton converged and every multiplier has modulus below 1; unstable when one is
  above; no fixed point found when Newton stopped above the tolerance, with why. Where sampling leaves a
  residual floor: Newton stalls there, no step lowers the residual. Stalling below FLOOR_LIMIT (what the
  integration tolerance leaves) counts as converged; a sampled controller leaves more (the event falls
  elsewhere between samples each step), and stalling below APPROXIMATE_LIMIT gives the verdict with
  ``approximate`` true. ``spread`` says how far the crossings of SPREAD_PERIODS periods walked from the point
  stray from it.
"""

from __future__ import annotations

import math
import time as wallclock
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from orchestrator.orbit_map import Crossing, NoOrbit, Saved, SectionMap

SWEEP_FACTORS = (100.0, 10.0, 1.0, 0.1, 0.01)  # the perturbation step-size sweep, times ``perturbation``
FLOOR_LIMIT = 1e-6  # Newton stalled at a residual below this (scaled): converged to the integration's floor
APPROXIMATE_LIMIT = 1e-2  # above FLOOR_LIMIT, below this: an approximate fixed point (a sampled controller's floor)
SPREAD_PERIODS = 10  # periods walked from the fixed point: how far its crossings stray from it
BASIN_SIZES = (1e-3, 0.3)  # the basin check's smallest and largest perturbation (scaled units)
BASIN_RETURN = 1e-3  # a perturbed start has returned when its deviation is below this (scaled) ...
BASIN_RETURN_SPREAD_FACTOR = 2.0  # ... or below this many times the fixed point's own spread (the smallest
                                  # size is raised to it too: a push inside the orbit's own wander tells nothing)
SWEEP_AGREEMENT = 0.2  # the spectral radius at 10x and 0.1x the step within this (relative) of the step's


@dataclass
class OrbitResult:
    names: list[str]
    scale: np.ndarray
    fixed_point: np.ndarray | None = None
    residual: float = math.inf
    iterations: int = 0
    converged: bool = False
    approximate: bool = False
    verdict: str = "no fixed point found"
    why: str = ""
    eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=complex))
    all_eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=complex))
    removed_singular_values: list[float] = field(default_factory=list)
    sweep: list[dict[str, Any]] = field(default_factory=list)
    newton: list[dict[str, Any]] = field(default_factory=list)
    period_time: float | None = None
    grid_phase: float | None = None
    residual_floor: float | None = None  # where Newton stalled: no step lowered the residual further
    spread: float | None = None  # the largest distance of the crossings of SPREAD_PERIODS periods from the point
    basin: dict[str, Any] | None = None
    evaluations: int = 0
    wall_time: float = 0.0
    trajectory: dict[str, np.ndarray] | None = None
    section_output: str = ""  # the plant output whose change marks a crossing (the trajectory breaks there)
    jacobian: np.ndarray | None = None  # DP at the fixed point, scaled
    failed_state: dict[str, float] | None = None  # the plant's states where a map evaluation ended without orbit
    jacobian_consistent: bool | None = None  # the step-size sweep agrees around the chosen step (SWEEP_AGREEMENT)
    caution: str = ""  # why the verdict is to be taken with care

    @property
    def spectral_radius(self) -> float | None:
        return float(np.max(np.abs(self.eigenvalues))) if len(self.eigenvalues) else None


def _scaled_residual(smap: SectionMap, saved: Saved, x: np.ndarray, scale: np.ndarray) -> tuple[float, Crossing]:
    crossing = smap.evaluate(saved, x)
    return float(np.max(np.abs(crossing.x - x) / scale)), crossing


Evaluator = Callable[[SectionMap, Saved, list[np.ndarray]], list[Crossing]]


def evaluate_here(smap: SectionMap, saved: Saved, points: list[np.ndarray]) -> list[Crossing]:
    """P at each point, one after the other in this process (``orbit_parallel.MapPool.evaluate`` does the
    same on worker processes)."""
    return [smap.evaluate(saved, point) for point in points]


def jacobian(smap: SectionMap, saved: Saved, x: np.ndarray, scale: np.ndarray, relative_step: float,
             evaluate: Evaluator = evaluate_here) -> np.ndarray:
    """DP at x in scaled coordinates (column j: the response to state j in units of its scale), central
    differences with the step ``relative_step`` (scaled); the 2n evaluations at once through ``evaluate``."""
    n = len(x)
    points = []
    for j in range(n):
        step = relative_step * scale[j]
        plus, minus = x.copy(), x.copy()
        plus[j] += step
        minus[j] -= step
        points += [plus, minus]
    images = evaluate(smap, saved, points)
    matrix = np.zeros((n, n))
    for j in range(n):
        matrix[:, j] = (images[2 * j].x - images[2 * j + 1].x) / (2.0 * relative_step) / scale
    return matrix


def reduce_to_section(matrix: np.ndarray, constraints: int) -> tuple[np.ndarray, list[float]]:
    """The multipliers of the map restricted to the section (module docstring) and the singular values left out."""
    n = matrix.shape[0]
    u, singular, _vt = np.linalg.svd(matrix)
    basis = u[:, :n - constraints]
    reduced = basis.T @ matrix @ basis
    return np.linalg.eigvals(reduced), [float(s) for s in singular[n - constraints:]]


def find_orbit(smap: SectionMap, progress: Callable[[str], None] | None = None, basin_trials: int = 0,
               seed: int = 0, evaluate: Evaluator = evaluate_here) -> OrbitResult:
    """Settles, finds the fixed point, its multipliers and the verdict (module docstring); the Jacobians'
    evaluations go through ``evaluate`` (``orbit_parallel.MapPool.evaluate``: on the cores)."""
    started = wallclock.perf_counter()
    spec = smap.spec
    say = progress or (lambda text: None)
    result = OrbitResult(names=smap.names, scale=np.ones(len(smap.names)), section_output=smap.output)
    try:
        start = smap.walk(max(1, spec["settle"] * spec["period"]))
    except NoOrbit as exc:
        result.why = f"{exc.reason} (while settling from the scenario's start)"
        result.failed_state = exc.state
        result.wall_time = wallclock.perf_counter() - started
        return result
    scale = result.scale = np.maximum(np.abs(start.x), 1.0)
    saved = smap.save()
    try:
        x, crossing, saved = _newton(smap, saved, start.x.copy(), scale, result, say, evaluate)
        result.fixed_point = x
        result.period_time = crossing.time - saved.crossing.time
        result.grid_phase = crossing.grid_phase
        _multipliers(smap, saved, x, scale, result, evaluate)
        result.spread = _spread(smap, saved, x, scale)
        result.approximate = not result.converged and result.residual <= APPROXIMATE_LIMIT
        radius = result.spectral_radius
        if (result.converged or result.approximate) and radius is not None:
            result.verdict = "stable" if radius < 1.0 else "unstable"
        say(f"{result.verdict}: spectral radius {radius:.4g}" if radius is not None else result.verdict)
        result.trajectory = _trajectory(smap, saved, x)
        if basin_trials > 0 and result.verdict == "stable":
            assert result.jacobian is not None
            result.basin = basin(smap, saved, x, scale, result.jacobian, result.spread, basin_trials, seed, say)
    except NoOrbit as exc:
        result.verdict = "no fixed point found"
        result.why = f"{exc.reason} (during a map evaluation)"
        result.failed_state = exc.state
    finally:
        smap.free(saved)
        result.evaluations = smap.evaluations
        result.wall_time = wallclock.perf_counter() - started
    return result


def _newton(smap: SectionMap, saved: Saved, x: np.ndarray, scale: np.ndarray, result: OrbitResult,
            say: Callable[[str], None], evaluate: Evaluator) -> tuple[np.ndarray, Crossing, Saved]:
    """Newton's iteration from x; returns the best iterate, its image crossing and the saved crossing it starts
    from (the newest one, module docstring); fills the result's residual, iterations, converged and why."""
    spec = smap.spec
    residual, crossing = _scaled_residual(smap, saved, x, scale)
    result.newton.append({"iteration": 0, "residual": residual})
    say(f"settled at t = {saved.crossing.time:.4g} s; residual |P(x) - x| = {residual:.3g}")
    for iteration in range(1, spec["max_iterations"] + 1):
        if residual <= spec["tolerance"]:
            break
        dp = jacobian(smap, saved, x, scale, spec["perturbation"], evaluate)
        step = np.linalg.solve(dp - np.eye(len(x)), -(crossing.x - x) / scale) * scale
        factor, accepted = 1.0, False
        for _halving in range(7):
            trial = x + factor * step
            try:
                trial_residual, trial_crossing = _scaled_residual(smap, saved, trial, scale)
                accepted = trial_residual < residual
            except NoOrbit:
                accepted = False
            if accepted:
                break
            factor /= 2.0
        result.iterations = iteration
        if not accepted:
            result.residual_floor = residual
            if residual <= FLOOR_LIMIT:
                result.converged = True
                result.why = (f"converged to the residual floor {residual:.3g} (no Newton step lowers it: what the "
                              "integration tolerance leaves)")
            else:
                result.why = (f"Newton stalled at iteration {iteration} at the residual {residual:.3g}: no step "
                              "along its direction (down to 1/64 of it) lowers it")
            break
        x, residual, crossing = trial, trial_residual, trial_crossing
        # the master stands at the accepted iterate's image: the next evaluations start from there
        newer = smap.save()
        smap.free(saved)
        saved = newer
        result.newton.append({"iteration": iteration, "residual": residual, "step_factor": factor})
        say(f"Newton {iteration}: residual {residual:.3g}" + (f" (step x {factor:g})" if factor < 1 else ""))
    result.residual = residual
    result.converged = result.converged or residual <= spec["tolerance"]
    if not result.converged and not result.why:
        result.why = (f"Newton did not reach the tolerance {spec['tolerance']:.3g} in {result.iterations} "
                      f"iterations (residual {residual:.3g})")
    # the image crossing of x from the saved crossing (the last evaluation may have been a rejected trial)
    _residual, crossing = _scaled_residual(smap, saved, x, scale)
    return x, crossing, saved


def _multipliers(smap: SectionMap, saved: Saved, x: np.ndarray, scale: np.ndarray, result: OrbitResult,
                 evaluate: Evaluator = evaluate_here) -> None:
    """DP at the fixed point, its reduction to the section and the step-size sweep (a sweep step whose
    perturbed starts find no orbit is reported as such; the analysis's own step must succeed)."""
    spec = smap.spec
    for factor in SWEEP_FACTORS:
        step = spec["perturbation"] * factor
        try:
            dp = jacobian(smap, saved, x, scale, step, evaluate)
        except NoOrbit as exc:
            if factor == 1.0:
                raise
            result.sweep.append({"perturbation": step, "spectral_radius": None, "no_orbit": exc.reason})
            continue
        multipliers, removed = reduce_to_section(dp, spec["constraints"])
        result.sweep.append({"perturbation": step, "spectral_radius": float(np.max(np.abs(multipliers))),
                             "removed_singular_values": removed})
        if factor == 1.0:
            result.eigenvalues = multipliers[np.argsort(-np.abs(multipliers))]
            result.all_eigenvalues = np.linalg.eigvals(dp)
            result.removed_singular_values = removed
            result.jacobian = dp
    chosen = float(np.max(np.abs(result.eigenvalues)))
    neighbours = [e["spectral_radius"] for e in result.sweep
                  if e["perturbation"] in (spec["perturbation"] * 10.0, spec["perturbation"] * 0.1)]
    worst = max((abs(r - chosen) / max(chosen, 1e-12) if r is not None else math.inf for r in neighbours),
                default=0.0)
    result.jacobian_consistent = worst <= SWEEP_AGREEMENT
    if not result.jacobian_consistent:
        radii = ", ".join("no orbit" if r is None else f"{r:.3g}" for r in neighbours)
        result.caution = (f"the multipliers depend on the finite-difference step: spectral radius {chosen:.3g} at "
                          f"the step, {radii} at 10x and 0.1x it (the map is not smooth at this scale: a sampled "
                          "controller, a quantized sensor, or integration noise); try another orbit.perturbation "
                          "or a tighter relative_tolerance")


def _spread(smap: SectionMap, saved: Saved, x: np.ndarray, scale: np.ndarray) -> float:
    """The largest scaled distance from x of the crossings of SPREAD_PERIODS periods walked from it: at an exact
    fixed point what the integration leaves; with a sampled controller, how much the orbit wanders as the
    events fall elsewhere between samples."""
    crossing = smap.evaluate(saved, x)
    worst = float(np.max(np.abs(crossing.x - x) / scale))
    for _ in range(SPREAD_PERIODS - 1):
        crossing = smap.walk(smap.spec["period"])
        worst = max(worst, float(np.max(np.abs(crossing.x - x) / scale)))
    return worst


def _trajectory(smap: SectionMap, saved: Saved, x: np.ndarray) -> dict[str, np.ndarray]:
    """The recorded signals over one period from the fixed point, up to (without) the next crossing's event."""
    first = smap.recorder.rows
    end = smap.evaluate(saved, x).time
    columns = {name: values[first:] for name, values in smap.recorder.arrays().items()}
    keep = columns["time"] < end
    return {name: values[keep] for name, values in columns.items()}


def basin(smap: SectionMap, saved: Saved, x: np.ndarray, scale: np.ndarray, dp: np.ndarray, spread: float,
          trials: int, seed: int, say: Callable[[str], None]) -> dict[str, Any]:
    """Perturbations of growing size along the section (random directions in its tangent space, the range of
    DP; seeded), each walked for ``basin_periods`` periods; the largest size up to which every one returned.
    A size is the largest perturbation of one state in units of its scale."""
    spec = smap.spec
    rng = np.random.default_rng(seed)
    tangent = np.linalg.svd(dp)[0][:, :len(x) - spec["constraints"]]
    threshold = max(BASIN_RETURN, BASIN_RETURN_SPREAD_FACTOR * spread)
    low, high = max(BASIN_SIZES[0], threshold), max(BASIN_SIZES[1], threshold)
    sizes = [low * (high / low) ** (i / max(1, trials - 1)) for i in range(trials)]
    periods = spec["basin_periods"]
    rows, radius, all_returned = [], 0.0, True
    for size in sizes:
        direction = tangent @ rng.standard_normal(tangent.shape[1])
        direction /= np.max(np.abs(direction))
        start = x + size * scale * direction
        deviation, outcome = math.inf, "returned"
        try:
            smap.restore(saved, start)
            for _ in range(periods):
                crossing = smap.walk(spec["period"])
                deviation = float(np.max(np.abs(crossing.x - x) / scale))
        except NoOrbit as exc:
            outcome = f"no orbit: {exc.reason}"
        if outcome == "returned" and not deviation <= threshold:
            outcome = "did not return"
        rows.append({"size": size, "deviation_after": deviation if math.isfinite(deviation) else None,
                     "outcome": outcome})
        say(f"basin: size {size:.3g}: {outcome}")
        if outcome == "returned" and all_returned:
            radius = size
        else:
            all_returned = False
    return {"trials": rows, "periods": periods, "radius": radius, "seed": seed, "return_threshold": threshold}

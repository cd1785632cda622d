"""orbit.png: the multipliers in the unit circle, the limit cycle's phase portraits and Newton's convergence.

Phase portraits along one period from the fixed point: a state against the listed state that is its rate (the
one whose recorded values, integrated, match the state's change within ``RATE_MATCH``: q against qd, without
knowing the plant's names), else against its numerical derivative (``numpy.gradient``); states with a rate
first, then those that move most over the period (range in units of their scale), ``PORTRAIT_STATES`` of them.
A period of several crossings (the biped with a prosthesis: two steps) has jumps at the crossings inside it
(the impact): derivatives are taken, and curves drawn, between them (where the section's output changes).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from orchestrator.orbit import SPREAD_PERIODS, OrbitResult  # noqa: E402

PORTRAIT_STATES = 4  # the 2 x 3 figure's free panels
RATE_MATCH = 0.2  # relative RMS difference between a state's change and its rate's integral


def _series(trajectory: dict[str, np.ndarray], name: str) -> tuple[np.ndarray, np.ndarray]:
    keep = np.concatenate([[True], np.diff(trajectory["time"]) > 0])  # event rows repeat a time
    return np.asarray(trajectory["time"])[keep], np.asarray(trajectory[name], dtype=float)[keep]


def _pieces(trajectory: dict[str, np.ndarray], section_output: str) -> list[slice]:
    """The stretches of the kept rows between the crossings inside the period."""
    if section_output not in trajectory:
        return [slice(None)]
    marks = _series(trajectory, section_output)[1]
    cuts = [0, *(np.flatnonzero(np.diff(marks) != 0) + 1), len(marks)]
    return [slice(a, b) for a, b in zip(cuts[:-1], cuts[1:]) if b - a >= 3]


def _derivative(t: np.ndarray, v: np.ndarray, pieces: list[slice]) -> np.ndarray:
    """The numerical derivative within each piece, NaN elsewhere."""
    out = np.full_like(v, np.nan)
    for piece in pieces:
        out[piece] = np.gradient(v[piece], t[piece])
    return out


def _rate_of(trajectory: dict[str, np.ndarray], name: str, others: list[str], pieces: list[slice]) -> str | None:
    """The listed state whose values are ``name``'s time derivative: integrated over each piece it gives the
    state's change within ``RATE_MATCH`` (relative RMS; integrating is robust where sampling is coarse for a
    fast motion, differentiating is not), or None."""
    t, v = _series(trajectory, name)
    change = np.concatenate([v[p] - v[p][0] for p in pieces])
    size = float(np.sqrt(np.mean(change ** 2))) if len(change) else 0.0
    if size == 0.0:
        return None
    best, error = None, RATE_MATCH
    for other in others:
        if other == name:
            continue
        r = _series(trajectory, other)[1]
        integral = np.concatenate([np.concatenate([[0.0], np.cumsum(0.5 * (r[p][1:] + r[p][:-1]) * np.diff(t[p]))])
                                   for p in pieces])
        difference = float(np.sqrt(np.mean((integral - change) ** 2))) / size
        if difference < error:
            best, error = other, difference
    return best


def portraits(result: OrbitResult) -> list[tuple[str, str | None]]:
    """(state, its rate state or None) for the panels."""
    trajectory = result.trajectory or {}
    if "time" not in trajectory or len(trajectory["time"]) < 3:
        return []
    recorded = [n for n in result.names if n in trajectory]
    scale = dict(zip(result.names, result.scale))
    pieces = _pieces(trajectory, result.section_output)
    rates = {n: _rate_of(trajectory, n, recorded, pieces) for n in recorded}
    is_rate = {r for r in rates.values() if r is not None}
    movement = {n: float(np.ptp(trajectory[n])) / scale[n] for n in recorded}
    order = sorted(recorded, key=lambda n: (rates[n] is None, n in is_rate, -movement[n]))
    return [(n, rates[n]) for n in order[:PORTRAIT_STATES]]


def write_orbit_report(path: Path, name: str, result: OrbitResult) -> None:
    trajectory = result.trajectory or {}
    panels = portraits(result)
    figure, grid = plt.subplots(2, 3, figsize=(13.0, 8.0), constrained_layout=True)
    axes = list(grid.flat)
    radius = result.spectral_radius
    title = f"{name}: {result.verdict}" + (f", spectral radius {radius:.4g}" if radius is not None else "")
    if result.approximate:
        title += " (approximate fixed point)"
    if result.caution:
        title += " (caution: the multipliers depend on the step)"
    figure.suptitle(title)

    circle = axes[0]
    angle = np.linspace(0.0, 2.0 * np.pi, 400)
    circle.plot(np.cos(angle), np.sin(angle), color="0.6", lw=1)
    if len(result.eigenvalues):
        circle.plot(result.eigenvalues.real, result.eigenvalues.imag, "x", color="C3", ms=9, mew=2,
                    label="multipliers (reduced to the section)")
        circle.legend(loc="lower left", fontsize=8)
    circle.set_aspect("equal")
    circle.set_xlim(-1.3, 1.3)
    circle.set_ylim(-1.3, 1.3)
    circle.axhline(0, color="0.85", lw=0.8)
    circle.axvline(0, color="0.85", lw=0.8)
    circle.set_title("eigenvalues of DP")
    circle.set_xlabel("Re")
    circle.set_ylabel("Im")

    newton = axes[1]
    iterations = [entry["iteration"] for entry in result.newton]
    residuals = [max(entry["residual"], 1e-300) for entry in result.newton]
    if iterations:
        newton.semilogy(iterations, residuals, "o-", color="C0")
    if result.spread:
        newton.axhline(result.spread, color="0.5", ls="--", lw=1, label=f"spread of {SPREAD_PERIODS} periods walked")
        newton.legend(fontsize=8)
    newton.set_title("Newton: max |P(x) - x| / scale")
    newton.set_xlabel("iteration")
    newton.grid(True, which="both", alpha=0.3)

    pieces = _pieces(trajectory, result.section_output) if panels else []
    for ax, (state, rate) in zip(axes[2:], panels):
        t, values = _series(trajectory, state)
        speed = _series(trajectory, rate)[1] if rate is not None else _derivative(t, values, pieces)
        for piece in pieces:
            ax.plot(values[piece], speed[piece], color="C2")
        ax.plot(values[:1], speed[:1], "o", color="C3", label="first sample after the section")
        ax.legend(fontsize=8)
        ax.set_title(f"{state} over one period")
        ax.set_xlabel(state)
        ax.set_ylabel(rate if rate is not None else f"d{state}/dt")
    for ax in axes[2 + len(panels):]:
        ax.set_axis_off()
    if not panels:
        axes[2].text(0.5, 0.5, "no trajectory recorded", ha="center", va="center")
    figure.savefig(path, dpi=90)
    plt.close(figure)

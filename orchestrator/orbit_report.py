"""orbit.png: the multipliers in the unit circle, the limit cycle's phase portraits and Newton's convergence.

Phase portraits: each of the map's states against its time derivative along one period from the fixed point
(the rate from the recorded samples, ``numpy.gradient``: a phase portrait of any plant, whatever its states
mean); the ``PORTRAIT_STATES`` recorded states that move most over the period (range in units of their scale).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from orchestrator.orbit import SPREAD_PERIODS, OrbitResult  # noqa: E402

PORTRAIT_STATES = 4  # the 2 x 3 figure's free panels


def write_orbit_report(path: Path, name: str, result: OrbitResult) -> None:
    trajectory = result.trajectory or {}
    recorded = [n for n in result.names if n in trajectory and len(trajectory[n]) > 2]
    scale = dict(zip(result.names, result.scale))
    recorded.sort(key=lambda n: -float(np.ptp(trajectory[n])) / scale[n])
    recorded = recorded[:PORTRAIT_STATES]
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

    time = trajectory.get("time")
    for ax, state in zip(axes[2:], recorded):
        values = np.asarray(trajectory[state], dtype=float)
        if time is not None and len(time) == len(values):
            keep = np.concatenate([[True], np.diff(time) > 0])  # event rows repeat a time
            t, v = np.asarray(time)[keep], values[keep]
            rate = np.gradient(v, t) if len(t) > 2 else np.zeros_like(v)
            ax.plot(v, rate, color="C2")
            ax.plot(v[:1], rate[:1], "o", color="C3", label="first sample after the section")
            ax.legend(fontsize=8)
        ax.set_title(f"{state} over one period")
        ax.set_xlabel(state)
        ax.set_ylabel(f"d{state}/dt")
    for ax in axes[2 + len(recorded):]:
        ax.set_axis_off()
    if not recorded:
        axes[2].text(0.5, 0.5, "no trajectory recorded", ha="center", va="center")
    figure.savefig(path, dpi=90)
    plt.close(figure)

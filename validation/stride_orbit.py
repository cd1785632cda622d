"""The reduced-order plant's stride map at a constant 1.1 m/s (``python -m orchestrator orbit``): its fixed point
and multipliers under each knee. The paper computed none, so there is no band: the verdict, the spectral radius,
the multipliers, and how far Newton got."""

from __future__ import annotations

from pathlib import Path

from validation.cases import Case
from validation.report import render_table

KNEES = {"damping": "damping_knee.fmu (variable damper)", "powered": "powered_knee.fmu (powered knee)"}


def stride_cases() -> list[Case]:
    return [Case(f"orbit_stride_{knee}", f"scenarios/orbit/stride_{knee}_1.1.yaml", verb="orbit") for knee in KNEES]


def _multipliers(s: dict) -> str:
    values = [complex(*v) for v in (s.get("eigenvalues") or [])[:4]]
    return ", ".join(f"{v.real:.3f}{v.imag:+.3f}j" if abs(v.imag) > 5e-4 else f"{v.real:.3f}" for v in values) or "–"


def section(cases: dict[str, Case], outs: dict[str, Path], sums: dict[str, dict]) -> list[str]:
    rows, notes = [], []
    for knee, label in KNEES.items():
        key = f"orbit_stride_{knee}"
        s = sums.get(key, {})
        verdict = s.get("verdict", "not run") + (" (approximate)" if s.get("approximate") else "")
        radius = s.get("spectral_radius")
        rows.append([label, verdict, "–" if radius is None else f"{radius:.3f}", _multipliers(s),
                     "–" if s.get("residual") is None else f"{s['residual']:.1e}",
                     "–" if s.get("step_time") is None else f"{s['step_time']:.3f} s"])
        for text in (s.get("why"), s.get("caution")):
            if text:
                notes.append(f"- {label}: {text}.")
    commands = [cases[k].command(outs[k]) for k in (f"orbit_stride_{knee}" for knee in KNEES) if k in cases]
    return ["## The reduced-order plant's stride map at 1.1 m/s (new: the paper computed none)\n",
            "The Poincaré section is the residual leg's heel strike (`human_state` becomes 124); the map's states "
            "are the plant's periodic continuous states, the human controller's per-stride adaptation (thrust "
            "gain, stride estimate) among them; the scenarios say why each state is in or out. No band.\n",
            render_table(["knee", "verdict", "spectral radius", "largest multipliers", "residual", "stride time"],
                         rows) + "\n",
            *(["\n".join(notes) + "\n"] if notes else []),
            "Commands:\n", "```sh\n" + "\n".join(commands) + "\n```\n"]

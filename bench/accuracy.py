"""Results unchanged: the benched settings against a tight-tolerance reference (bench/README.md, "Accuracy").

Closed loop: the 40 s trial at the benched settings (Model Exchange at the scenario's relative tolerance, the
Co-Simulation plant at its own ``cs.rel_tol``) and at a ladder of other tolerances, each against the Model
Exchange run at ``REFERENCE_TOLERANCE``. Every run must complete, and the means of the steady strides of each
constant-speed hold (``orchestrator.metrics.summarize``) must agree with the reference's within ``BOUNDS``.
Trajectories of the walking trial are not compared point by point: a difference at the level of the
integration tolerance moves a sampled decision (a knee-controller transition, an encoder count, a guard of the
human controller) by one sample within the first steps, and the gait then runs with a phase shift of some
tens of milliseconds that never decays (a walking gait is neutral in phase). A loss of accuracy shows in the
per-hold means; a phase shift does not.

Open loop: the hip-swing case of ``bench/cases.py`` (no sampled decisions), trajectories on the 5 ms grid
against the same case at ``REFERENCE_TOLERANCE``: the largest absolute difference of each compared signal.
"""

from __future__ import annotations

import math
import multiprocessing
import tempfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from bench.cases import Case, closed_loop_case, open_loop_scenario
from bench.openloop import COMPARED, on_grid, plant_outputs
from orchestrator.scenario import load

REFERENCE_TOLERANCE = 1e-10

# per-hold mean of the steady strides: (kind, bound); relative bounds are fractions of the reference's value
BOUNDS: dict[str, tuple[str, float]] = {
    "mean_speed_mps": ("relative", 0.01),
    "duration_s": ("relative", 0.01),
    "stance_fraction_residual": ("absolute", 0.01),
    "stance_fraction_intact": ("absolute", 0.01),
    "double_support_fraction": ("absolute", 0.01),
    "knee_flexion_peak_swing_deg": ("absolute", 1.0),
    "knee_flexion_peak_stance_deg": ("absolute", 1.0),
    "hip_height_peak_residual_stance_mm": ("absolute", 1.0),
    "hip_height_peak_intact_stance_mm": ("absolute", 1.0),
    "knee_torque_peak_Nm_per_kg": ("relative", 0.10),
    "ankle_torque_peak_Nm_per_kg": ("relative", 0.05),
    "min_toe_clearance_swing_mm": ("absolute", 2.0),
}
# open loop, largest absolute difference on the grid (rad, m, N) against the reference, per interface
OPEN_LOOP_BOUNDS: dict[str, dict[str, float]] = {
    "me": {"q.hip": 1e-4, "q.knee": 1e-4, "q.trunk_y": 1e-5, "grf_y": 1.0},
    "cs": {"q.hip": 1e-3, "q.knee": 1e-3, "q.trunk_y": 5e-4, "grf_y": 20.0},
}
# the ladder: (interface, the --set that sets its tolerance); the benched settings are the first of each
LADDER: list[tuple[str, str]] = [
    ("me", ""), ("cs", ""),
    *(("me", f"plant.relative_tolerance={t:g}") for t in (1e-6, 1e-7, 1e-8, 1e-9)),
    *(("cs", f"plant.parameters.cs.rel_tol={t:g}") for t in (1e-2, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)),
]


# perturbed runs: ME at relative tolerances spread evenly over this range around the scenario's own (a
# perturbation far below any physical one); the count of falls says how close the trial runs to the edge
PERTURBED_RUNS = 24
PERTURBED_FACTORS = (0.7, 1.3)


def hold_spread(data: dict[str, np.ndarray]) -> dict[str, dict[str, float]]:
    """Per hold (keyed as ``summarize`` keys it): the standard deviation of each metric over its steady strides."""
    from orchestrator.metrics import strides

    groups: dict[str, list[dict[str, float]]] = {}
    for stride in strides(data):
        if stride.steady and stride.speed_cmd is not None:
            groups.setdefault(f"{stride.speed_cmd:.2f}", []).append(stride.values)
    out: dict[str, dict[str, float]] = {}
    for hold, rows in groups.items():
        out[hold] = {}
        for name in rows[0]:
            column = np.array([r.get(name, math.nan) for r in rows], dtype=float)
            column = column[np.isfinite(column)]
            out[hold][name] = float(np.std(column, ddof=1)) if column.size > 1 else 0.0
    return out


def per_hold_differences(reference: dict[str, dict[str, float]], other: dict[str, dict[str, float]],
                         bounds: dict[str, tuple[str, float]] | None = None,
                         spread: dict[str, dict[str, float]] | None = None) -> dict[str, Any]:
    """For every hold of the reference and every bounded metric: the difference (relative or absolute, as its
    bound is), the worst over the holds, and whether all are within bounds (a hold missing from ``other`` fails).

    A hold of a few strides has a mean that moves with the phase the gait happens to run in, as the stride-to-
    stride spread says: with the reference's spread σ over its n strides, a difference within two standard
    errors of a difference of two such means, 2·σ·√(2/n), is within bounds as well."""
    bounds = BOUNDS if bounds is None else bounds
    worst: dict[str, float] = {}
    outside: dict[str, float] = {}
    missing = [hold for hold in reference if hold not in other]
    for hold, ref in reference.items():
        if hold in missing:
            continue
        n = max(int(ref.get("strides", 1)), 1)
        for name, (kind, bound) in bounds.items():
            a, b = ref.get(name), other[hold].get(name)
            if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
                continue
            scale = abs(a) if kind == "relative" else 1.0
            diff = abs(b - a) / scale
            sigma = (spread or {}).get(hold, {}).get(name, 0.0) / scale
            worst[name] = max(worst.get(name, 0.0), diff)
            if diff > max(bound, 2.0 * sigma * math.sqrt(2.0 / n)):
                outside[name] = round(max(outside.get(name, 0.0), diff), 6)
    return {"holds": sorted(reference), "missing_holds": missing,
            "worst": {name: round(value, 6) for name, value in sorted(worst.items())},
            "outside_bounds": outside, "within_bounds": not missing and not outside}


def _run(case: Case, folder: str) -> dict[str, Any]:
    """One run in a worker: its summary, and the per-hold means of its steady strides."""
    from bench.timing import run_case
    from orchestrator.metrics import summarize
    from orchestrator.recorder import read_csv

    out = Path(folder) / case.name
    summary = run_case(case, out)
    data = read_csv(out / "result.csv")
    return {"status": summary["status"], "end_time": round(summary["end_time"], 4),
            "wall_time": round(summary["wall_time"], 3), "holds": summarize(data), "spread": hold_spread(data),
            "grid": {name: data[name][on_grid(data["time"])].tolist() for name in COMPARED if name in data}}




def _label(interface: str, setting: str) -> str:
    return f"{interface} {setting.split('=')[-1]}" if setting else f"{interface} benched"


def closed_loop_accuracy(workers: int = 2) -> dict[str, Any]:
    reference_case = closed_loop_case("damping", "me")
    reference_case = replace(reference_case, name="reference",
                             sets=[*reference_case.sets, f"plant.relative_tolerance={REFERENCE_TOLERANCE:g}"])
    cases = [reference_case]
    for i, (interface, setting) in enumerate(LADDER):
        case = closed_loop_case("damping", interface)
        cases.append(replace(case, name=f"ladder{i}", sets=[*case.sets, *([setting] if setting else [])]))
    me = closed_loop_case("damping", "me")
    benched = load(me.scenario, list(me.sets)).relative_tolerance
    low, high = (factor * benched for factor in PERTURBED_FACTORS)
    tolerances = [low + (high - low) * i / (PERTURBED_RUNS - 1) for i in range(PERTURBED_RUNS)]
    cases += [replace(me, name=f"perturbed{i}", sets=[*me.sets, f"plant.relative_tolerance={t:.6g}"])
              for i, t in enumerate(tolerances)]
    context = multiprocessing.get_context("spawn")
    with tempfile.TemporaryDirectory(prefix="bench_accuracy_") as tmp, \
            ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        results = list(pool.map(_run, cases, [tmp] * len(cases)))
    reference = results[0]
    perturbed = results[1 + len(LADDER):]
    falls = [(t, r) for t, r in zip(tolerances, perturbed) if r["status"] != "completed"]
    runs: dict[str, Any] = {}
    for (interface, setting), case, result in zip(LADDER, cases[1:], results[1:1 + len(LADDER)]):
        differences = per_hold_differences(reference["holds"], result["holds"], spread=reference["spread"])
        entry = {"scenario": case.label, "status": result["status"], "end_time": result["end_time"],
                 "wall_time": result["wall_time"], **differences}
        entry["met"] = result["status"] == "completed" and entry["within_bounds"]
        runs[_label(interface, setting)] = entry
    return {"reference": {"scenario": reference_case.label, "status": reference["status"],
                          "end_time": reference["end_time"], "wall_time": reference["wall_time"],
                          "strides_per_hold": {h: m["strides"] for h, m in reference["holds"].items()}},
            "bounds": {name: f"{kind} {bound:g}" for name, (kind, bound) in BOUNDS.items()},
            "runs": runs, "met": reference["status"] == "completed" and all(r["met"] for r in runs.values()),
            "perturbed": {"runs": PERTURBED_RUNS, "relative_tolerances": [f"{low:g}", f"{high:g}"],
                          "interface": "me", "not_completed": len(falls),
                          "outcomes": [{"relative_tolerance": round(t, 12), "status": r["status"],
                                        "end_time": r["end_time"]} for t, r in falls]}}


def open_loop_accuracy() -> dict[str, Any]:
    from fmpy import extract

    from bench.cases import FMUS

    with tempfile.TemporaryDirectory(prefix="bench_accuracy_open_") as tmp:
        folder = Path(tmp)
        outputs = plant_outputs(extract(str(FMUS / "plant.fmu"), str(folder / "plant")))
        path = open_loop_scenario(folder, outputs)
        reference = _run(Case("reference", path, [f"plant.relative_tolerance={REFERENCE_TOLERANCE:g}"]), tmp)
        out: dict[str, Any] = {"reference": f"the open-loop case, Model Exchange at rtol {REFERENCE_TOLERANCE:g}"}
        for interface, sets in (("me", []), ("cs", ["plant.interface=co_simulation"])):
            result = _run(Case(f"open_{interface}", path, sets), tmp)
            differences = {}
            for name, values in reference["grid"].items():
                n = min(len(values), len(result["grid"][name]))
                differences[name] = float(np.max(np.abs(np.subtract(values[:n], result["grid"][name][:n]))))
            bounds = OPEN_LOOP_BOUNDS[interface]
            out[interface] = {"max_abs_difference_on_grid": differences,
                              "bounds": bounds, "met": all(differences[n] <= bounds[n] for n in bounds)}
        out["met"] = out["me"]["met"] and out["cs"]["met"]
        return out


def accuracy(workers: int = 2) -> dict[str, Any]:
    result = {"closed_loop": closed_loop_accuracy(workers), "open_loop": open_loop_accuracy()}
    result["met"] = result["closed_loop"]["met"] and result["open_loop"]["met"]
    return result

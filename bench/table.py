"""Prints the README's Performance table from bench/results.json: ``python bench/table.py [results.json]``."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def _rtf(entry: dict[str, Any]) -> str:
    """The real-time factor, and how the run ended if it did not complete (each interface may differ)."""
    r = entry["realtime_factor"]
    status = "/".join(entry["status"])
    ended = f", {status} at {entry['simulated_time']:.1f} s" if status != "completed" else ""
    return f"{r['median']:.1f}× ({r['min']:.1f}–{r['max']:.1f}{ended})"


def _case(entry: dict[str, Any]) -> str:
    scenario = entry["scenario"].split(" --set plant.interface=")[0].replace(str(ROOT) + "/", "")
    extra = [a for a in entry["scenario"].split(" --")[1:] if not a.startswith(("set plant.interface", "set report"))]
    name = scenario + ("".join(f" --{a}" for a in extra) if extra else "")
    return f"`{name.replace(str(ROOT) + '/', '')}`"


def _ladder(runs: dict[str, Any], interface: str) -> str:
    """The ladder's tolerances of one interface, from the run labels ("me 1e-06"): "1e-6…1e-9"."""
    values = [float(tolerance) for kind, tolerance in (label.split() for label in runs)
              if kind == interface and tolerance != "benched"]

    def short(value: float) -> str:
        return f"{value:.0e}".replace("e-0", "e-").replace("e+0", "e")

    return f"{short(max(values))}…{short(min(values))}" if values else "none"


def why(run: dict[str, Any]) -> str:
    """Why a ladder run misses: its fall, or the metrics outside their bounds."""
    if run["status"] != "completed":
        return f"{run['status']} at {run['end_time']:.1f} s"
    return "completes, outside the bounds in " + ", ".join(f"{name} ({value:.3g})"
                                                           for name, value in run["outside_bounds"].items())


def accuracy_lines(a: dict[str, Any]) -> list[str]:
    """The accuracy section: the benched settings and the tolerance ladder against the tight reference."""
    closed, opened = a["closed_loop"], a["open_loop"]
    runs = closed["runs"]
    failed = [f"{label}: {why(r)}" for label, r in runs.items() if not r["met"]]
    worst_me, worst_cs = runs["me benched"]["worst"], runs["cs benched"]["worst"]

    def worst(entry: dict[str, float], name: str, scale: float = 1.0) -> str:
        return f"{scale * entry.get(name, float('nan')):.2g}"

    return [
        f"Accuracy (`accuracy`, bounds in bench/accuracy.py): against the 40 s trial at ME rtol 1e-10, "
        f"{len(runs) - len(failed)} of {len(runs)} runs (the benched settings and a ladder of tolerances, ME "
        f"{_ladder(runs, 'me')}, CS `cs.rel_tol` {_ladder(runs, 'cs')}) complete with per-hold stride means within bounds"
        + (f" (not: {'; '.join(failed)})" if failed else "") + ". "
        + (f"Of {closed['perturbed']['runs']} ME runs at tolerances spread over "
           f"{'…'.join(closed['perturbed']['relative_tolerances'])}, {closed['perturbed']['not_completed']} did not "
           "complete. " if "perturbed" in closed else "")
        + "Worst per-hold differences, ME / CS as benched: "
        f"speed {worst(worst_me, 'mean_speed_mps', 100)} / {worst(worst_cs, 'mean_speed_mps', 100)} %, "
        f"stride time {worst(worst_me, 'duration_s', 100)} / {worst(worst_cs, 'duration_s', 100)} %, "
        f"residual stance {worst(worst_me, 'stance_fraction_residual', 100)} / "
        f"{worst(worst_cs, 'stance_fraction_residual', 100)} points, swing knee peak "
        f"{worst(worst_me, 'knee_flexion_peak_swing_deg')} / {worst(worst_cs, 'knee_flexion_peak_swing_deg')}°. "
        "Open loop against rtol 1e-10, largest difference on the grid, ME / CS: q.hip "
        f"{opened['me']['max_abs_difference_on_grid']['q.hip']:.1e} / "
        f"{opened['cs']['max_abs_difference_on_grid']['q.hip']:.1e} rad, q.trunk_y "
        f"{opened['me']['max_abs_difference_on_grid']['q.trunk_y']:.1e} / "
        f"{opened['cs']['max_abs_difference_on_grid']['q.trunk_y']:.1e} m."]


def table(results: dict[str, Any]) -> str:
    closed = results["closed_loop"]
    rows = ["| case | plant as Model Exchange | plant as Co-Simulation |", "|---|---|---|"]
    for label, node in (("damping knee (closed_loop.me / .cs)", closed),
                        ("socket (closed_loop.socket)", closed["socket"]),
                        ("powered knee (closed_loop.powered)", closed["powered"]),
                        ("stand-in, always stand.yaml (closed_loop.stand_in)", closed["stand_in"])):
        rows.append(f"| {label}: {_case(node['me'])} | {_rtf(node['me'])} | {_rtf(node['cs'])} |")
    lean = closed["cs_minimal_record"]
    rows.append(f"| damping, CS, only 15 columns recorded (closed_loop.cs_minimal_record) | | {_rtf(lean)} |")
    o = results["open_loop"]
    lines = ["Real-time factors (simulated / wall time of the master), median (min–max) of "
             f"{results['meta']['repetitions']} runs:", "", *rows, "",
             "| open loop: plant.fmu alone, ME, 10 s hip swing | wall time | real-time factor |", "|---|---|---|",
             f"| FMPy `simulate_fmu` | {o['fmpy_wall_time']['median']:.3f} s | "
             f"{o['fmpy_realtime_factor']['median']:.0f}× |",
             f"| orchestrator | {o['orchestrator_wall_time']['median']:.3f} s | "
             f"{o['orchestrator_realtime_factor']['median']:.0f}× |",
             f"| **orchestrator / FMPy** (open_loop.orchestrator_over_fmpy) | "
             f"**{o['orchestrator_over_fmpy']['median']:.2f}** (min {o['orchestrator_over_fmpy']['min']:.2f}) | |",
             f"| plant's CS interface alone, no master (open_loop.plant_cs_alone) | "
             f"{o['plant_cs_alone']['wall_time']['median']:.3f} s | "
             f"{o['plant_cs_alone']['realtime_factor']['median']:.0f}× |"]
    if "profile" in results:
        lines += ["", "| profile (share of the master's time) | " + " | ".join(results["profile"]) + " |",
                  "|---|" + "---|" * len(results["profile"])]
        cats = list(next(iter(results["profile"].values()))["share"])
        for cat in cats:
            cells = [f"{100 * p['share'][cat]:.0f} %" for p in results["profile"].values()]
            if any(c != "0 %" for c in cells):
                lines.append(f"| {cat} | " + " | ".join(cells) + " |")
        me = results["profile"].get("me", {})
        cs = results["profile"].get("cs", {})
        lines.append(f"| RHS evaluations per simulated s | {me.get('rhs_per_simulated_s', '')} "
                     f"({me.get('rhs_callback_us', '')} µs each) | {cs.get('rhs_per_simulated_s', '')} |")
    if "scaling" in results:
        s = results["scaling"]
        lines += ["", f"Scaling, {s['runs']} independent runs of closed_loop.me: 1 worker "
                  f"{s['workers_1']['runs_per_s']:.2f} runs/s, 2 workers {s['workers_2']['runs_per_s']:.2f} runs/s "
                  f"(×{s['workers_2']['speedup_vs_1']:.2f})."]
    if "accuracy" in results:
        lines += ["", *accuracy_lines(results["accuracy"])]
    meta = results["meta"]
    lines += ["", f"Measured {meta['date']} at {meta['commit'][:7]} on {meta['cpu_count']} cores, load average "
              f"{meta['load_average_at_start'][0]:.1f} at the start (a shared machine: other runs slow every number)."]
    return "\n".join(lines)


if __name__ == "__main__":
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "bench" / "results.json"
    print(table(json.loads(path.read_text())))

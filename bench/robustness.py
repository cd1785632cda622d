"""How close the 40 s trial runs to a fall: the trial under tiny perturbations, counting the runs that fall.

python bench/robustness.py [--runs 100] [--workers 2] [--set KEY=VALUE ...] [--out FILE.json]

The perturbation is the integrator's tolerance, spread log-evenly over three ranges (Model Exchange at relative
tolerances 3e-7…3e-6 and 1e-9…1e-7, Co-Simulation at ``cs.rel_tol`` 1e-7…1e-2; 100, 60 and 60 runs by default):
each run is a trajectory that differs from the others at the level of the integration error only, far below any
physical disturbance. A gait with margin completes all of them. ``--set`` applies the same overrides to every run,
e.g. ``--set controllers.knee.parameters.stance_exit_duration=0 --set controllers.knee.parameters.stance_flexion_gain=0``
for the damping knee without its recovery rules. Not part of ``make bench`` (220 runs take about two minutes on
two workers); the README quotes its result.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.cases import Case, closed_loop_case  # noqa: E402

# (interface, the --set key of its tolerance, low, high, default number of runs)
RANGES: list[tuple[str, str, float, float, int]] = [
    ("me", "plant.relative_tolerance", 3e-7, 3e-6, 100),
    ("me", "plant.relative_tolerance", 1e-9, 1e-7, 60),
    ("cs", "plant.parameters.cs.rel_tol", 1e-7, 1e-2, 60),
]


def log_spread(low: float, high: float, n: int) -> list[float]:
    return [low * (high / low) ** (i / max(n - 1, 1)) for i in range(n)]


def _run(case: Case) -> dict[str, Any]:
    from bench.timing import run_case

    summary = run_case(replace(case, sets=[*case.sets, "record=[fallen]"]))
    return {"status": summary["status"], "end_time": round(summary["end_time"], 3)}


def robustness(runs_scale: float = 1.0, workers: int = 2, sets: list[str] | None = None) -> dict[str, Any]:
    cases: list[Case] = []
    labels: list[tuple[int, float]] = []
    for k, (interface, key, low, high, n) in enumerate(RANGES):
        base = closed_loop_case("damping", interface)
        for tolerance in log_spread(low, high, max(int(round(n * runs_scale)), 2)):
            cases.append(replace(base, name=f"r{len(cases)}", sets=[*base.sets, *(sets or []), f"{key}={tolerance:.6g}"]))
            labels.append((k, tolerance))
    context = multiprocessing.get_context("spawn")
    with tempfile.TemporaryDirectory(prefix="bench_robustness_"), \
            ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        results = list(pool.map(_run, cases))
    out: dict[str, Any] = {"scenario": "scenarios/walk_40s_damping.yaml", "sets": sets or [], "ranges": []}
    for k, (interface, key, low, high, _) in enumerate(RANGES):
        mine = [(t, r) for (j, t), r in zip(labels, results) if j == k]
        falls = [{"tolerance": float(f"{t:.6g}"), "status": r["status"], "end_time": r["end_time"]}
                 for t, r in mine if r["status"] != "completed"]
        out["ranges"].append({"interface": interface, "tolerance_key": key, "from": low, "to": high,
                              "runs": len(mine), "not_completed": len(falls), "outcomes": falls})
    out["runs"] = len(results)
    out["not_completed"] = sum(r["not_completed"] for r in out["ranges"])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=float, default=1.0, help="scale of the default run counts (0.5: half)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    result = robustness(args.runs, args.workers, args.sets)
    for r in result["ranges"]:
        outcomes = ", ".join(f"{o['status']} at {o['end_time']:g} s" for o in r["outcomes"])
        print(f"{r['interface']} {r['tolerance_key']} {r['from']:g}…{r['to']:g}: {r['not_completed']} of {r['runs']} "
              f"did not complete" + (f" ({outcomes})" if outcomes else ""))
    print(f"in all: {result['not_completed']} of {result['runs']}")
    if args.out:
        args.out.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()

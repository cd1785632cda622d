"""The master's own time per communication step of a Co-Simulation run: wall time minus the plant's doStep.

    python -m bench.overhead [--runs N] [--set KEY=VALUE ...]

Runs ``scenarios/walk_40s_damping.yaml`` with the plant as Co-Simulation (report off) N times in this process,
timing the plant's doStep: inside the master's C loop by its own timing (``orchestrator.csloop``, which adds a
little to every step), or around ``CsPlant.advance`` when the Python loop runs (so does that timer). Prints
one line per run and the medians: wall time, doStep, the rest, the rest per step, the real-time factor. Not part of ``make bench``; for before/after comparisons, interleave runs of the two trees.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "walk_40s_damping.yaml"


def timed_runs(runs: int, sets: list[str]) -> list[dict[str, Any]]:
    from orchestrator import csloop, plant
    from orchestrator.runner import run_scenario

    spent = [0.0]
    original = plant.CsPlant.advance

    def advance(self: plant.CsPlant, t_next: float, on_event: Any = None) -> Any:
        started = time.perf_counter()
        try:
            return original(self, t_next, on_event)
        finally:
            spent[0] += time.perf_counter() - started

    plant.CsPlant.advance = advance  # type: ignore[method-assign]
    out = []
    try:
        for _ in range(runs):
            spent[0] = 0.0
            with tempfile.TemporaryDirectory(prefix="bench_overhead_") as tmp, csloop.timed() as loops:
                summary = run_scenario(SCENARIO, Path(tmp) / "run", ["plant.interface=co_simulation", "report=false",
                                                                     *sets], progress=False)
            wall = summary["wall_time"]
            spent[0] += sum(loop.seconds["plant_cs_doStep"] for loop in loops)
            out.append({"wall": wall, "do_step": spent[0], "rest": wall - spent[0], "steps": summary["steps"],
                        "simulated": summary["end_time"] - summary["start_time"], "status": summary["status"]})
    finally:
        plant.CsPlant.advance = original  # type: ignore[method-assign]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    results = timed_runs(args.runs, args.sets)
    for r in results:
        print(f"{r['status']:9s} wall {r['wall']:.3f} s  doStep {r['do_step']:.3f} s  rest {r['rest']:.3f} s "
              f"({1e6 * r['rest'] / r['steps']:.1f} us/step)  {r['simulated'] / r['wall']:.0f}x")
    median = {key: statistics.median(r[key] for r in results) for key in ("wall", "do_step", "rest")}
    steps, simulated = results[0]["steps"], results[0]["simulated"]
    print(f"median    wall {median['wall']:.3f} s  doStep {median['do_step']:.3f} s  rest {median['rest']:.3f} s "
          f"({1e6 * median['rest'] / steps:.1f} us/step)  {simulated / median['wall']:.0f}x real time")


if __name__ == "__main__":
    main()

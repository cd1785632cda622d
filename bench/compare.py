"""Before/after on a drifting machine: the 40 s trial on two FMU folders, runs paired and alternating.

    python -m bench.compare BEFORE_DIR AFTER_DIR [--pairs N] [--interface cs|me] [--set KEY=VALUE ...]
                            [--supervise-after]

Each folder holds plant.fmu and the knee FMUs (e.g. a copy of fmus/ before a change). The runs go in one
process, BEFORE and AFTER alternating (the order swapped every pair), so that a slow spell of the machine
falls on both; the result is the median and quartiles of the per-pair ratios AFTER / BEFORE of the master's
wall time, besides each folder's minimum and median. Not part of ``make bench``: it answers "did this change
make the run faster", which the machine's drift between runs minutes apart hides in two separate
benches. ``--supervise-after``: every run is a command, timed whole (``python -m orchestrator run``: start,
loading, the master, the summary, the end), BEFORE's with ``--no-supervise`` and AFTER's supervised as the command
line runs it (``orchestrator.supervise``), so that the ratio with the same folder on both sides is the
supervision's cost.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench.cases import INTERFACES, SCENARIOS, Case
from bench.timing import run_case

SCENARIO = SCENARIOS / "walk_40s_damping.yaml"


def paired_ratios(before: list[float], after: list[float]) -> dict[str, float]:
    """Median and quartiles of after[i] / before[i]."""
    if len(before) != len(after) or len(before) < 2:
        raise ValueError("compare needs at least two pairs of runs")
    ratios = [a / b for b, a in zip(before, after)]
    q1, median, q3 = statistics.quantiles(ratios, n=4)
    return {"median": statistics.median(ratios), "q1": q1, "q3": q3}


def run_pairs(folders: tuple[Path, Path], pairs: int, interface: str, sets: list[str],
              supervise_after: bool = False) -> dict[Path, list[float]]:
    cases = {folder: Case(folder.name, SCENARIO, [f"plant.interface={INTERFACES[interface]}", "report=false",
                                                  f"plant.fmu={folder / 'plant.fmu'}",
                                                  f"controllers.knee.fmu={folder / 'damping_knee.fmu'}", *sets])
             for folder in folders}
    sides = {0: "before", 1: "after"}
    walls: dict[str, list[float]] = {side: [] for side in sides.values()}
    for k in range(pairs):
        for i in (0, 1) if k % 2 == 0 else (1, 0):
            if supervise_after:
                walls[sides[i]].append(_command_wall(cases[folders[i]], supervised=i == 1))
                continue
            summary = run_case(cases[folders[i]])
            if summary["status"] != "completed":
                raise SystemExit(f"compare: {folders[i]}: the run did not complete: {summary.get('reason')}")
            walls[sides[i]].append(summary["wall_time"])
    return walls


def _command_wall(case: Case, supervised: bool) -> float:
    """The wall time of ``python -m orchestrator run`` of the case, as a whole command."""
    with tempfile.TemporaryDirectory(prefix="bench_") as out:
        command = [sys.executable, "-m", "orchestrator", "run", str(case.scenario), "--out", out, "--no-progress",
                   *(a for s in case.sets for a in ("--set", s)), *(a for c in case.controllers for a in ("--controller", c)),
                   *([] if supervised else ["--no-supervise"])]
        started = time.perf_counter()
        done = subprocess.run(command, capture_output=True, text=True)
        wall = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f"compare: {' '.join(command)}: {done.stdout}{done.stderr}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--pairs", type=int, default=20)
    parser.add_argument("--interface", choices=sorted(INTERFACES), default="cs")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--supervise-after", action="store_true",
                        help="run AFTER supervised and time every run whole (the supervision's cost)")
    args = parser.parse_args()
    folders = (args.before.resolve(), args.after.resolve())
    for folder in folders:
        if not (folder / "plant.fmu").is_file():
            raise SystemExit(f"compare: {folder}: no plant.fmu there")
    walls = run_pairs(folders, args.pairs, args.interface, args.sets, args.supervise_after)
    for name, folder in zip(("before", "after"), folders):
        values = walls[name]
        print(f"{name:6s} {folder}: min {min(values):.4f} s  median {statistics.median(values):.4f} s")
    ratio: dict[str, Any] = paired_ratios(walls["before"], walls["after"])
    print(f"after / before, per pair: median {ratio['median']:.3f} (quartiles {ratio['q1']:.3f}–{ratio['q3']:.3f})")


if __name__ == "__main__":
    main()

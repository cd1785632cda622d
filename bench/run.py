"""``make bench``: the benchmarks -> bench/results.json (see bench/README.md for the keys)."""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

sys.path[0] = str(Path(__file__).resolve().parent.parent)  # the repository, not bench/ (no shadowing)

from bench.cases import FMUS, ROOT, VARIANTS, closed_loop_case  # noqa: E402
from bench.accuracy import accuracy  # noqa: E402
from bench.biped import biped  # noqa: E402
from bench.orbit import orbit  # noqa: E402
from bench.openloop import open_loop, plant_cs_alone  # noqa: E402
from bench.costs import breakdown  # noqa: E402
from bench.scaling import scaling  # noqa: E402
from bench.timing import case_entry  # noqa: E402

TARGETS = {"closed_loop.me.realtime_factor": (">=", 30.0), "closed_loop.cs.realtime_factor": (">=", 200.0),
           "open_loop.orchestrator_over_fmpy": ("<=", 1.3), "biped.healthy_slowest": (">=", 200.0),
           "orbit.biped_healthy_s2.wall_time": ("<=", 30.0), "orbit.stride_damping.wall_time": ("<=", 300.0)}


def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def _meta(repetitions: int) -> dict[str, Any]:
    import fmpy
    import numpy

    from orchestrator.fmu import sha256_of

    return {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "commit": _git("rev-parse", "HEAD"), "dirty": bool(_git("status", "--porcelain", "orchestrator", "bench")),
            "host": platform.node(), "machine": platform.machine(), "cpu_count": os.cpu_count(),
            "python": platform.python_version(), "fmpy": fmpy.__version__, "numpy": numpy.__version__,
            "repetitions": repetitions, "load_average_at_start": [round(v, 2) for v in os.getloadavg()],
            "fmus": {p.name: sha256_of(p) for p in sorted(FMUS.glob("*.fmu"))}, "fmu_folder": str(FMUS)}


def _targets(results: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, (op, bound) in TARGETS.items():
        node: Any = results
        try:
            for part in key.split("."):
                node = node[part]
        except KeyError:  # that part of the bench was skipped
            continue
        value = node["median"]
        met = value >= bound if op == ">=" else value <= bound
        out[key] = {"target": f"{op} {bound}", "median": value, "min": node["min"], "met": met}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=ROOT / "bench" / "results.json")
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--scaling-runs", type=int, default=6)
    parser.add_argument("--skip", action="append", default=[], choices=["closed_loop", "open_loop", "profile", "scaling", "accuracy", "biped", "orbit"])
    args = parser.parse_args(argv)
    started = time.perf_counter()
    results: dict[str, Any] = {"meta": _meta(args.repetitions)}

    if "closed_loop" not in args.skip:
        closed: dict[str, Any] = {}
        for variant in VARIANTS:
            for interface in ("me", "cs"):
                case = closed_loop_case(variant, interface)
                print(f"closed loop {case.name}: {case.label}", flush=True)
                entry = case_entry(case, args.repetitions)
                print(f"  realtime factor median {entry['realtime_factor']['median']}x", flush=True)
                if variant == "damping":
                    closed[interface] = entry  # closed_loop.me / closed_loop.cs: the damping knee
                else:
                    closed.setdefault(variant, {})[interface] = entry
        for interface in ("me", "cs"):  # the stand-in always: a completed run whatever the walking trial does
            case = closed_loop_case("damping", interface, stand_in=True)
            print(f"closed loop {case.name}: {case.label}", flush=True)
            closed.setdefault("stand_in", {})[interface] = case_entry(case, args.repetitions)
        lean = closed_loop_case("damping", "cs")
        lean.name = "damping.cs.minimal_record"
        lean.sets = [*lean.sets, "record=[knee_angle, knee.knee_damping_cmd, knee.state]"]
        print(f"closed loop {lean.name}: {lean.label}", flush=True)
        closed["cs_minimal_record"] = case_entry(lean, args.repetitions)
        closed["cs_minimal_record"]["note"] = ("as closed_loop.cs, recording only the metric signals (result.csv "
                                               "formatting costs about 0.3 us per value)")
        results["closed_loop"] = closed
    if "open_loop" not in args.skip:
        print("open loop: FMPy simulate_fmu vs the orchestrator", flush=True)
        results["open_loop"] = open_loop(args.repetitions)
        results["open_loop"]["plant_cs_alone"] = plant_cs_alone(args.repetitions)
        print(f"  orchestrator / FMPy median {results['open_loop']['orchestrator_over_fmpy']['median']}", flush=True)
    if "profile" not in args.skip:
        results["profile"] = {}
        for interface in ("me", "cs"):
            case = closed_loop_case("damping", interface)
            print(f"profile {case.name}", flush=True)
            results["profile"][interface] = breakdown(case)
    if "scaling" not in args.skip:
        case = closed_loop_case("damping", "me")
        print(f"scaling: {args.scaling_runs} runs of {case.name} on 1 and 2 workers", flush=True)
        results["scaling"] = scaling(case, args.scaling_runs)
    if "biped" not in args.skip:
        results["biped"] = biped(args.repetitions)
    if "orbit" not in args.skip:
        results["orbit"] = orbit(args.repetitions)
    if "accuracy" not in args.skip:
        print("accuracy: the benched settings and a tolerance ladder against a tight-tolerance reference", flush=True)
        results["accuracy"] = accuracy()
    if "closed_loop" not in args.skip and "open_loop" not in args.skip:
        results["targets"] = _targets(results)
        if "accuracy" in results:
            results["targets"]["results_unchanged"] = {
                "target": "every run completes and stays within the bounds of bench/accuracy.py",
                "met": results["accuracy"]["met"]}
    results["meta"]["bench_wall_time_s"] = round(time.perf_counter() - started, 1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {args.out}")
    for key, target in results.get("targets", {}).items():
        value = f"median {target['median']} " if "median" in target else ""
        print(f"  {key}: {value}(target {target['target']}): {'met' if target['met'] else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

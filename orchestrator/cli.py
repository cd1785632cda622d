"""Command line: ``python -m orchestrator run | sweep | orbit | validate | info``.

Exit codes: 0 completed (run, every variant of a sweep), valid (validate) or a verdict (orbit: stable or
unstable); 1 the run (a variant) fell or failed, or orbit found no fixed point; 2 a user mistake (scenario, FMU file, arguments), printed as one message without a traceback.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path
from typing import Any

from orchestrator.errors import UserError


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m orchestrator", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="run a scenario and write result.csv, summary.json, report.png")
    sweep = commands.add_parser("sweep", help="run a scenario for every combination of values (--vary), in "
                                "parallel, and tabulate status and gait metrics in sweep.csv")
    validate = commands.add_parser("validate", help="check a scenario, its wiring and that its FMUs load and instantiate, without running")
    orbit = commands.add_parser("orbit", help="find the scenario's periodic orbit (its orbit: block): the Poincaré "
                                "map's fixed point, its eigenvalues and the stability verdict, into orbit.json and "
                                "orbit.png")
    for sub in (run, sweep, orbit, validate):
        sub.add_argument("scenario", type=Path)
        sub.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                         help="override a scenario value (dotted key), e.g. stop_time=20")
        sub.add_argument("--controller", dest="controllers", action="append", default=[], metavar="NAME=FMU",
                         help="swap the FMU of controller NAME")
    run.add_argument("--out", type=Path, default=None, help="results folder (default results/<scenario name>)")
    progress = run.add_mutually_exclusive_group()
    progress.add_argument("--progress", dest="progress", action="store_true", default=None,
                          help="show progress even when stderr is not a terminal")
    progress.add_argument("--no-progress", dest="progress", action="store_false")
    run.add_argument("--call-timeout", type=float, default=10.0, metavar="SECONDS",
                     help="an FMI call that has not returned after this wall time hangs: the run is killed and "
                     "fails naming the FMU and the call (0: no limit; default 10)")
    run.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                     help="the whole run's wall-time limit: killed and failed after it (default: none)")
    run.add_argument("--no-supervise", dest="supervise", action="store_false",
                     help="run in this process, unwatched (for a debugger): an FMU that crashes ends the command")
    sweep.add_argument("--vary", dest="axes", action="append", required=True, metavar="KEY=[V1,V2,...]",
                       help="a key as for --set and a YAML list of its values; several --vary: all combinations")
    sweep.add_argument("--out", type=Path, default=None,
                       help="sweep folder: NNN/ per variant and sweep.csv (default results/<scenario name>_sweep)")
    sweep.add_argument("--workers", type=int, default=None, help="worker processes (default: the CPU count)")
    sweep.add_argument("--report", action="store_true", help="also draw every variant's report.png")
    sweep.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                       help="a variant still running after this wall time is a hang: killed and failed")
    orbit.add_argument("--out", type=Path, default=None,
                       help="results folder (default results/<scenario name>_orbit)")
    orbit.add_argument("--workers", type=int, default=None,
                       help="processes evaluating the Jacobians' columns (default: the CPU count; 1: in this "
                       "process)")
    orbit.add_argument("--basin", type=int, default=0, metavar="N",
                       help="also run N perturbations of growing size from the fixed point (seeded by the "
                       "scenario's seed) and report the largest that returns")
    info = commands.add_parser("info", help="list an FMU's ports with causality, type, unit and default")
    info.add_argument("fmu", type=Path)
    return parser


def _run_supervised(args: argparse.Namespace) -> int:
    """``run`` in a watched child process (``supervise``), forked before anything heavy is imported here."""
    from orchestrator.supervise import Limits, recover, supervise

    if args.call_timeout < 0 or (args.timeout is not None and args.timeout <= 0):
        raise UserError(f"--call-timeout {args.call_timeout:g} / --timeout {args.timeout}: expected seconds > 0 "
                        "(--call-timeout 0: no limit)")

    def work() -> int:  # in the child, which prints its own outcome
        try:
            return _run(args)
        except UserError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2

    ended = supervise(work, Limits(args.call_timeout or None, args.timeout))
    if ended.why is None:
        return ended.code if ended.code is not None else 1
    summary = recover(ended)
    if summary is None:
        print(f"failed: {ended.why}")
        return 1
    _print_summary(summary, ended.page.results_folder())
    return 1


def _run(args: argparse.Namespace) -> int:
    from orchestrator.runner import run_scenario, terminate

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        summary = run_scenario(args.scenario, args.out, args.sets, args.controllers, args.progress)
    finally:
        signal.signal(signal.SIGTERM, previous)
    return _print_summary(summary, args.out)


def _print_summary(summary: dict[str, Any], out: Path | None) -> int:
    out = out if out is not None else Path("results") / summary["scenario"]
    line = (f"{summary['status']}: {summary['scenario']} to t = {summary['end_time']:.3f} s in "
            f"{summary['wall_time']:.2f} s wall ({summary['realtime_factor']}x real time); results in {out}")
    print(line)
    if summary.get("reason"):
        print(f"reason: {summary['reason']}")
    for warning in summary.get("warnings", []):
        print(f"warning: {warning}", file=sys.stderr)
    return 0 if summary["status"] == "completed" else 1


def _sweep(args: argparse.Namespace) -> int:
    from orchestrator.sweep import TABLE, Variant, parse_axis, run_sweep

    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers {args.workers}: expected a whole number >= 1")
    axes = [parse_axis(text) for text in args.axes]

    def done(variant: Variant, summary: dict[str, Any], finished: int, total: int) -> None:
        wall = summary.get("wall_time")
        timing = f" in {wall:.2f} s wall" if isinstance(wall, (int, float)) else ""
        fell = f" at {summary['fall_time']:.3f} s" if summary.get("fall_time") is not None else ""
        print(f"[{finished}/{total}] {variant.folder} {variant.label}: {summary.get('status')}{fell}{timing}",
              flush=True)

    try:
        result = run_sweep(args.scenario, axes, args.out, args.sets, args.controllers, args.workers, args.report,
                           on_done=done, timeout=args.timeout)
    except KeyboardInterrupt:  # before the first variant ran
        print("sweep: interrupted by the user before any variant ran", file=sys.stderr)
        return 1
    rows = result.rows
    counts = {s: sum(r["status"] == s for r in rows) for s in ("completed", "fell", "failed")}
    stopped = f" (interrupted by the user: {result.total - len(rows)} not run)" if result.interrupted else ""
    print(f"sweep: {len(rows)} of {result.total} variants, {counts['completed']} completed, {counts['fell']} fell, "
          f"{counts['failed']} failed{stopped}; table in {result.folder / TABLE}")
    return 0 if counts["completed"] == result.total else 1


def _orbit(args: argparse.Namespace) -> int:
    from orchestrator.orbit_run import analyse

    if args.basin < 0:
        raise UserError(f"--basin {args.basin}: expected a number of perturbations >= 0")
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    if workers < 1:
        raise UserError(f"--workers {args.workers}: expected a number of processes >= 1")
    from orchestrator.runner import terminate

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        summary = analyse(args.scenario, args.out, args.sets, args.controllers, args.basin,
                          progress=lambda text: print(text, file=sys.stderr), workers=workers)
    finally:
        signal.signal(signal.SIGTERM, previous)
    out = args.out if args.out is not None else Path("results") / f"{summary['scenario']}_orbit"
    radius = summary["spectral_radius"]
    print(f"{summary['verdict']}: {summary['scenario']}" + (f", spectral radius {radius:.4g}" if radius is not None
                                                            else "") + f"; results in {out}")
    if summary["why"]:
        print(f"  {summary['why']}")
    if summary["caution"]:
        print(f"  caution: {summary['caution']}")
    if summary["fixed_point"]:
        print("  fixed point: " + ", ".join(f"{n} {v:.6g}" for n, v in summary["fixed_point"].items()))
        print("  multipliers: " + ", ".join(f"{complex(re, im):.4g}" if im else f"{re:.4g}"
                                            for re, im in summary["eigenvalues"]))
    if summary.get("basin"):
        print(f"  basin: every perturbation up to {summary['basin']['radius']:.3g} (scaled) returned within "
              f"{summary['basin']['periods']} periods")
    for warning in summary["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    return 0 if summary["verdict"] in ("stable", "unstable") else 1


def _validate(args: argparse.Namespace) -> int:
    from orchestrator.runner import cleanup, prepare
    from orchestrator.scenario import load

    from orchestrator.fmu_check import check_runnable

    scenario = load(args.scenario, args.sets, args.controllers)
    checked = prepare(scenario)
    try:
        # "valid" means runnable: every FMU's binary loads, exports what its interface needs and instantiates
        fmus = [("plant", checked.plant, scenario.plant_interface),
                *((name, c.fmu, "co_simulation") for name, c in checked.controllers.items())]
        problems = [f"{name}: {problem}" for name, fmu, interface in fmus for problem in check_runnable(fmu, interface)]
        if problems:
            raise UserError(f"{args.scenario}: not runnable: " + "; ".join(problems))
        print(f"{args.scenario}: valid")
        print(f"  plant: {checked.plant.path.name} ({scenario.plant_interface})")
        for name, c in checked.controllers.items():
            print(f"  controller {name}: {c.fmu.path.name}, step {c.step} s, actuation delay {c.actuation_delay}, "
                  f"output timing {c.output_timing}")
        print(f"  base step {checked.base_step} s, {checked.n_steps} steps to {scenario.stop_time} s")
        for link in checked.links:
            conversion = "" if (link.gain, link.offset) == (1.0, 0.0) else f"  (x {link.gain:g} + {link.offset:g})"
            sensed = "  [sensor chain]" if link.sensed and link.source_port.name in scenario.sensors else ""
            print(f"  {link.label}{conversion}{sensed}")
        for name in checked.intent_ports:
            print(f"  intent -> plant.{name}")
        for warning in checked.warnings:
            print(f"  warning: {warning}")
        from fmpy.validation import validate_fmu

        for name, fmu in [("plant", checked.plant), *((n, c.fmu) for n, c in checked.controllers.items())]:
            for problem in validate_fmu(str(fmu.unzipdir)):
                print(f"  warning: {name} ({fmu.path.name}): fmpy validate: {problem}")
    finally:
        cleanup(checked)
    return 0


def _info(args: argparse.Namespace) -> int:
    from orchestrator.fmu import open_fmu

    fmu = open_fmu(args.fmu)
    try:
        d = fmu.description
        interfaces = [name for name, present in (("ModelExchange", fmu.has_model_exchange),
                                                 ("CoSimulation", fmu.has_co_simulation)) if present]
        print(f"{fmu.path.name}: {d.modelName} (FMI {d.fmiVersion}, {', '.join(interfaces)})")
        if d.description:
            print(f"  {d.description}")
        print(f"  generated by {d.generationTool}; guid {d.guid}")
        if d.defaultExperiment is not None:
            e = d.defaultExperiment
            print(f"  default experiment: start {e.startTime}, stop {e.stopTime}, step {e.stepSize}, "
                  f"tolerance {e.tolerance}")
        if fmu.has_co_simulation:
            print(f"  variable communication step: {'yes' if fmu.variable_step else 'no'}")
        if fmu.has_model_exchange:
            print(f"  continuous states: {d.numberOfContinuousStates}, event indicators: "
                  f"{d.numberOfEventIndicators}")
        rows = [(p.name, p.causality, p.variability, p.type, p.unit or "", "" if p.start is None else p.start,
                 p.description or "") for p in fmu.ports.values()]
        order = {"input": 0, "output": 1, "parameter": 2, "calculatedParameter": 3, "local": 4, "independent": 5}
        rows.sort(key=lambda r: order.get(r[1], 9))
        header = ("name", "causality", "variability", "type", "unit", "default", "description")
        widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(6)]
        print("  " + "  ".join(str(h).ljust(w) for h, w in zip(header, widths)) + "  " + header[6])
        for row in rows:
            print("  " + "  ".join(str(v).ljust(w) for v, w in zip(row, widths)) + "  " + row[6])
    finally:
        fmu.cleanup()
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            return _run_supervised(args) if args.supervise else _run(args)
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "validate":
            return _validate(args)
        if args.command == "orbit":
            return _orbit(args)
        return _info(args)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2

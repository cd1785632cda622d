"""Runs a scenario end to end: FMUs, checks, the master, result.csv, summary.json, report.png."""

from __future__ import annotations

import dataclasses
import json
import math
import platform
import time as wallclock
from collections import Counter
from pathlib import Path
from typing import Any

from orchestrator import beacon, biped_metrics, metrics
from orchestrator.errors import FmuError, ScenarioError, Terminated, UserError
from orchestrator.fmu import FmuFile, open_fmu
from orchestrator.master import Master, RunResult
from orchestrator.progress import Progress
from orchestrator.recorder import Recorder, SharedRows
from orchestrator.results_folder import claim, write_atomic
from orchestrator.scenario import Scenario, load, resolved_yaml
from orchestrator.wiring import PLANT, Plan, plan


def open_fmus(scenario: Scenario) -> tuple[FmuFile, dict[str, FmuFile]]:
    """Opens the plant and the controllers; a bad file is a ScenarioError naming its key."""
    opened: list[FmuFile] = []
    try:
        try:
            plant = open_fmu(scenario.plant_fmu)
        except FmuError as exc:
            raise ScenarioError(scenario.file, "plant.fmu", str(exc), "an FMI 2.0 FMU file") from None
        opened.append(plant)
        controllers: dict[str, FmuFile] = {}
        for name, spec in scenario.controllers.items():
            try:
                controllers[name] = open_fmu(spec.fmu)
            except FmuError as exc:
                raise ScenarioError(scenario.file, f"controllers.{name}.fmu", str(exc), "an FMI 2.0 FMU file") from None
            opened.append(controllers[name])
        return plant, controllers
    except BaseException:
        for fmu in opened:
            fmu.cleanup()
        raise


def prepare(scenario: Scenario) -> Plan:
    plant, controllers = open_fmus(scenario)
    try:
        run_plan = plan(scenario, plant, controllers)
    except BaseException:
        close_fmus(plant, controllers)
        raise
    needed = biped_metrics.METRIC_SIGNALS if biped_metrics.is_biped(plant.ports) else metrics.METRIC_SIGNALS
    for name in needed:  # the gait metrics need these even if not asked for
        if name not in run_plan.record and name in plant.ports and plant.ports[name].type in ("Real", "Boolean"):
            run_plan.record.append(name)
    return run_plan


def _fmu_entry(fmu: FmuFile, interface: str) -> dict[str, Any]:
    d = fmu.description
    return {"path": str(fmu.path), "sha256": fmu.sha256, "model_name": d.modelName, "guid": d.guid,
            "generation_tool": d.generationTool, "interface": interface}


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    return value


def read_summary(path: Path) -> dict[str, Any]:
    with path.open() as handle:
        return json.load(handle)


def terminate(signum: int, frame: Any) -> None:
    """SIGTERM's handler during a run: the run ends as an interrupted one (summary.json, every row so far; the C
    loop sees it at its next return to Python, at most a block of rows or flush_seconds later)."""
    raise Terminated()


def write_summary(path: Path, summary: dict[str, Any]) -> None:
    """Written atomically: a reader sees the old summary or the new one, never half of one."""
    write_atomic(path, json.dumps(_clean(summary), indent=2) + "\n")


def failure_summary(reason: str, scenario_name: str | None = None) -> dict[str, Any]:
    """The summary of a run that could not start (scenario or FMU problem)."""
    return {"status": "failed", "reason": reason, "scenario": scenario_name, "fall_time": None, "wall_time": 0.0,
            "realtime_factor": None, "end_time": None, "fmus": {}, "metrics": {}}


def _start_value(run: Plan, name: str) -> Any:
    port = run.plant.ports.get(name)
    if port is None or port.start is None:
        return None
    if port.type == "Boolean":
        return port.start.lower() in ("true", "1")
    try:
        return float(port.start)
    except ValueError:
        return None


def biped_targets(run: Plan, initial_values: dict[str, Any]) -> tuple[float | None, bool | None]:
    """The biped's vbar (``human.p_hip.a6``) and whether its prosthesis is on: the values the plant reports
    after its initialization (the master reads them: the FMU resolves the subject's defaults there); failing
    that, the scenario's value, or the FMU's start value when the scenario sets neither it nor ``subject``
    (the start values are subject 1's)."""
    out: list[Any] = []
    for name in (biped_metrics.VBAR_PARAMETER, biped_metrics.PROSTHESIS_PARAMETER):
        if name in initial_values:
            value = initial_values[name]
        elif name in run.plant_parameters:
            value = run.plant_parameters[name]
        elif "subject" not in run.plant_parameters or name == biped_metrics.PROSTHESIS_PARAMETER:
            value = _start_value(run, name)
        else:
            value = None
        out.append(value)
    vbar, prosthesis = out
    return (float(vbar) if isinstance(vbar, (int, float)) else None,
            bool(prosthesis) if prosthesis is not None else None)


def run_plan(run: Plan, out_dir: Path, progress: bool | None = None) -> dict[str, Any]:
    """Runs a checked plan, writing everything into ``out_dir``; returns the summary."""
    folder = claim(out_dir)
    try:
        return run_claimed(run, out_dir, progress)
    finally:
        folder.release()


def run_claimed(run: Plan, out_dir: Path, progress: bool | None) -> dict[str, Any]:
    """The run into its claimed folder: scenario.yaml, result.csv, summary.json, report.png. Supervised
    (``supervise``), the rows also go to the supervisor's shared memory, and it learns the folder."""
    scenario = run.scenario
    write_atomic(out_dir / "scenario.yaml", resolved_yaml(scenario))
    page = beacon.installed()
    if page is not None:
        beacon.results_folder(out_dir)
    shared = SharedRows(page.rows_memory, len(run.record) + 1) if page is not None else None
    try:
        recorder = Recorder(out_dir / "result.csv", run.record, shared=shared)
    except OSError as exc:
        raise UserError(f"{out_dir / 'result.csv'}: cannot write it: {exc.strerror or exc}") from None
    display = Progress(enabled=progress)
    started = wallclock.perf_counter()
    biped = biped_metrics.is_biped(run.plant.ports)
    master = Master(run, recorder, display,
                    [biped_metrics.VBAR_PARAMETER, biped_metrics.PROSTHESIS_PARAMETER] if biped else ())
    try:
        result: RunResult = master.run()
    finally:
        display.close()
    if recorder.write_error is not None:  # a run whose rows did not all reach result.csv has not completed
        result = dataclasses.replace(result, status="failed" if result.status == "completed" else result.status,
                                     reason="; ".join(filter(None, [result.reason, "result.csv is incomplete: "
                                                                    + recorder.write_error])))
    return finish(run, out_dir, result, recorder.arrays(), master.initial_values, started,
                  [master.loop_note] if master.loop_note else [])


def finish(run: Plan, out_dir: Path, result: RunResult, data: dict[str, Any], initial_values: dict[str, Any],
           started: float, notes: list[str] | None = None) -> dict[str, Any]:
    """summary.json (the run's status, metrics, FMUs) and report.png of a run's rows ``data``."""
    scenario = run.scenario
    biped = biped_metrics.is_biped(run.plant.ports)
    summary: dict[str, Any] = {
        "status": result.status,
        "reason": result.reason,
        "scenario": scenario.name,
        "scenario_file": str(Path(scenario.file).resolve()),
        "start_time": scenario.start_time,
        "stop_time": scenario.stop_time,
        "end_time": result.end_time,
        "fall_time": result.fall_time,
        "wall_time": round(result.wall_time, 4),
        "realtime_factor": round((result.end_time - scenario.start_time) / result.wall_time, 3)
        if result.wall_time > 0 else None,
        "base_step": run.base_step,
        "steps": result.steps,
        "seed": scenario.seed,
        "events": {"count": len(result.events), **Counter(e.kind for e in result.events)},
        "fmus": {PLANT: _fmu_entry(run.plant, scenario.plant_interface),
                 **{name: {**_fmu_entry(c.fmu, "co_simulation"), "step": c.step,
                           "actuation_delay_steps": c.actuation_delay, "output_timing": c.output_timing} for name, c in run.controllers.items()}},
        "warnings": [*run.warnings, *(notes or [])],
        "host": {"python": platform.python_version(), "machine": platform.machine()},
        "metrics": {},
    }
    vbar: float | None = None
    try:
        if biped:
            vbar, prosthesis = biped_targets(run, initial_values)
            summary["metrics"] = biped_metrics.summarize(data, vbar, prosthesis)
            summary["step_table"] = biped_metrics.step_table(data)
        else:
            m = scenario.metrics
            summary["metrics"] = metrics.summarize(data, m["body_mass"], m["contact_threshold"], m["skip_strides"])
            summary["stride_count"] = len(metrics.strides(data, m["body_mass"], m["contact_threshold"],
                                                          m["skip_strides"]))
    except Exception as exc:  # metrics must not hide the run's own status
        summary["metrics_error"] = f"{type(exc).__name__}: {exc}"
    write_summary(out_dir / "summary.json", summary)
    if scenario.report:
        try:
            title = f"{scenario.name}: {result.status}"
            if biped:  # matplotlib: imported only when a report is drawn
                from orchestrator.biped_report import write_biped_report

                summary["report_panels"] = write_biped_report(out_dir / "report.png", data, title, vbar)
            else:
                from orchestrator.report import write_report

                summary["report_panels"] = write_report(out_dir / "report.png", data, title)
        except Exception as exc:
            summary["report_error"] = f"{type(exc).__name__}: {exc}"
        write_summary(out_dir / "summary.json", summary)
    summary["total_wall_time"] = wallclock.perf_counter() - started
    return summary


def _failed_before_start(folder: Path, summary: dict[str, Any]) -> None:
    """The failed summary of a run that could not start, in its claimed folder; when the folder itself is the
    problem (a file, read-only, in use) the original error is what the user sees."""
    try:
        claimed = claim(folder)
    except UserError:
        return
    try:
        write_summary(folder / "summary.json", summary)
    except UserError:
        pass
    finally:
        claimed.release()


def close_fmus(plant: FmuFile, controllers: dict[str, FmuFile]) -> None:
    for fmu in [plant, *controllers.values()]:
        fmu.cleanup()


def cleanup(run: Plan) -> None:
    close_fmus(run.plant, {name: c.fmu for name, c in run.controllers.items()})


def run_scenario(path: Path | str, out_dir: Path | str | None = None, sets: list[str] | None = None,
                 controllers: list[str] | None = None, progress: bool | None = None,
                 supervised: Any = None) -> dict[str, Any]:
    """Loads, checks and runs a scenario. User mistakes raise UserError, after writing a failed summary.json
    into ``out_dir`` when one was given. ``supervised`` (``supervise.Limits``): the run goes in a watched child
    process, so that an FMU that crashes or hangs fails the run instead of ending it (``supervise``)."""
    try:
        scenario = load(path, sets, controllers)
    except UserError as exc:
        if out_dir is not None:
            _failed_before_start(Path(out_dir), failure_summary(str(exc)))
        raise
    target = Path(out_dir) if out_dir is not None else Path("results") / scenario.name
    try:
        checked = prepare(scenario)
    except UserError as exc:
        _failed_before_start(target, failure_summary(str(exc), scenario.name))
        raise
    try:
        if supervised is not None:
            from orchestrator.supervise import run_watched

            return run_watched(lambda: run_plan(checked, target, progress), target, supervised)
        return run_plan(checked, target, progress)
    finally:
        cleanup(checked)

"""A supervised run (the CLI's ``run``): an FMU that crashes, aborts, exits or hangs, a SIGTERM and a run past its
time limit each end in a failed summary.json naming the FMU, the FMI call and the simulated time, with every
whole row up to the last communication point in result.csv (tests/fmus/orch_crash_controller)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from conftest import test_fmu
from orchestrator.runner import run_scenario
from orchestrator.supervise import Limits

ROOT = Path(__file__).resolve().parent.parent
CRASH_TIME = 0.3  # the controller's doStep misbehaves from this communication point on
MODES = {1: "crashed (SIGSEGV)", 2: "crashed (SIGABRT)", 3: "ended the process (exit status 7)",
         4: "did not return within 1 s (killed)"}


@pytest.fixture()
def crashing(tmp_path: Path) -> Path:
    data = {"plant": {"fmu": str(test_fmu("orch_first_order")), "relative_tolerance": 1e-10,
                      "parameters": {"a": 2.0, "b": 3.0}},
            "controllers": {"ctrl": {"fmu": str(test_fmu("orch_crash_controller")),
                                     "parameters": {"K": 4.0, "r": 0.5, "crash_time": CRASH_TIME}}},
            "connections": [{"from": "plant.x", "to": "ctrl.y"}, {"from": "ctrl.u", "to": "plant.u"}],
            "stop_time": 0.5, "report": False}
    path = tmp_path / "crashing.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _rows_before(path: Path, time_limit: float) -> list[str]:
    lines = path.read_text().splitlines()
    return [lines[0]] + [line for line in lines[1:] if float(line.split(",")[0]) < time_limit - 1e-9]


@pytest.mark.parametrize("interface", ["model_exchange", "co_simulation"])
@pytest.mark.parametrize("mode", sorted(MODES))
def test_a_misbehaving_controller_fails_the_run_and_keeps_its_rows(crashing: Path, tmp_path: Path, mode: int,
                                                                   interface: str) -> None:
    sets = [f"plant.interface={interface}"]
    healthy = run_scenario(crashing, tmp_path / "healthy", [*sets, "controllers.ctrl.parameters.crash_mode=0"],
                           progress=False)
    assert healthy["status"] == "completed"
    summary = run_scenario(crashing, tmp_path / "bad", [*sets, f"controllers.ctrl.parameters.crash_mode={mode}"],
                           progress=False, supervised=Limits(call_timeout=1.0, timeout=60.0))
    assert summary["status"] == "failed"
    assert summary["reason"] == f"ctrl: fmi2DoStep {MODES[mode]} at t = {CRASH_TIME:.3f} s"
    on_disk = json.loads((tmp_path / "bad" / "summary.json").read_text())
    assert on_disk["reason"] == summary["reason"] and on_disk["end_time"] < CRASH_TIME
    # every row before the failing communication point, as the healthy run wrote it, and nothing else
    assert (tmp_path / "bad" / "result.csv").read_text().splitlines() == \
        _rows_before(tmp_path / "healthy" / "result.csv", CRASH_TIME)


def test_a_supervised_run_writes_what_an_unsupervised_one_writes(built_fmus: Path, tmp_path: Path) -> None:
    stand = ROOT / "scenarios" / "stand.yaml"
    for interface in ("model_exchange", "co_simulation"):
        sets = ["report=false", f"plant.interface={interface}"]
        plain = run_scenario(stand, tmp_path / f"plain_{interface}", sets, progress=False)
        # after a run in this process: whatever it set up (the writer's library too) must work in the fork
        watched = run_scenario(stand, tmp_path / f"watched_{interface}", sets, progress=False,
                               supervised=Limits(timeout=60.0))
        assert plain["status"] == watched["status"] == "completed"
        assert (tmp_path / f"plain_{interface}" / "result.csv").read_bytes() == \
            (tmp_path / f"watched_{interface}" / "result.csv").read_bytes()
        assert plain["metrics"] == watched["metrics"] and plain["events"] == watched["events"]


def test_a_run_past_its_time_limit_is_killed_with_its_rows(built_fmus: Path, tmp_path: Path) -> None:
    walk = ROOT / "scenarios" / "walk_40s_damping.yaml"
    full = run_scenario(walk, tmp_path / "full", ["report=false", "stop_time=20"], progress=False)
    limited = run_scenario(walk, tmp_path / "limited", ["report=false", "stop_time=20"], progress=False,
                           supervised=Limits(timeout=0.3 * full["wall_time"]))
    assert full["status"] == "completed" and limited["status"] == "failed"
    assert limited["reason"].startswith(f"the run did not finish within {0.3 * full['wall_time']:g} s (killed) at t = ")
    written = (tmp_path / "limited" / "result.csv").read_bytes()
    assert 0 < limited["end_time"] < 20 and (tmp_path / "full" / "result.csv").read_bytes().startswith(written)
    assert written.endswith(b"\n") and limited["steps"] > 0


def _cli(args: list[str]) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "orchestrator", "run", *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _wait_for_rows(path: Path, deadline: float = 30.0) -> None:
    end = time.monotonic() + deadline
    while time.monotonic() < end and not (path.exists() and path.stat().st_size > 1000):
        time.sleep(0.02)


def test_sigterm_ends_a_run_with_a_failed_summary_and_its_rows(built_fmus: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    process = _cli(["scenarios/walk_40s_damping.yaml", "--set", "report=false", "--out", str(out)])
    _wait_for_rows(out / "result.csv")
    process.send_signal(signal.SIGTERM)
    assert process.wait(60) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["reason"].startswith("terminated (SIGTERM)")
    assert (out / "result.csv").read_bytes().endswith(b"\n")


def test_sigterm_during_a_hang_kills_it_and_names_the_call(crashing: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    process = _cli([str(crashing), "--set", "controllers.ctrl.parameters.crash_mode=4", "--call-timeout", "0",
                    "--out", str(out)])
    _wait_for_rows(out / "result.csv", deadline=10.0)
    time.sleep(0.5)  # in the hanging doStep by now
    process.send_signal(signal.SIGTERM)
    assert process.wait(60) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reason"].startswith("terminated (SIGTERM), and the run did not end within")
    assert summary["reason"].endswith(f"at t = {CRASH_TIME:.3f} s, in ctrl: fmi2DoStep")
    assert not any(name.startswith(".") and name != ".run.lock" for name in os.listdir(out))


def test_bad_time_limits_are_one_line(tmp_path: Path) -> None:
    for flag in (["--call-timeout", "-1"], ["--timeout", "0"]):
        result = subprocess.run([sys.executable, "-m", "orchestrator", "run", "scenarios/stand.yaml", *flag],
                                cwd=ROOT, capture_output=True, text=True)
        assert result.returncode == 2 and "expected seconds > 0" in result.stderr
        assert "Traceback" not in result.stderr


def test_the_command_line_names_a_crash_and_keeps_the_rows(crashing: Path, tmp_path: Path) -> None:
    """The CLI's own supervision (it forks before its heavy imports), against the same run unwatched."""
    healthy = run_scenario(crashing, tmp_path / "healthy", ["controllers.ctrl.parameters.crash_mode=0"],
                           progress=False)
    assert healthy["status"] == "completed"
    args = [str(crashing), "--set", "controllers.ctrl.parameters.crash_mode=1"]
    watched = subprocess.run([sys.executable, "-m", "orchestrator", "run", *args, "--out", str(tmp_path / "bad")],
                             cwd=ROOT, capture_output=True, text=True)
    reason = f"ctrl: fmi2DoStep crashed (SIGSEGV) at t = {CRASH_TIME:.3f} s"
    assert watched.returncode == 1 and f"reason: {reason}" in watched.stdout
    assert json.loads((tmp_path / "bad" / "summary.json").read_text())["reason"] == reason
    assert (tmp_path / "bad" / "result.csv").read_text().splitlines() == \
        _rows_before(tmp_path / "healthy" / "result.csv", CRASH_TIME)
    unwatched = subprocess.run([sys.executable, "-m", "orchestrator", "run", *args, "--out", str(tmp_path / "raw"),
                                "--no-supervise"], cwd=ROOT, capture_output=True, text=True)
    assert unwatched.returncode == -signal.SIGSEGV  # what the supervision is for

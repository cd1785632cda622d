"""The runs behind the validation report: each one scenario file plus overrides, run with the CLI."""

from __future__ import annotations

import json
import math
import shlex
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SPEEDS: tuple[float, ...] = (0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4)
ENCODER_BITS: tuple[int, ...] = (8, 10, 12, 14, 16)
# tube-sensor noise (force std N, moment std N.m): about 0.7 %, 2.7 % and 6.8 % of body weight
NOISE_LEVELS: tuple[tuple[float, float], ...] = ((5.0, 0.5), (20.0, 2.0), (50.0, 5.0))
DELAYS: tuple[int, ...] = (1, 2)
STEADY = "scenarios/validation/steady.yaml"
TRIAL = "scenarios/walk_40s_damping.yaml"
POWERED = "scenarios/walk_powered.yaml"


@dataclass(frozen=True)
class Case:
    """One orchestrator run: a scenario file with --set overrides (and --controller swaps)."""

    id: str
    scenario: str
    sets: tuple[str, ...] = ()
    controllers: tuple[str, ...] = ()
    verb: str = "run"  # or "orbit": the orbit analysis (orbit.json is then the case's summary)

    @property
    def summary_name(self) -> str:
        return "orbit.json" if self.verb == "orbit" else "summary.json"

    def argv(self, out: Path) -> list[str]:
        args = ["-m", "orchestrator", self.verb, self.scenario, "--out", str(out)]
        if self.verb == "run":
            args.append("--no-progress")
        for item in self.controllers:
            args += ["--controller", item]
        for item in self.sets:
            args += ["--set", item]
        return args

    def command(self, out: Path) -> str:
        """The shell command, as a user would type it from the repository root."""
        try:
            out = out.resolve().relative_to(ROOT)
        except ValueError:
            pass
        return "python " + " ".join(shlex.quote(a) for a in self.argv(out))


SOCKET = "plant.parameters.socket.enabled=true"


def timing_pair(socket_end: float, base_step: float) -> list[Case]:
    """The socket run again and the rigid trial cut at the socket run's end time (rounded up to the communication
    grid of ``base_step``, where stop times lie): the run-time ratio over the same simulated time, from two runs
    made one after the other in one worker after the pool (the same load)."""
    grid_end = math.ceil(socket_end / base_step - 1e-9) * base_step
    return [Case("socket_timing", TRIAL, (SOCKET,)), Case("rigid_to_socket_end", TRIAL, (f"stop_time={grid_end:.3f}",))]


def speed_set(speed: float) -> str:
    return f"intent.speed_cmd=[{{at: 0.0, value: {speed}}}]"


def sensor_chain(stages: list[str]) -> str:
    return "[" + ", ".join(stages) + "]"


ENCODER_12 = "{type: quantize, counts_per_rev: 4096}"


def all_cases() -> list[Case]:
    cases = [
        Case("trial_40s", TRIAL),
        Case("no_thrust", TRIAL, ("plant.parameters.human.thrust.gain_initial=0",
                                  "plant.parameters.human.thrust.adaptation=0")),
        Case("no_lift", TRIAL, ("plant.parameters.human.lift.gain=0",)),
        Case("socket", TRIAL, (SOCKET,)),
        Case("socket_half_stiffness", TRIAL, (SOCKET,
                                              "plant.parameters.socket.stiffness=36787.5",
                                              "plant.parameters.socket.rot_stiffness=2350")),
        Case("tuning_step1", "scenarios/tuning_step1.yaml"),
        Case("tuning_step2", "scenarios/tuning_step2.yaml"),
        Case("tuning_step3", "scenarios/tuning_step3.yaml"),
        Case("powered", POWERED),
        Case("powered_no_output", POWERED, ("controllers.knee.parameters.current_max=0",)),
        Case("powered_no_end_damping", POWERED, ("controllers.knee.parameters.c_end=0",)),
    ]
    cases += [Case(f"speed_{v:.1f}", STEADY, (speed_set(v),)) for v in SPEEDS]
    cases += [Case(f"encoder_{b}", STEADY, (f"sensors.knee_angle=[{{type: quantize, counts_per_rev: {2 ** b}}}]",))
              for b in ENCODER_BITS if b != 12]
    cases += [Case(f"noise_{i + 1}", STEADY, (f"sensors.tube_force=[{{type: noise, std: {f}}}]",
                                              f"sensors.tube_moment=[{{type: noise, std: {m}}}]"))
              for i, (f, m) in enumerate(NOISE_LEVELS)]
    cases += [Case(f"delay_{k}", STEADY, (
        "sensors.knee_angle=" + sensor_chain([ENCODER_12, f"{{type: delay, samples: {k}}}"]),
        "sensors.tube_force=" + sensor_chain([f"{{type: delay, samples: {k}}}"]),
        "sensors.tube_moment=" + sensor_chain([f"{{type: delay, samples: {k}}}"])))
        for k in DELAYS]
    return cases


@dataclass
class Outcome:
    case: Case
    out: Path
    command: str
    wall_s: float
    returncode: int
    summary: dict = field(default_factory=dict)
    stderr: str = ""


def run_case(case: Case, runs_dir: Path) -> Outcome:
    out = runs_dir / case.id
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, *case.argv(out)], cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - start
    summary_path = out / case.summary_name
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    return Outcome(case, out, case.command(out), wall, proc.returncode, summary, proc.stderr[-2000:])


def run_all(cases: list[Case], runs_dir: Path, workers: int = 2) -> dict[str, Outcome]:
    """Runs every case in a pool of processes (each case itself a subprocess of the CLI)."""
    runs_dir.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {c.id: pool.submit(run_case, c, runs_dir) for c in cases}
        results = {}
        for cid, fut in futures.items():
            results[cid] = fut.result()
            o = results[cid]
            state = o.summary.get("status", o.summary.get("verdict", "no summary"))
            print(f"{cid}: {state} in {o.wall_s:.1f} s", flush=True)
    return results

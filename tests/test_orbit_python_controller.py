"""The orbit analysis with a controller FMU from a foreign exporter: pd_knee's PD law written in Python and
packaged by pythonfmu (tests/fmus/python_pd_knee/pd_knee.py), whose FMU state is saved and restored by pythonfmu's
own fmi2GetFMUstate/fmi2SetFMUstate (and serialized by its fmi2SerializeFMUstate for the orbit analysis' worker
processes), dropped in for pd_knee.fmu on scenarios/biped/prosthesis_s3.yaml.

The Python law repeats model.c's arithmetic operation for operation (the Table I functions in the order of the
casadi-generated human_functions.c), so the closed loops are the same computation: the knee torque, the orbit
and its multipliers come out identical to pd_knee.fmu's. A saved state of the whole co-simulation restores bit for
bit, at a crossing of the section (as tests/test_orbit.py checks) and inside a step, where the controller's own
state (previous sample, domain, phase, first-step flag) decides the next command: at the section it does not (the
first sample after an impact restarts the rate), so only the check inside a step can tell a controller that
saves that state from one that does not, and it does (a variant with pythonfmu's default FMU state fails it).
The FMU is built at test time with pythonfmu's builder (it packages; nothing is compiled).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from conftest import ROOT, product_fmu
from orbit_checks import save_walk_restore
from orchestrator import master_state
from orchestrator.cli import main
from orchestrator.master import Master
from orchestrator.recorder import Recorder, read_csv
from orchestrator.runner import cleanup, prepare
from orchestrator.scenario import load

SOURCE = ROOT / "tests" / "fmus" / "python_pd_knee" / "pd_knee.py"
SCENARIO = ROOT / "scenarios" / "biped" / "prosthesis_s3.yaml"
H = 0.005


def _build(script: Path, out: Path, *project_files: Path) -> Path:
    """pythonfmu's builder (it packages the script with pythonfmu's prebuilt wrapper; nothing is compiled)."""
    done = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), *map(str, project_files),
                           "-d", str(out), "--handle-state", "--serialize-state", "--no-variable-step"], capture_output=True, text=True)
    assert done.returncode == 0, f"pythonfmu build failed:\n{done.stdout}\n{done.stderr}"
    fmus = list(out.glob("*.fmu"))
    assert len(fmus) == 1, fmus
    return fmus[0]


@pytest.fixture(scope="module")
def python_knee(tmp_path_factory: pytest.TempPathFactory) -> Path:
    fmu = _build(SOURCE, tmp_path_factory.mktemp("python_pd_knee"))
    description = read_model_description(str(fmu))
    assert description.generationTool.startswith("PythonFMU")
    assert description.coSimulation.canGetAndSetFMUstate and description.coSimulation.canSerializeFMUstate
    assert not description.coSimulation.canHandleVariableCommunicationStepSize
    assert float(description.defaultExperiment.stepSize) == H
    return fmu


@pytest.fixture(scope="module")
def pd_knee() -> Path:
    product_fmu("biped")
    return product_fmu("pd_knee")


def _ports(fmu: Path) -> dict[str, tuple[str, str, str | None]]:
    return {v.name: (v.causality, v.type, v.unit) for v in read_model_description(str(fmu)).modelVariables}


def test_the_python_controller_has_pd_knee_ports(python_knee: Path, pd_knee: Path) -> None:
    """Same names, causalities, types and units as pd_knee.fmu (less the rate_source-2 inputs and parameter)."""
    ours, theirs = _ports(python_knee), _ports(pd_knee)
    assert set(theirs) - set(ours) == {"prosthesis_knee_velocity", "phase_rate", "rate_source"}
    assert set(ours) <= set(theirs)
    for name, port in ours.items():
        assert port == theirs[name], name


def test_the_python_law_gives_pd_knee_torque(tmp_path: Path, python_knee: Path, pd_knee: Path) -> None:
    """`run` on prosthesis_s3 for 5 s with each controller: both walk, and the knee torque is the same."""
    results = {}
    for label, fmu in (("python", python_knee), ("pd_knee", pd_knee)):
        out = tmp_path / label
        assert main(["run", str(SCENARIO), "--controller", f"knee={fmu}", "--set", "stop_time=5", "--out", str(out),
                     "--no-progress"]) == 0
        summary = json.loads((out / "summary.json").read_text())
        assert summary["status"] == "completed", summary["reason"]
        assert Path(summary["fmus"]["knee"]["path"]).resolve() == fmu.resolve()
        assert not [w for w in summary["warnings"] if "knee" in w], summary["warnings"]
        results[label] = read_csv(out / "result.csv")
    python, c = results["python"], results["pd_knee"]
    # they walk: 20-odd impacts, both domains, the rate restarted at each; the clamp at 1000 N.m acts at times
    assert c["step_count"][-1] >= 20 and set(np.unique(c["domain"])) == {1.0, 2.0}
    assert np.count_nonzero(c["knee.tracking_error_rate"] == 0.0) >= c["step_count"][-1]
    clamped = np.count_nonzero(np.abs(c["knee_torque_cmd"]) == 1000.0)
    assert 0 < clamped < len(c["time"]) // 2
    assert np.array_equal(python["time"], c["time"])
    for column in ("knee_torque_cmd", "knee.knee_torque_cmd"):
        assert np.max(np.abs(python[column] - c[column])) <= 1e-9, column
        assert np.array_equal(python[column], c[column]), column  # the same arithmetic: bit for bit
    # and so the whole closed loop: every recorded signal
    assert list(python) == list(c)
    for column in c:
        assert np.array_equal(python[column], c[column]), column


def test_the_orbit_analysis_with_the_python_controller(tmp_path: Path, python_knee: Path, pd_knee: Path) -> None:
    """`orbit` on prosthesis_s3: the same verdict, spectral radius and fixed point as with pd_knee.fmu, in one
    process (the saved crossings through pythonfmu's fmi2GetFMUstate/fmi2SetFMUstate) and on two worker processes
    (the crossings sent as bytes: its fmi2SerializeFMUstate/fmi2DeSerializeFMUstate)."""
    summaries = {}
    for label, fmu, workers in (("pd_knee", pd_knee, 1), ("python", python_knee, 1), ("python_2", python_knee, 2)):
        out = tmp_path / label
        assert main(["orbit", str(SCENARIO), "--controller", f"knee={fmu}", "--out", str(out),
                     "--workers", str(workers)]) == 0
        summaries[label] = json.loads((out / "orbit.json").read_text())
        assert summaries[label]["workers"] == workers and "workers_note" not in summaries[label]
    c = summaries["pd_knee"]
    assert c["verdict"] == "stable"  # docs/orbit.md: pd_knee's P3 orbit, an approximate fixed point
    for label in ("python", "python_2"):
        python = summaries[label]
        assert python["verdict"] == c["verdict"] and python["approximate"] == c["approximate"], label
        assert abs(python["spectral_radius"] - c["spectral_radius"]) <= 1e-6, label
        assert python["fixed_point"].keys() == c["fixed_point"].keys()
        for name, value in c["fixed_point"].items():
            assert abs(python["fixed_point"][name] - value) <= 1e-9 * max(1.0, abs(value)), (label, name)
        assert python["map_evaluations"] == c["map_evaluations"], label


def test_restoring_a_saved_crossing_through_the_python_controller_is_bit_identical(tmp_path: Path, python_knee: Path,
                                                                                   pd_knee: Path) -> None:
    """tests/test_orbit.py's save/restore check with the Python controller: the co-simulation saved at a crossing
    (pythonfmu's fmi2GetFMUstate for the controller), an excursion, restored twice: the same crossings bit for bit,
    and the same as with pd_knee.fmu."""
    first, second, third = save_walk_restore(tmp_path, python_knee)
    for (t1, x1), (t2, x2), (t3, x3) in zip(first, second, third):
        assert t1 == t2 == t3
        assert np.array_equal(x1, x2) and np.array_equal(x1, x3)
    assert not np.array_equal(first[0][1], first[1][1])  # the crossings differ: the comparison can fail
    reference = save_walk_restore(tmp_path, pd_knee)[0]
    for (t, x), (t_c, x_c) in zip(first, reference):
        assert t == t_c and np.array_equal(x, x_c)


FORGETFUL = '''"""PythonPdKnee with pythonfmu's default FMU state: its variables only, not the controller's internal state."""
from pythonfmu import Fmi2Slave
from pd_knee import PythonPdKnee


class ForgetfulPdKnee(PythonPdKnee):
    def _get_fmu_state(self):
        return Fmi2Slave._get_fmu_state(self)

    def _set_fmu_state(self, state):
        Fmi2Slave._set_fmu_state(self, state)
'''


@pytest.fixture(scope="module")
def forgetful_knee(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The Python controller with pythonfmu's default _get_fmu_state/_set_fmu_state (the variables alone)."""
    folder = tmp_path_factory.mktemp("forgetful_pd_knee")
    (folder / "forgetful.py").write_text(FORGETFUL)
    shutil.copy(SOURCE, folder / SOURCE.name)  # the builder imports the script from its own folder
    return _build(folder / "forgetful.py", folder, folder / SOURCE.name)


def _mid_step_restores(knee: Path, k: int = 301, n: int = 40) -> tuple[float, list[tuple[np.ndarray, np.ndarray]]]:
    """prosthesis_s3 walked to the grid point k (inside a step on the prosthesis), saved there
    (orchestrator.master_state), walked n steps on, restored and walked the same n steps twice: the knee's rate at
    k and the plant's states and the controller's outputs after each walk."""
    scenario = load(SCENARIO, controllers=[f"knee={knee}"])
    plan = prepare(scenario)
    master = Master(plan, Recorder(None, plan.record))
    try:
        master.start()
        assert master.grid(0, until=k)[0] == "limit"
        controller = master.controllers["knee"]
        rate = controller.reader.value("tracking_error_rate")
        saved = master_state.save(master)
        out = []
        for i in range(3):
            if i:
                master_state.restore(master, saved)
            assert master.grid(k, until=k + n)[0] == "limit"
            out.append((master_state.get_states(master), controller.reader.real.copy()))
        saved.free()
    finally:
        master._shutdown()
        cleanup(plan)
    return rate, out


def test_a_state_saved_inside_a_step_restores_the_python_controller_sample(python_knee: Path, pd_knee: Path,
                                                                            forgetful_knee: Path) -> None:
    """At the orbit's section the controller's memory does not show: the first sample after an impact restarts the
    rate (the domain changed), so a controller that forgot its previous sample would pass the crossing check above.
    Inside a step it shows: saved there, the Python controller's own state (its previous sample, domain, phase)
    restores bit for bit, as pd_knee.fmu's does; with pythonfmu's default FMU state (the variables alone) the
    restored run goes elsewhere."""
    rate, runs = _mid_step_restores(python_knee)
    assert rate != 0.0  # the sample before the save was differenced: the next one will be too
    first, second, third = runs
    assert all(np.array_equal(a, b) for a, b in zip(first, second)) and all(
        np.array_equal(a, b) for a, b in zip(first, third))
    _, reference = _mid_step_restores(pd_knee)
    assert all(np.array_equal(a, b) for a, b in zip(first, reference[0]))
    _, forgetful = _mid_step_restores(forgetful_knee)
    assert all(np.array_equal(a, b) for a, b in zip(first, forgetful[0]))  # the same run up to the restore
    assert not np.array_equal(forgetful[0][0], forgetful[1][0])


class _Knee:
    """One controller FMU driven directly through FMPy."""

    def __init__(self, fmu: Path, parameters: dict[str, int]) -> None:
        self.description = read_model_description(str(fmu))
        self.unzipped = extract(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.slave = FMU2Slave(guid=self.description.guid, unzipDirectory=self.unzipped,
                               modelIdentifier=self.description.coSimulation.modelIdentifier, instanceName="knee")
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for name, value in parameters.items():
            self.slave.setInteger([self.vr[name]], [value])
        self.slave.exitInitializationMode()

    def step(self, t: float, angle: float, phase: float, domain: int) -> tuple[float, float, float, int]:
        """doStep(t, H) on these inputs: tracking_error, tracking_error_rate, knee_torque_cmd, state."""
        self.slave.setReal([self.vr["prosthesis_knee_angle"], self.vr["phase"]], [angle, phase])
        self.slave.setInteger([self.vr["domain"]], [domain])
        self.slave.doStep(t, H)
        error, rate, torque = self.slave.getReal([self.vr[n] for n in ("tracking_error", "tracking_error_rate",
                                                                        "knee_torque_cmd")])
        return error, rate, torque, self.slave.getInteger([self.vr["state"]])[0]

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.unzipped, ignore_errors=True)


def _excursion(knee: _Knee, k: int, domain: int, phase: float) -> None:
    """Two steps from the grid point k that leave the previous sample at this domain and phase, with an error
    unlike the sequence's."""
    knee.step(k * H, 0.4, phase - 0.001, domain)
    knee.step((k + 1) * H, 0.5, phase, domain)


def _state_sequence(knee: _Knee) -> dict[str, tuple[float, float, float, int]]:
    """States saved before the first step and after the second; before each restore an excursion that leaves the
    controller where a forgotten state would give another answer; the step after each restore."""
    out = {}
    fresh = knee.slave.getFMUstate()
    out["first"] = knee.step(0.0, -0.20, 0.050, 1)
    out["second"] = knee.step(H, -0.25, 0.055, 1)
    mid = knee.slave.getFMUstate()  # previous sample: domain 1, phase 0.055, its error
    out["reference"] = knee.step(2 * H, -0.31, 0.060, 1)
    saved_bytes = knee.slave.serializeFMUstate(mid)
    knee.slave.setFMUstate(mid)
    _excursion(knee, 2, 1, 0.058)
    copy = knee.slave.deSerializeFMUstate(saved_bytes)  # as another process would restore it
    knee.slave.setFMUstate(copy)
    out["deserialized"] = knee.step(2 * H, -0.31, 0.060, 1)
    knee.slave.freeFMUstate(copy)
    for key, (domain, phase), (angle, sigma, new_domain) in (
            ("restored", (1, 0.058), (-0.31, 0.060, 1)),  # the saved previous error, not the excursion's
            ("domain_change", (2, 0.058), (-0.31, 0.060, 2)),  # saved previous domain 1: the rate restarts
            ("phase_reset", (1, 0.005), (-0.31, 0.010, 1))):  # saved previous phase 0.055: the rate restarts
        knee.slave.setFMUstate(mid)
        _excursion(knee, 2, domain, phase)
        knee.slave.setFMUstate(mid)
        out[key] = knee.step(2 * H, angle, sigma, new_domain)
    knee.slave.setFMUstate(mid)
    _excursion(knee, 2, 1, 0.058)
    knee.slave.setFMUstate(fresh)
    out["first_again"] = knee.step(0.0, -0.31, 0.060, 1)  # the saved first-step flag: no previous sample
    knee.slave.freeFMUstate(mid)
    knee.slave.freeFMUstate(fresh)
    return out


def test_the_python_controller_state_carries_its_previous_sample(python_knee: Path, pd_knee: Path,
                                                                  forgetful_knee: Path) -> None:
    """Through FMPy: a restored state (also one serialized and deserialized) brings back the previous sample's error,
    domain and phase and the first-step flag (each restart rule is seen after a restore), with the same numbers as
    pd_knee.fmu; pythonfmu's default
    FMU state (the variables alone) gets every one of them wrong."""
    runs = {}
    for label, fmu in (("python", python_knee), ("pd_knee", pd_knee), ("forgetful", forgetful_knee)):
        knee = _Knee(fmu, {"subject": 3})
        try:
            runs[label] = _state_sequence(knee)
        finally:
            knee.close()
    python, forgetful = runs["python"], runs["forgetful"]
    assert python["first"][1] == 0.0 and python["first"][3] == 1  # no previous sample
    assert python["second"][1] == (python["second"][0] - python["first"][0]) / H
    assert python["reference"][1] == (python["reference"][0] - python["second"][0]) / H != 0.0
    assert python["restored"] == python["reference"] == python["deserialized"]
    assert python["domain_change"][1] == 0.0 and python["domain_change"][3] == 2
    assert python["phase_reset"][1] == 0.0
    assert python["first_again"][1] == 0.0
    assert python == runs["pd_knee"]
    assert forgetful["reference"] == python["reference"]  # the same law until a state is restored
    for key in ("restored", "deserialized", "domain_change", "phase_reset", "first_again"):
        assert forgetful[key][1] != python[key][1], key

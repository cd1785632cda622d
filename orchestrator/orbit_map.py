"""The Poincaré map of a co-simulation (docs/orbit.md): from the whole co-simulation's state at a crossing of
the section to its state ``period`` crossings later.

The section is an event of the plant, seen through one of its outputs: the output changes (an Integer that
counts the events, e.g. the biped's ``step_count``) or becomes a given value (e.g. the reduced-order plant's
``human_state`` at the residual leg's heel strike). The master stops the plant at that event, inside the
communication step in which it happens (``Master.grid`` with ``section``), and saves the whole co-simulation
there (``orchestrator.master_state``). A map evaluation restores that saved state, sets the plant's
continuous states (``fmi2SetContinuousStates``) and runs the co-simulation to the next crossing. Everything
else rides along unperturbed from the saved state: the plant's discrete states, every controller's state and
held outputs, the sensor chains, and the grid phase (the time from the last communication point to the event),
which is what a sampled controller makes of where the event falls between its samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from fmpy.fmi1 import FMICallException

from orchestrator import master_state
from orchestrator.errors import ScenarioError, UserError
from orchestrator.fmi import Block
from orchestrator.master import Master
from orchestrator.plant import PlantStop
from orchestrator.recorder import Recorder
from orchestrator.wiring import Plan


class OrbitError(UserError):
    """The analysis cannot be set up or run (a Co-Simulation plant, an FMU without state access, ...)."""


class NoOrbit(Exception):
    """A map evaluation ended without reaching the section: a fall, no crossing within the limit, a failure."""

    def __init__(self, reason: str, time: float, state: dict[str, float]) -> None:
        super().__init__(reason)
        self.reason = reason
        self.time = time
        self.state = state


@dataclass
class Crossing:
    """The co-simulation at a crossing of the section."""

    time: float
    x: np.ndarray  # the map's states (``SectionMap.names``)
    grid_phase: float  # s from the last communication point to the event


@dataclass
class Saved:
    state: master_state.MasterState
    last: float | None  # the section output's value there
    crossing: Crossing


class SectionMap:
    """A co-simulation set up for Poincaré-map evaluations (the scenario's ``orbit:`` block)."""

    def __init__(self, plan: Plan, spec: dict[str, Any]) -> None:
        scenario = plan.scenario
        self.plan, self.spec = plan, spec
        if scenario.plant_interface != "model_exchange":
            raise OrbitError(f"{scenario.file}: plant.interface: the orbit analysis needs the plant as Model "
                             f"Exchange (it sets the plant's continuous states); got {scenario.plant_interface}")
        if plan.plant.description.modelExchange is None:
            raise OrbitError(f"{plan.plant.path.name} has no Model Exchange interface: the orbit analysis sets the "
                             "plant's continuous states, which only Model Exchange offers")
        section = spec["section"]
        port = plan.plant.ports.get(section["output"])
        if port is None or port.causality != "output":
            outputs = [p.name for p in plan.plant.ports.values() if p.causality == "output"]
            raise ScenarioError(scenario.file, "orbit.section.output", f"{section['output']!r} is not an output of "
                                f"the plant {plan.plant.path.name}", "one of " + ", ".join(outputs[:12]) + " ...")
        if port.type not in ("Real", "Integer", "Boolean", "Enumeration"):
            raise ScenarioError(scenario.file, "orbit.section.output", f"{port.name} is a {port.type}",
                                "a Real, Integer, Boolean or Enumeration output")
        self.recorder = Recorder(None, plan.record)
        self.master = Master(plan, self.recorder)
        try:
            self.master.start()
            master_state.check_capable(self.master)
            all_states = master_state.state_names(self.master)
            self._check_states(spec, all_states)
        except BaseException:  # the FMUs started are freed again
            self.master._shutdown()
            raise
        self.names: list[str] = list(spec["states"])
        self.all_states = all_states
        self.index = np.array([all_states.index(n) for n in self.names])
        self.output = section["output"]
        self.equals = section["equals"]
        self._reader = Block(self.master.plant.calls, plan.plant.ports, [self.output])  # type: ignore[union-attr]
        self._reader.read()
        self._last: float | None = self._reader.value(self.output)
        self.master.section = self._crossed
        self.evaluations = 0
        self._k = 0
        self._resume = False

    def _check_states(self, spec: dict[str, Any], all_states: list[str]) -> None:
        file, plant = self.plan.scenario.file, self.plan.plant.path.name
        for i, name in enumerate(spec["states"]):
            if name not in all_states:
                raise ScenarioError(file, f"orbit.states[{i}]", f"{name!r} is not a continuous state of {plant}",
                                    "one of " + ", ".join(all_states))
        if len(set(spec["states"])) != len(spec["states"]):
            raise ScenarioError(file, "orbit.states", "a state is listed twice", "distinct states")
        if spec["constraints"] >= len(spec["states"]):
            raise ScenarioError(file, "orbit.constraints", f"{spec['constraints']} constraints on "
                                f"{len(spec['states'])} states leave no map", "fewer constraints than states")

    def close(self) -> None:
        self.master._shutdown()

    # ---- the section ------------------------------------------------------------------------------------------
    def _crossed(self) -> bool:
        self._reader.read()
        value = self._reader.value(self.output)
        last, self._last = self._last, value
        if self.equals is None:
            return value != last
        return value == self.equals and last != self.equals

    def _state_dict(self) -> dict[str, float]:
        x = master_state.get_states(self.master)
        return {name: float(x[i]) for i, name in enumerate(self.all_states)}

    def walk(self, crossings: int) -> Crossing:
        """Runs the co-simulation from where it stands to the ``crossings``-th crossing from here; raises NoOrbit
        when it falls, fails or finds no crossing within ``max_period_time`` per period."""
        master, scenario = self.master, self.plan.scenario
        h = self.plan.base_step
        per_crossing = self.spec["max_period_time"] / self.spec["period"]
        for _ in range(crossings):
            until = self._k + int(math.ceil(per_crossing / h)) + 1
            try:
                status, reason, _fall = master.grid(self._k, resume=self._resume, until=until)
            except (FMICallException, PlantStop, RuntimeError, UserError) as exc:
                status, reason, _fall = master.failure(exc)
            t = master._at[0]
            if status == "section":
                self._k = master._at[1]
                self._resume = True
                if master._fallen():
                    raise NoOrbit(f"the plant fell at t = {t:.6g} s", t, self._state_dict())
                continue
            state = self._state_dict() if status != "failed" else {}
            if status == "limit":
                raise NoOrbit(f"no crossing of the section ({self._section_text()}) within {per_crossing:.6g} s "
                              f"after t = {t - per_crossing:.6g} s (orbit.max_period_time)", t, state)
            if status == "completed":
                raise NoOrbit(f"the scenario's stop_time ({scenario.stop_time:.6g} s) came before the next crossing "
                              "of the section: raise stop_time", t, state)
            raise NoOrbit(reason or f"the run ended ({status}) at t = {t:.6g} s", t, state)
        return self._crossing()

    def _section_text(self) -> str:
        return f"{self.output} changes" if self.equals is None else f"{self.output} becomes {self.equals:g}"

    def _crossing(self) -> Crossing:
        t, k = self.master._at
        x = master_state.get_states(self.master)[self.index]
        return Crossing(time=t, x=x, grid_phase=t - (self.plan.scenario.start_time + k * self.plan.base_step))

    # ---- saved states and evaluations ---------------------------------------------------------------------------
    def save(self) -> Saved:
        """The co-simulation where it stands (at a crossing)."""
        return Saved(master_state.save(self.master), self._last, self._crossing())

    def restore(self, saved: Saved, x: np.ndarray | None = None) -> None:
        """Back to the saved crossing, with the map's states set to ``x`` when given."""
        master_state.restore(self.master, saved.state, None if x is None else (self.index, x))
        self._last = saved.last
        self._k = saved.state.at[1]
        self._resume = True

    def evaluate(self, saved: Saved, x: np.ndarray, periods: int = 1) -> Crossing:
        """P(x) from the saved crossing: its state with the map's states set to x, ``periods`` periods on."""
        self.restore(saved, x)
        self.evaluations += 1
        return self.walk(periods * self.spec["period"])

    def free(self, saved: Saved) -> None:
        saved.state.free()

"""The whole co-simulation's state, saved and restored: the one implementation (the orbit analysis uses it).

A saved state holds every FMU's state (``fmi2GetFMUstate``), the plant driver's own (its time, held inputs,
event bookkeeping), each controller's held and delayed outputs and last inputs, every sensor chain's stage
states (filter and delay memories, sample-and-hold counters, the noise generators' positions) and the
master's position on the communication grid. Restoring it and going on gives the same results, bit for bit,
as going on from where it was saved: saving and restoring both give the plant a new integrator at that time
(nothing kept from before, not even the Newton matrix the master's CVODE keeps across restarts), so both
continuations are one computation. A run that saves its state therefore differs from one that does not
within the integration tolerance only.

Only the Python grid (``Master.grid``) can be saved: the C loop of Co-Simulation plants runs a whole trial.
"""

from __future__ import annotations

import copy
import pickle
from ctypes import POINTER, c_double
from collections import deque
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from orchestrator.errors import UserError
from orchestrator.fmi import Block
from orchestrator.master import Master
from orchestrator.plant import CsPlant, MePlant


class StateError(UserError):
    """An FMU of the run cannot save its state."""


def check_capable(master: Master) -> None:
    """Every FMU of the run can get and set its state, else a StateError naming the first that cannot."""
    plan = master.plan
    interface = master.scenario.plant_interface
    plant_side = plan.plant.description.modelExchange if interface == "model_exchange" \
        else plan.plant.description.coSimulation
    if plant_side is None or not plant_side.canGetAndSetFMUstate:
        raise StateError(f"the plant {plan.plant.path.name} cannot get and set its FMU state "
                         f"(canGetAndSetFMUstate is false in its {interface} interface)")
    for name, controller in plan.controllers.items():
        side = controller.fmu.description.coSimulation
        if side is None or not side.canGetAndSetFMUstate:
            raise StateError(f"controller '{name}' ({controller.fmu.path.name}) cannot get and set its FMU state "
                             f"(canGetAndSetFMUstate is false)")


def _copy_object(obj: Any) -> dict[str, Any]:
    """An object's attributes, deep-copied, without the modules it keeps (no state: restoring leaves them)."""
    return {k: copy.deepcopy(v) for k, v in vars(obj).items() if not isinstance(v, ModuleType)}


def _block_values(block: Block) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    return block.real.copy(), block.integer.copy(), block.boolean.copy(), list(block.string)


def _restore_block(block: Block, values: tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]) -> None:
    # in place: the loop's calls hold the buffers' addresses
    np.copyto(block.real, values[0])
    np.copyto(block.integer, values[1])
    np.copyto(block.boolean, values[2])
    block.string[:] = values[3]


@dataclass
class _ControllerState:
    fmu_state: Any
    outputs: tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]
    writer: np.ndarray | None
    applied: Any  # None: the outputs themselves (no actuation delay)
    delay: deque[Any]
    inputs: dict[str, Any]
    stepped: bool
    step_time: np.ndarray


@dataclass
class MasterState:
    """A saved co-simulation; ``free`` releases its FMU states."""

    at: list[Any]
    plant_fmu_state: Any
    plant: dict[str, Any]
    plant_values: tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]
    controllers: dict[str, _ControllerState]
    chains: dict[str, tuple[list[dict[str, Any]], float]]
    fall_time: float | None
    input_values: list[Any]
    owner: Master

    def free(self) -> None:
        if self.owner.plant is not None and self.plant_fmu_state is not None:
            self.owner.plant.instance.freeFMUstate(self.plant_fmu_state)
            self.plant_fmu_state = None
        for name, saved in self.controllers.items():
            if saved.fmu_state is not None:
                self.owner.controllers[name].instance.freeFMUstate(saved.fmu_state)
                saved.fmu_state = None


_PLANT_FIELDS = ("time", "input_version", "next_time_event")


def save(master: Master) -> MasterState:
    """The co-simulation's state now (the grid stands where ``master.grid`` returned)."""
    plant = master.plant
    assert plant is not None
    fields: dict[str, Any] = {name: getattr(plant, name) for name in _PLANT_FIELDS if hasattr(plant, name)}
    fields["current_inputs"] = dict(plant.current_inputs)
    fields["held"] = list(plant._held)
    fields["events"] = len(plant.events)
    controllers = {}
    for name, c in master.controllers.items():
        controllers[name] = _ControllerState(
            fmu_state=c.instance.getFMUstate(),
            outputs=_block_values(c.reader),
            writer=c.writer._values.copy() if hasattr(c.writer, "_values") else None,
            applied=None if c.applied is c.outputs else copy.deepcopy(c.applied),
            delay=copy.deepcopy(c.delay), inputs=dict(c.inputs), stepped=c.stepped, step_time=c.step_time.copy())
    chains = {signal: ([_copy_object(stage) for stage in chain.stages], chain.value)
              for signal, chain in master.chains.items()}
    state = MasterState(at=list(master._at), plant_fmu_state=plant.instance.getFMUstate(), plant=fields,
                        plant_values=_block_values(master.plant_reader), controllers=controllers, chains=chains,
                        fall_time=master.fall_time, input_values=list(master._input_values), owner=master)
    if isinstance(plant, MePlant):
        plant.restart_integrator()
    return state


def restore(master: Master, state: MasterState, replace: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """Puts the co-simulation back to ``state`` (which stays valid: it can be restored again); ``replace``
    (indices, values): those of the plant's continuous states set (``fmi2SetContinuousStates``) before its
    integrator starts there."""
    plant = master.plant
    assert plant is not None and state.owner is master
    plant.instance.setFMUstate(state.plant_fmu_state)
    if replace is not None:
        x = get_states(master)
        x[replace[0]] = replace[1]
        plant.instance.setContinuousStates(np.ascontiguousarray(x).ctypes.data_as(POINTER(c_double)), plant.nx)
    fields = state.plant
    for name in _PLANT_FIELDS:
        if name in fields:
            setattr(plant, name, fields[name])
    plant.current_inputs.clear()
    plant.current_inputs.update(fields["current_inputs"])
    plant._held[:] = fields["held"]
    del plant.events[fields["events"]:]
    for name, saved in state.controllers.items():
        c = master.controllers[name]
        c.instance.setFMUstate(saved.fmu_state)
        _restore_block(c.reader, saved.outputs)
        if saved.writer is not None:
            np.copyto(c.writer._values, saved.writer)
        c.applied = c.outputs if saved.applied is None else copy.deepcopy(saved.applied)
        c.delay = copy.deepcopy(saved.delay)
        c.inputs = dict(saved.inputs)
        c.stepped = saved.stepped
        np.copyto(c.step_time, saved.step_time)
    for signal, (stages, value) in state.chains.items():
        chain = master.chains[signal]
        for stage, saved_stage in zip(chain.stages, stages):
            vars(stage).update({k: copy.deepcopy(v) for k, v in saved_stage.items()})
        chain.value = value
    _restore_block(master.plant_reader, state.plant_values)
    master._input_values[:] = state.input_values
    master.fall_time = state.fall_time
    master._section_hit = False
    master._at[:] = state.at
    if isinstance(plant, MePlant):
        plant.calls.set_time(plant.time)
        plant.restart_integrator()
    elif not isinstance(plant, CsPlant):
        raise TypeError(type(plant).__name__)


def check_serializable(master: Master) -> str:
    """"" when every FMU of the run can serialize its state (a saved state can then go to another process),
    else which cannot."""
    plan = master.plan
    side = plan.plant.description.modelExchange if master.scenario.plant_interface == "model_exchange" \
        else plan.plant.description.coSimulation
    if side is None or not side.canSerializeFMUstate:
        return f"the plant {plan.plant.path.name} cannot serialize its FMU state"
    for name, controller in plan.controllers.items():
        side = controller.fmu.description.coSimulation
        if side is None or not side.canSerializeFMUstate:
            return f"controller '{name}' ({controller.fmu.path.name}) cannot serialize its FMU state"
    return ""


def to_bytes(state: MasterState) -> bytes:
    """A saved state as bytes (``fmi2SerializeFMUstate`` for the FMUs): ``from_bytes`` in another process with
    the same scenario restores it there."""
    owner = state.owner
    assert owner.plant is not None
    controllers = {name: (owner.controllers[name].instance.serializeFMUstate(saved.fmu_state),
                          {k: v for k, v in vars(saved).items() if k != "fmu_state"})
                   for name, saved in state.controllers.items()}
    fields = {k: v for k, v in vars(state).items() if k not in ("owner", "plant_fmu_state", "controllers")}
    return pickle.dumps({"fields": fields, "plant": owner.plant.instance.serializeFMUstate(state.plant_fmu_state),
                         "controllers": controllers})


def from_bytes(master: Master, data: bytes) -> MasterState:
    """``to_bytes``'s state, for ``master`` (built from the same scenario)."""
    assert master.plant is not None
    content = pickle.loads(data)
    controllers = {name: _ControllerState(fmu_state=master.controllers[name].instance.deSerializeFMUstate(blob),
                                          **rest)
                   for name, (blob, rest) in content["controllers"].items()}
    return MasterState(**content["fields"], plant_fmu_state=master.plant.instance.deSerializeFMUstate(content["plant"]),
                       controllers=controllers, owner=master)


def state_names(master: Master) -> list[str]:
    """The plant's continuous states in the order of its state vector (from the model description)."""
    return [unknown.variable.derivative.name for unknown in master.plan.plant.description.derivatives]


def get_states(master: Master) -> np.ndarray:
    """The plant's continuous states now."""
    plant = master.plant
    assert isinstance(plant, MePlant)
    x = np.zeros(plant.nx)
    plant.instance.getContinuousStates(x.ctypes.data_as(POINTER(c_double)), plant.nx)
    return x

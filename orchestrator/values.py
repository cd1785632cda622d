"""Reading and writing FMU variables by name, one FMI call per type."""

from __future__ import annotations

from typing import Any, TypeAlias

from fmpy.fmi2 import FMU2Model, FMU2Slave

from orchestrator.fmu import Port

Instance: TypeAlias = FMU2Model | FMU2Slave


def _kind(port: Port) -> str:
    return "Integer" if port.type == "Enumeration" else port.type


def set_values(instance: Instance, ports: dict[str, Port], values: dict[str, Any]) -> None:
    """Sets variables by name (Real as float, Integer rounded, Boolean, String)."""
    groups: dict[str, tuple[list[int], list[Any]]] = {}
    for name, value in values.items():
        port = ports[name]
        refs, vals = groups.setdefault(_kind(port), ([], []))
        refs.append(port.value_reference)
        vals.append(value)
    for kind, (refs, vals) in groups.items():
        if kind == "Real":
            instance.setReal(refs, [float(v) for v in vals])
        elif kind == "Integer":
            instance.setInteger(refs, [int(round(float(v))) for v in vals])
        elif kind == "Boolean":
            instance.setBoolean(refs, [bool(v) for v in vals])
        else:
            instance.setString(refs, [str(v) for v in vals])


class Reader:
    """Reads a fixed set of variables of one instance with one call per type."""

    def __init__(self, ports: dict[str, Port], names: list[str]) -> None:
        self.groups: dict[str, tuple[list[str], list[int]]] = {}
        for name in dict.fromkeys(names):
            port = ports[name]
            names_, refs = self.groups.setdefault(_kind(port), ([], []))
            names_.append(name)
            refs.append(port.value_reference)

    def read(self, instance: Instance, into: dict[str, Any]) -> None:
        for kind, (names, refs) in self.groups.items():
            if kind == "Real":
                values: list[Any] = instance.getReal(refs)
            elif kind == "Integer":
                values = instance.getInteger(refs)
            elif kind == "Boolean":
                values = instance.getBoolean(refs)
            else:
                values = instance.getString(refs)
            into.update(zip(names, values))

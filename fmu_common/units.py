"""The units our FMUs may declare, with their display units.

build_fmu.py writes modelDescription.xml's UnitDefinitions for them (the SI base-unit exponents from the
orchestrator's unit parser, ``orchestrator.units``, the one implementation of what a unit string means) and
converts start values written with a display unit (``15 deg``) into the SI unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

DEG = 180.0 / math.pi
RPM = 60.0 / (2.0 * math.pi)


@dataclass(frozen=True)
class Unit:
    # display name -> factor, with value_display = factor * value_si (FMI 2.0 DisplayUnit)
    display: dict[str, float] = field(default_factory=dict)

    def base(self, name: str) -> dict[str, int] | None:
        """The SI base-unit exponents of unit ``name`` (None when one is not an integer: FMI 2.0 has none)."""
        from orchestrator.units import DIMENSIONS, parse_unit

        unit = parse_unit(name)
        if unit.factor != 1.0 or unit.offset != 0.0:
            raise ValueError(f"unit {name!r} is not an SI unit (factor {unit.factor})")
        if not all(float(e).is_integer() for e in unit.exponents):
            return None
        return {d: int(e) for d, e in zip(DIMENSIONS, unit.exponents) if e}


UNITS: dict[str, Unit] = {
    "1": Unit(),
    "s": Unit(),
    "Hz": Unit(),
    "1/s": Unit(),
    "m": Unit({"mm": 1000.0, "cm": 100.0}),
    "m/s": Unit(),
    "m/s2": Unit(),
    "kg": Unit(),
    "kg/m": Unit(),
    "kg/(m.s)": Unit(),
    "kg.m2": Unit(),
    "rad": Unit({"deg": DEG}),
    "rad/s": Unit({"deg/s": DEG, "rpm": RPM}),
    "rad/s2": Unit({"deg/s2": DEG}),
    "N": Unit(),
    "N/s": Unit(),
    "N/N": Unit(),
    "N/m": Unit(),
    "N.s/m": Unit(),
    # kg.m^-0.5.s^-2: FMI 2.0 base-unit exponents are integers, so these carry no BaseUnit
    "N/m1.5": Unit(),
    "N.s/m1.5": Unit(),
    "N.m": Unit(),
    "N.m/kg": Unit(),
    "N.m/(kg.s)": Unit(),
    "N.m/rad": Unit(),
    "N.m.s/rad": Unit(),
    "N.m.s2/rad2": Unit(),
    "N.m.s2/rad4": Unit(),
    "N.m/A": Unit(),
    "A": Unit(),
    "A/rad": Unit({"A/deg": 1.0 / DEG}),
    "A.s/rad": Unit({"A/rpm": 1.0 / RPM}),
    "V": Unit(),
    "Ohm": Unit(),
    "W": Unit(),
    "J": Unit(),
}


def to_si(value: object, unit: str | None, where: str) -> float:
    """Converts a start value such as ``15 deg`` (a display unit of ``unit``) to SI."""
    if isinstance(value, bool):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"{where}: expected a number or '<number> <display unit>', got {value!r}")
    text = value.strip()
    number, _, display = text.partition(" ")
    try:
        magnitude = float(number)
    except ValueError:
        raise ValueError(f"{where}: cannot read {value!r} as '<number> <display unit>'") from None
    display = display.strip()
    if not display or display == unit:
        return magnitude
    if unit is None or unit not in UNITS:
        raise ValueError(f"{where}: display unit {display!r} given but the variable's unit is {unit!r}")
    factors = UNITS[unit].display
    if display not in factors:
        raise ValueError(
            f"{where}: {display!r} is not a display unit of {unit!r} (known: {', '.join(factors) or 'none'})"
        )
    return magnitude / factors[display]

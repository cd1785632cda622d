"""Unit strings to SI dimensions and factors, for the wiring checks.

A unit is known from the FMU's ``UnitDefinitions`` (``BaseUnit`` exponents, factor, offset) or, when the FMU
gives no base unit, parsed from its name: SI symbols with prefixes (``mm``, ``kN``), ``.``/``*`` products,
``/`` quotients, integer or decimal exponents (``m/s2``, ``N/m1.5``) and a few common non-SI units.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

DIMENSIONS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class SiUnit:
    """value_SI = factor * value + offset, in the dimension given by exponents of DIMENSIONS."""

    exponents: tuple[float, ...]
    factor: float = 1.0
    offset: float = 0.0

    def __mul__(self, other: SiUnit) -> SiUnit:
        return SiUnit(tuple(a + b for a, b in zip(self.exponents, other.exponents)), self.factor * other.factor)

    def power(self, exponent: float) -> SiUnit:
        return SiUnit(tuple(a * exponent for a in self.exponents), self.factor ** exponent)


def _dims(**exponents: float) -> tuple[float, ...]:
    return tuple(float(exponents.get(d, 0)) for d in DIMENSIONS)


_SYMBOLS: dict[str, SiUnit] = {
    "1": SiUnit(_dims()),
    "m": SiUnit(_dims(m=1)),
    "s": SiUnit(_dims(s=1)),
    "g": SiUnit(_dims(kg=1), 1e-3),
    "A": SiUnit(_dims(A=1)),
    "K": SiUnit(_dims(K=1)),
    "mol": SiUnit(_dims(mol=1)),
    "cd": SiUnit(_dims(cd=1)),
    "rad": SiUnit(_dims(rad=1)),
    "N": SiUnit(_dims(kg=1, m=1, s=-2)),
    "J": SiUnit(_dims(kg=1, m=2, s=-2)),
    "W": SiUnit(_dims(kg=1, m=2, s=-3)),
    "V": SiUnit(_dims(kg=1, m=2, s=-3, A=-1)),
    "Ohm": SiUnit(_dims(kg=1, m=2, s=-3, A=-2)),
    "Pa": SiUnit(_dims(kg=1, m=-1, s=-2)),
    "Hz": SiUnit(_dims(s=-1)),
    "C": SiUnit(_dims(A=1, s=1)),
}
# non-SI units that take no prefix
_NON_SI: dict[str, SiUnit] = {
    "deg": SiUnit(_dims(rad=1), math.pi / 180.0),
    "rpm": SiUnit(_dims(rad=1, s=-1), 2.0 * math.pi / 60.0),
    "min": SiUnit(_dims(s=1), 60.0),
    "h": SiUnit(_dims(s=1), 3600.0),
    "kg": SiUnit(_dims(kg=1)),
}
_PREFIXES = {"G": 1e9, "M": 1e6, "k": 1e3, "h": 1e2, "d": 1e-1, "c": 1e-2, "m": 1e-3, "u": 1e-6, "µ": 1e-6,
             "n": 1e-9}
_TOKEN = re.compile(r"\s*(?:(?P<sym>[A-Za-zµ]+|1)(?:\^?(?P<exp>[-+]?\d+(?:\.\d+)?))?|(?P<op>[./*()]))")


class UnitSyntaxError(ValueError):
    pass


def _symbol(name: str) -> SiUnit:
    if name in _NON_SI:
        return _NON_SI[name]
    if name in _SYMBOLS:
        return _SYMBOLS[name]
    for prefix, scale in _PREFIXES.items():
        if name.startswith(prefix) and name[len(prefix):] in _SYMBOLS and name[len(prefix):] != "1":
            base = _SYMBOLS[name[len(prefix):]]
            return SiUnit(base.exponents, base.factor * scale)
    raise UnitSyntaxError(f"unknown unit symbol {name!r}")


def _tokens(text: str) -> list[tuple[str, str | None]]:
    out: list[tuple[str, str | None]] = []
    position = 0
    text = text.strip()
    while position < len(text):
        match = _TOKEN.match(text, position)
        if not match or match.end() == position:
            raise UnitSyntaxError(f"cannot read unit {text!r} at {text[position:]!r}")
        position = match.end()
        if match.group("op"):
            out.append((match.group("op"), None))
        else:
            out.append((match.group("sym"), match.group("exp")))
    return out


def parse_unit(text: str) -> SiUnit:
    """Parses a unit name such as ``N.m/(kg.s)`` or ``mm``."""
    tokens = _tokens(text)
    position = 0

    def product() -> SiUnit:
        nonlocal position
        result = SiUnit(_dims())
        dividing = False
        while position < len(tokens):
            token, exponent = tokens[position]
            if token == ")":
                return result
            position += 1
            if token in (".", "*"):
                continue
            if token == "/":
                dividing = True
                continue
            if token == "(":
                factor = product()
                if position >= len(tokens) or tokens[position][0] != ")":
                    raise UnitSyntaxError(f"unbalanced parentheses in {text!r}")
                position += 1
            else:
                factor = _symbol(token).power(float(exponent) if exponent else 1.0)
            result = result * (factor.power(-1.0) if dividing else factor)
        return result

    unit = product()
    if position != len(tokens):
        raise UnitSyntaxError(f"unbalanced parentheses in {text!r}")
    return unit


def si_unit(name: str | None, definitions: dict[str, SiUnit] | None = None) -> SiUnit | None:
    """The SI description of a unit name: the FMU's definition first, else parsed; None if unknown."""
    if name is None or name == "":
        return None
    if definitions and name in definitions:
        return definitions[name]
    try:
        return parse_unit(name)
    except UnitSyntaxError:
        return None


def conversion(source: SiUnit, target: SiUnit) -> tuple[float, float] | None:
    """(gain, offset) with value_target = gain * value_source + offset, or None if incompatible."""
    if any(not math.isclose(a, b, abs_tol=1e-12) for a, b in zip(source.exponents, target.exponents)):
        return None
    gain = source.factor / target.factor
    offset = (source.offset - target.offset) / target.factor
    return gain, offset

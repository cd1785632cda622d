"""The ctypes side of the C structs shared with the master's C helpers, built from the helpers' own description.

Each struct is declared once, in C, as a field list (``orchestrator/cstruct.h``); a helper describes its structs
as text (a line ``name size`` per struct, then `` field offset kind count type`` per field). ``structures`` builds
a ctypes ``Structure`` per struct from that and checks that ctypes lays it out as the compiler did: every
field's offset and the size. A mismatch is a ``LayoutError`` naming the field, never a silently wrong address.
"""

from __future__ import annotations

import ctypes
from ctypes import Structure, c_double, c_int, c_long, c_longlong, c_size_t, c_uint, c_void_p
from typing import Any

KINDS: dict[str, Any] = {"p": c_void_p, "l": c_long, "i": c_int, "u": c_uint, "z": c_size_t, "q": c_longlong,
                         "d": c_double}


class LayoutError(RuntimeError):
    """ctypes would lay a struct out otherwise than the C compiler did."""


def parse(text: str) -> list[tuple[str, int, list[tuple[str, int, str, int, str]]]]:
    """[(struct, size, [(field, offset, kind, count, type)])] from a helper's description."""
    structs: list[tuple[str, int, list[tuple[str, int, str, int, str]]]] = []
    for line in text.splitlines():
        if not line.strip():
            continue
        if not line.startswith(" "):
            name, size = line.split()
            structs.append((name, int(size), []))
            continue
        field, offset, kind, count, ctype = line.split(maxsplit=4)
        structs[-1][2].append((field, int(offset), kind, int(count), ctype))
    return structs


def structures(text: str) -> dict[str, type[Structure]]:
    """The ctypes Structure of every struct described in ``text``, checked against the C layout."""
    built: dict[str, type[Structure]] = {}
    for name, size, fields in parse(text):
        members: list[tuple[str, Any]] = []
        for field, _, kind, count, ctype in fields:
            base = built[ctype] if kind == "S" else KINDS[kind]
            members.append((field, base * count if count > 1 else base))
        cls = type(name, (Structure,), {"_fields_": members})
        for field, offset, _, _, _ in fields:
            if getattr(cls, field).offset != offset:
                raise LayoutError(f"{name}.{field}: C puts it at byte {offset}, ctypes at "
                                  f"{getattr(cls, field).offset}")
        if ctypes.sizeof(cls) != size:
            raise LayoutError(f"{name}: C's size is {size} bytes, ctypes' {ctypes.sizeof(cls)}")
        built[name] = cls
    return built

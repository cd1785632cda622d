"""The master's C helpers, built at install time (``pip install -e .``: pyproject.toml's ``ext-modules``).

A helper is one C file next to this module (``orchestrator/<name>.c``, with the headers of this folder it
includes), built into the package ``orchestrator.ext``: the CPython extension modules ``csloop`` and ``fmicalls``, and ``cvode_callbacks``, a plain shared library that ``orchestrator.native`` loads with ctypes.
Nothing is compiled at run time. With ``ORCHESTRATOR_NATIVE=0`` ``load`` returns None and the callers use their
Python code (same results, slower); a helper that is missing is an error that says how to build it.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
from pathlib import Path
from types import ModuleType

_cache: dict[str, ModuleType | None] = {}


class NotBuilt(ImportError):
    """A helper of orchestrator.ext is not built (the package was not installed with pip)."""


def enabled() -> bool:
    return os.environ.get("ORCHESTRATOR_NATIVE", "1").strip().lower() not in ("0", "false", "no", "off")


def built(name: str) -> Path:
    """The file of the built helper ``orchestrator.ext.<name>``."""
    spec = importlib.util.find_spec(f"orchestrator.ext.{name}")
    if spec is None or spec.origin is None:
        raise NotBuilt(f"orchestrator.ext.{name} is not built: run `pip install -e .` (make setup) in the repository, "
                       "or set ORCHESTRATOR_NATIVE=0 for the Python code")
    return Path(spec.origin)


def load(name: str) -> ModuleType | None:
    """The extension module ``orchestrator.ext.<name>``, or None with ORCHESTRATOR_NATIVE=0."""
    if name in _cache:
        return _cache[name]
    if not enabled():
        _cache[name] = None
        return None
    built(name)
    module = importlib.import_module(f"orchestrator.ext.{name}")
    _cache[name] = module
    return module


def forget() -> None:
    """Load again on the next ``load`` (tests switch ORCHESTRATOR_NATIVE on and off)."""
    _cache.clear()

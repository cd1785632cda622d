"""The master's C helpers, built at install time (``pip install -e .``: pyproject.toml's ``ext-modules``).

A helper is one C file next to this module (``orchestrator/<name>.c``, with the headers of this folder it
includes), built into the package ``orchestrator.ext``: the CPython extension modules ``csloop`` and ``fmicalls``,
and ``cvode_callbacks``, a plain shared library that ``orchestrator.native`` loads with ctypes. Nothing is
compiled at run time; a helper that is missing is an error that says how to build it.
"""

from __future__ import annotations

import importlib
import importlib.util
from pathlib import Path
from types import ModuleType


class NotBuilt(ImportError):
    """A helper of orchestrator.ext is not built (the package was not installed with pip)."""


def built(name: str) -> Path:
    """The file of the built helper ``orchestrator.ext.<name>``."""
    spec = importlib.util.find_spec(f"orchestrator.ext.{name}")
    if spec is None or spec.origin is None:
        raise NotBuilt(f"orchestrator.ext.{name} is not built: run `pip install -e .` (make setup) in the repository")
    return Path(spec.origin)


def load(name: str) -> ModuleType:
    """The extension module ``orchestrator.ext.<name>``."""
    built(name)
    return importlib.import_module(f"orchestrator.ext.{name}")

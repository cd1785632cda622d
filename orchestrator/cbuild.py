"""The master's C helpers: small CPython extension modules compiled on first use into a private cache.

A helper is one C file next to this module (``orchestrator/<name>.c``) that defines the extension module
``<name>``; it may include headers of this folder (``#include "x.h"``). It is compiled once with the C compiler
(``cc``, or ``$CC``) against this Python's headers into the first usable cache folder (``ORCHESTRATOR_CACHE``,
then ``~/.cache/orchestrator``, then the temporary folder), under a file name that carries a hash of the source
and its headers, the Python version and the platform, and imported from there. A call into such a module costs
some 0.05 us, a ctypes call some 0.4 us. Without a compiler, Python's headers or a private cache folder, or with
``ORCHESTRATOR_NATIVE=0``, ``load`` returns None and the caller uses its Python code instead (same results,
slower).
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path
from types import ModuleType

HERE = Path(__file__).resolve().parent
LOCAL_INCLUDE = re.compile(r'^#include "([^"/]+\.h)"', re.MULTILINE)  # headers next to the sources (in the hash)
_cache: dict[str, ModuleType | None] = {}


def enabled() -> bool:
    return os.environ.get("ORCHESTRATOR_NATIVE", "1").strip().lower() not in ("0", "false", "no", "off")


def cache_dirs() -> list[Path]:
    dirs = []
    if os.environ.get("ORCHESTRATOR_CACHE"):
        dirs.append(Path(os.environ["ORCHESTRATOR_CACHE"]))
    dirs.append(Path.home() / ".cache" / "orchestrator")
    dirs.append(Path(tempfile.gettempdir()) / f"orchestrator-{os.getuid() if hasattr(os, 'getuid') else 0}")
    return dirs


def private(folder: Path) -> bool:
    """Ours and not writable by others: a shared library is loaded from here."""
    if not hasattr(os, "getuid"):
        return True
    info = folder.stat()
    return info.st_uid == os.getuid() and not info.st_mode & 0o022


def _compile(source: str, target: Path) -> bool:
    compiler = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    include = sysconfig.get_paths().get("include")
    if compiler is None or not include or not (Path(include) / "Python.h").is_file():
        return False
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        path = Path(tmp) / "helper.c"
        path.write_text(source)
        built = Path(tmp) / target.name
        done = subprocess.run([compiler, "-O2", "-shared", "-fPIC", f"-I{include}", f"-I{HERE}", "-o", str(built),
                               str(path)],
                              capture_output=True, text=True)
        if done.returncode != 0 or not built.is_file():
            return False
        os.replace(built, target)  # atomic: a concurrent run sees the old file or the new one, never half of it
    return True


def _import(name: str, path: Path) -> ModuleType:
    loader = importlib.machinery.ExtensionFileLoader(name, str(path))
    spec = importlib.util.spec_from_file_location(name, str(path), loader=loader)
    assert spec is not None
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def load(name: str) -> ModuleType | None:
    """The extension module compiled from ``orchestrator/<name>.c``, or None."""
    if name in _cache:
        return _cache[name]
    _cache[name] = None
    if not enabled():
        return None
    try:
        source = (HERE / f"{name}.c").read_text()
        headers = "".join((HERE / header).read_text() for header in LOCAL_INCLUDE.findall(source))
    except OSError:
        return None
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    key = hashlib.sha256(f"{source}{headers}{sys.version}{platform.machine()}{sys.platform}".encode()).hexdigest()[:16]
    for folder in cache_dirs():
        target = folder / f"{name}_{key}{suffix}"
        try:
            folder.mkdir(parents=True, exist_ok=True, mode=0o700)
            if not private(folder):
                continue
            if not target.is_file() and not _compile(source, target):
                return None  # no compiler, no headers, or the source does not compile: no other folder helps
            module = _import(name, target)
        except (OSError, ImportError):
            continue
        _cache[name] = module
        return module
    return None


def forget() -> None:
    """Load again on the next ``load`` (tests switch ORCHESTRATOR_NATIVE on and off)."""
    _cache.clear()

"""FMU files: safe extraction, the model description, ports, instantiation through FMPy.

A vendor FMU is untrusted: an archive from somewhere plus native code. ``open_fmu`` refuses, with one
``FmuError`` line naming the file (and the archive member), before anything is written:

* members that are symbolic links (or devices, FIFOs: anything but files and folders), absolute paths,
  Windows drive paths, or paths with ``..`` components, backslashes read as separators as Windows would;
* archives that are not readable: not a zip, truncated, corrupt compressed data, CRC mismatches, encrypted
  members or unknown compression methods ("FILE: not a readable zip archive (...)"); every member is read
  and checked before extraction;
* archives that unpack to more than ``ORCHESTRATOR_MAX_UNPACKED`` bytes in all (default 2 GiB; the sum of the
  members' declared sizes, which zipfile enforces while reading), and members larger than 8 MiB that
  unpack to more than 1000 times their compressed size (a zip bomb: deflate itself cannot exceed ~1032:1);
* a ``modelIdentifier`` (of either interface) that is not a plain file name, since the binary's path
  ``binaries/<platform>/<modelIdentifier>.so`` is built from it.

Extraction folders: each FMU is extracted into a new folder ``orch_<stem>_<random>`` in the temp dir
(``tempfile.gettempdir()``), which ``FmuFile.cleanup`` removes. Each folder holds a marker file
``.orch_owner`` with the owning process's pid, its start time and the host name, written before extraction.
A process killed before its cleanup leaves its folder behind; the first ``open_fmu`` of a process (or
``remove_leftovers``) removes every ``orch_*`` folder whose marker names a process on this host that no
longer runs (or whose pid now belongs to a process started later). Folders without a readable marker, of
other hosts, or of other users are left alone. On Windows leftovers are not looked for.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import socket
import stat
import tempfile
import zipfile
import zlib
from ctypes import byref
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.model_description import ModelDescription, read_model_description

from orchestrator import beacon
from orchestrator.errors import FmuError, UserError
from orchestrator.units import DIMENSIONS, SiUnit

LOG_LABELS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

EXTRACT_PREFIX = "orch_"  # extraction folders: orch_<stem>_<random> in the temp dir
OWNER_MARKER = ".orch_owner"  # in each extraction folder: "<pid> <start time or -> <host>"
MAX_UNPACKED_ENV = "ORCHESTRATOR_MAX_UNPACKED"
DEFAULT_MAX_UNPACKED = 2 << 30  # bytes, all members together
BOMB_RATIO = 1000  # a member unpacking to more than this many times its compressed size ...
BOMB_MIN_SIZE = 8 << 20  # ... and to more than this many bytes is refused as a zip bomb


@dataclass(frozen=True)
class Port:
    """One variable of an FMU as the wiring and the CLI see it."""

    name: str
    value_reference: int
    type: str  # Real, Integer, Boolean, String, Enumeration
    causality: str
    variability: str
    unit: str | None
    start: str | None
    description: str | None
    items: dict[int, str] | None = None  # an Enumeration's values -> "name: description" (its declared type)


@dataclass
class FmuFile:
    """An extracted FMU: where it came from, where it lives now, what it declares."""

    path: Path
    unzipdir: Path
    description: ModelDescription
    sha256: str
    ports: dict[str, Port] = field(default_factory=dict)
    units: dict[str, SiUnit] = field(default_factory=dict)

    @property
    def has_model_exchange(self) -> bool:
        return self.description.modelExchange is not None

    @property
    def has_co_simulation(self) -> bool:
        return self.description.coSimulation is not None

    @property
    def default_step(self) -> float | None:
        experiment = self.description.defaultExperiment
        if experiment is None or experiment.stepSize is None:
            return None
        return float(experiment.stepSize)

    @property
    def variable_step(self) -> bool:
        cs = self.description.coSimulation
        return bool(cs is not None and cs.canHandleVariableCommunicationStepSize)

    def cleanup(self) -> None:
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def _member_problem(name: str, mode: int) -> str | None:
    """Why an archive member may not be extracted, or None. ``mode``: the Unix mode in external_attr."""
    kind = stat.S_IFMT(mode)
    if kind == stat.S_IFLNK:
        return "it is a symbolic link"
    if kind not in (0, stat.S_IFREG, stat.S_IFDIR):
        return "it is not a regular file or folder"
    if name.startswith(("/", "\\")):
        return "it is an absolute path"
    if len(name) > 1 and name[1] == ":":
        return "it names a Windows drive"
    if ".." in PurePosixPath(name).parts:
        return "it would be written outside the extraction folder"
    if ".." in PurePosixPath(name.replace("\\", "/")).parts:
        return "it would be written outside the extraction folder on Windows (a backslash separates folders there)"
    if PurePosixPath(name.replace("\\", "/")).parts == (OWNER_MARKER,):
        return "the name is reserved for the extraction folder's owner marker"
    return None


def max_unpacked() -> int:
    """The limit on an FMU's unpacked size in bytes: ``ORCHESTRATOR_MAX_UNPACKED``, else 2 GiB."""
    text = os.environ.get(MAX_UNPACKED_ENV, "").strip()
    if not text:
        return DEFAULT_MAX_UNPACKED
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise UserError(f"{MAX_UNPACKED_ENV}={text!r}: expected a number of bytes")
    return value


def _unreadable(path: Path, exc: BaseException, member: str | None = None) -> FmuError:
    where = f"member {member!r}: " if member is not None else ""
    return FmuError(f"{path}: not a readable zip archive ({where}{exc or type(exc).__name__})")


# what reading a damaged, truncated, encrypted or exotic archive raises
_READ_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, OSError, RuntimeError, NotImplementedError, ValueError)


def safe_extract(path: Path, target: Path) -> None:
    """Extracts an FMU into ``target``, after checking every member (see the module docstring): a refused
    archive writes nothing."""
    if not path.is_file():
        raise FmuError(f"{path}: FMU file not found")
    try:
        archive = zipfile.ZipFile(path)
    except _READ_ERRORS as exc:
        raise _unreadable(path, exc) from None
    root = target.resolve()
    with archive:
        members = archive.infolist()
        for info in members:
            problem = _member_problem(info.filename, info.external_attr >> 16)
            destination = (root / info.filename).resolve()
            if problem is None and destination != root and root not in destination.parents:
                problem = "it would be written outside the extraction folder"
            if problem is not None:
                raise FmuError(f"{path}: refusing unsafe archive member {info.filename!r}: {problem}")
        limit = max_unpacked()
        total = sum(info.file_size for info in members)
        if total > limit:
            largest = max(members, key=lambda info: info.file_size)
            raise FmuError(f"{path}: unpacks to {total} bytes, more than the limit of {limit} bytes (largest "
                           f"member {largest.filename!r}: {largest.file_size} bytes; {MAX_UNPACKED_ENV} sets the "
                           "limit)")
        for info in members:
            if info.file_size > BOMB_MIN_SIZE and info.file_size > BOMB_RATIO * max(info.compress_size, 1):
                raise FmuError(f"{path}: refusing archive member {info.filename!r}: it unpacks from "
                               f"{info.compress_size} to {info.file_size} bytes, more than {BOMB_RATIO} times its "
                               "compressed size (a zip bomb?)")
        if "modelDescription.xml" not in archive.namelist():
            raise FmuError(f"{path}: not a valid FMU: no modelDescription.xml at the archive root")
        for info in members:  # decompress and check every CRC before writing anything
            try:
                with archive.open(info) as stream:
                    while stream.read(1 << 20):
                        pass
            except _READ_ERRORS as exc:
                raise _unreadable(path, exc, info.filename) from None
        try:
            archive.extractall(root)
        except _READ_ERRORS as exc:  # the file changed since it was checked, or the disk is full
            raise FmuError(f"{path}: cannot extract into {root}: {exc}") from None


def _ports(description: ModelDescription) -> dict[str, Port]:
    ports: dict[str, Port] = {}
    for variable in description.modelVariables:
        unit = variable.unit
        if unit is None and variable.declaredType is not None:
            unit = getattr(variable.declaredType, "unit", None)
        items = None
        if variable.type == "Enumeration" and variable.declaredType is not None:
            items = {int(i.value): (i.description or i.name) for i in variable.declaredType.items}
        ports[variable.name] = Port(
            name=variable.name, value_reference=variable.valueReference, type=variable.type,
            causality=variable.causality, variability=variable.variability, unit=unit,
            start=variable.start, description=variable.description, items=items)
    return ports


def _units(description: ModelDescription) -> dict[str, SiUnit]:
    units: dict[str, SiUnit] = {}
    for unit in description.unitDefinitions:
        base = unit.baseUnit
        if base is None or unit.name is None:
            continue
        exponents = tuple(float(getattr(base, d)) for d in DIMENSIONS)
        units[unit.name] = SiUnit(exponents, float(base.factor), float(base.offset))
    return units


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def check_model_identifier(path: Path, identifier: str | None) -> None:
    """The binary is found at ``binaries/<platform>/<modelIdentifier>.so``: the identifier must be a plain name."""
    text = identifier or ""
    if not text or any(c in text for c in "/\\:\0") or ".." in text:
        raise FmuError(f"{path}: modelIdentifier {text!r} is not a plain file name")


def _process_start(pid: int) -> str | None:
    """The start time of a process in clock ticks after boot (Linux), or None where unknown."""
    try:
        stat_line = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = stat_line[stat_line.rfind(")") + 2:].split()  # the name in parentheses may contain spaces
    return fields[19] if len(fields) > 19 else None


def _owner_line() -> str:
    pid = os.getpid()
    return f"{pid} {_process_start(pid) or '-'} {socket.gethostname()}\n"


def _owner_is_gone(marker: Path) -> bool:
    """Whether the marker names a process on this host that no longer runs; False when in doubt."""
    try:
        fields = marker.read_text().split()
        pid = int(fields[0])
    except (OSError, ValueError, IndexError, UnicodeDecodeError):
        return False
    start = fields[1] if len(fields) > 1 and fields[1] != "-" else None
    host = fields[2] if len(fields) > 2 else None
    if pid <= 0 or (host is not None and host != socket.gethostname()):
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:  # EPERM: it exists, as someone else
        return False
    return start is not None and _process_start(pid) not in (None, start)  # the pid went to a newer process


def remove_leftovers(tempdir: Path | str | None = None) -> list[Path]:
    """Removes extraction folders (``orch_*`` in the temp dir) whose owning process is dead; returns them."""
    if os.name != "posix":  # os.kill(pid, 0) would terminate the process on Windows
        return []
    base = Path(tempdir if tempdir is not None else tempfile.gettempdir())
    removed: list[Path] = []
    try:
        entries = list(os.scandir(base))
    except OSError:
        return removed
    for entry in entries:
        try:
            if (not entry.name.startswith(EXTRACT_PREFIX) or not entry.is_dir(follow_symlinks=False)
                    or entry.stat(follow_symlinks=False).st_uid != os.getuid()):
                continue
        except OSError:
            continue
        marker = Path(entry.path) / OWNER_MARKER
        if marker.is_file() and not marker.is_symlink() and _owner_is_gone(marker):
            shutil.rmtree(entry.path, ignore_errors=True)
            removed.append(Path(entry.path))
    return removed


_leftovers_removed = False


def open_fmu(path: Path | str) -> FmuFile:
    """Extracts an FMU into a temporary folder and reads its model description (FMI 2.0 only).

    Refuses unsafe or unreadable archives and bad modelIdentifiers (see the module docstring); the first call
    in a process removes the extraction folders that dead processes left behind."""
    global _leftovers_removed
    if not _leftovers_removed:
        _leftovers_removed = True
        remove_leftovers()
    path = Path(path)
    unzipdir = Path(tempfile.mkdtemp(prefix=f"{EXTRACT_PREFIX}{path.stem}_"))
    try:
        (unzipdir / OWNER_MARKER).write_text(_owner_line())
        safe_extract(path, unzipdir)
        try:
            description = read_model_description(str(unzipdir / "modelDescription.xml"), validate=True)
        except Exception as exc:  # FMPy raises plain Exceptions for invalid descriptions
            raise FmuError(f"{path}: invalid modelDescription.xml: {exc}") from None
        if description.fmiVersion != "2.0":
            raise FmuError(f"{path}: FMI version {description.fmiVersion} is not supported (expected 2.0)")
        for interface in (description.coSimulation, description.modelExchange):
            if interface is not None:
                check_model_identifier(path, interface.modelIdentifier)
        return FmuFile(path=path.resolve(), unzipdir=unzipdir, description=description, sha256=sha256_of(path),
                       ports=_ports(description), units=_units(description))
    except BaseException:
        shutil.rmtree(unzipdir, ignore_errors=True)
        raise


# FMPy's formatting proxy (fmpy.logging.addLoggerProxy) forwards every FMU's messages to one global
# logger: the last one registered. So there is one logger for the whole process, kept alive for its
# lifetime, and it dispatches on the componentEnvironment pointer that each LogBook gives its FMU.
_LOGBOOKS: dict[int, "LogBook"] = {}
_next_logbook_id = 1


def _dispatch(component: object, instance: bytes, status: int, category: bytes, message: bytes) -> None:
    book = _LOGBOOKS.get(int(component or 0))  # type: ignore[call-overload]
    if book is not None:
        book._log(component, instance, status, category, message)
    else:  # an FMU instantiated with FMPy's default callbacks: print, as FMPy would
        print(f"[{LOG_LABELS[min(int(status), 5)]}] {message.decode('utf-8', errors='replace') if message else ''}")


_PROCESS_LOGGER = fmi2CallbackLoggerTYPE(_dispatch)


class LogBook:
    """Collects an FMU instance's log messages; the last errors explain a failed call."""

    def __init__(self, name: str, echo: bool = False) -> None:
        global _next_logbook_id
        self.name = name
        self.echo = echo
        self.messages: list[tuple[int, str, str]] = []
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = _PROCESS_LOGGER
        from fmpy import calloc, free

        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.key = _next_logbook_id
        _next_logbook_id += 1
        self.callbacks.componentEnvironment = self.key
        _LOGBOOKS[self.key] = self
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(byref(self.callbacks))

    def close(self) -> None:
        """Stops collecting (after the FMU instance is freed)."""
        _LOGBOOKS.pop(self.key, None)

    def _log(self, component: object, instance: bytes, status: int, category: bytes, message: bytes) -> None:
        text = message.decode("utf-8", errors="replace") if message else ""
        cat = category.decode("utf-8", errors="replace") if category else ""
        self.messages.append((int(status), cat, text))
        if len(self.messages) > 1000:
            del self.messages[:500]
        if self.echo:
            print(f"[{self.name}] {LOG_LABELS[min(int(status), 5)]}: {text}")

    def last_problem(self) -> str | None:
        for status, _, text in reversed(self.messages):
            if status >= 1:
                return text
        return self.messages[-1][2] if self.messages else None


def instantiate(fmu: FmuFile, kind: str, instance_name: str, logbook: LogBook) -> FMU2Model | FMU2Slave:
    """Loads the binary and instantiates it as ``model_exchange`` or ``co_simulation``."""
    description = fmu.description
    if kind == "model_exchange":
        if description.modelExchange is None:
            raise FmuError(f"{fmu.path}: the FMU has no Model Exchange interface")
        cls: type[FMU2Model] | type[FMU2Slave] = FMU2Model
        identifier = description.modelExchange.modelIdentifier
    else:
        if description.coSimulation is None:
            raise FmuError(f"{fmu.path}: the FMU has no Co-Simulation interface")
        cls = FMU2Slave
        identifier = description.coSimulation.modelIdentifier
    check_model_identifier(fmu.path, identifier)
    try:
        instance = cls(guid=description.guid, unzipDirectory=str(fmu.unzipdir), modelIdentifier=identifier,
                       instanceName=instance_name)
    except Exception as exc:
        raise FmuError(f"{fmu.path}: cannot load the binary for this platform: {exc}") from None
    slot = beacon.register(instance_name)  # a supervised run names the FMU of a call that crashes or hangs
    beacon.watch(instance)
    try:
        instance.instantiate(callbacks=logbook.callbacks, loggingOn=False)
    except Exception as exc:
        reason = logbook.last_problem()
        raise FmuError(f"{fmu.path}: fmi2Instantiate failed: {reason or exc}") from None
    beacon.registered(slot, instance.component or 0)
    # the standard status categories explain a failed call; chatty ones (events, all) stay off
    status_categories = [c.name for c in description.logCategories if c.name.startswith("logStatus")]
    if status_categories:
        try:
            instance.setDebugLogging(True, status_categories)
        except Exception:  # an FMU that refuses only loses its explanations
            pass
    return instance

"""A run owns its results folder: claimed with a lock, emptied of an older run's files, written atomically.

``claim(folder)`` makes the folder (``--out``, or ``results/<name>``), refuses a path that is a file or cannot be
written, and takes an exclusive lock (``flock`` on ``.run.lock``: the kernel releases it when the process ends,
however it ends, so a dead run's lock never blocks the next one). A second live run into the same folder is
refused. The files an older run wrote there (``RUN_FILES``) are removed, so none survives beside the new ones.
``write_atomic`` writes a file whole or not at all (a temporary file, then ``os.replace``). Every problem is a
``UserError`` that names the folder or the file and the reason (a full disk, a read-only folder), never a
traceback.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
from typing import IO

from orchestrator.errors import UserError

RUN_FILES = ("result.csv", "summary.json", "report.png", "scenario.yaml")
LOCK_NAME = ".run.lock"


class Claim:
    """The lock on a results folder, held until ``release`` (or the end of the process)."""

    def __init__(self, folder: Path, handle: IO[str]) -> None:
        self.folder = folder
        self._handle: IO[str] | None = handle

    def release(self) -> None:
        if self._handle is not None:
            self._handle.close()  # closing the file releases the lock
            self._handle = None


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def claim(folder: Path, files: tuple[str, ...] = RUN_FILES) -> Claim:
    """Makes and locks ``folder`` for a run, and removes an older run's ``files`` from it."""
    if folder.exists() and not folder.is_dir():
        raise UserError(f"{folder}: is a file, not a results folder (give --out a folder)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handle = open(folder / LOCK_NAME, "a+")
    except OSError as exc:
        raise UserError(f"{folder}: cannot write the results folder: {_reason(exc)}") from None
    try:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.seek(0)
        owner = handle.read().strip() or "another process"
        handle.close()
        raise UserError(f"{folder}: another run is writing into this folder (pid {owner}); give --out another "
                        "folder or wait for it to end") from None
    try:
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        for name in files:
            (folder / name).unlink(missing_ok=True)
    except OSError as exc:
        handle.close()
        raise UserError(f"{folder}: cannot write the results folder: {_reason(exc)}") from None
    return Claim(folder, handle)


def write_atomic(path: Path, text: str) -> None:
    """Writes ``path`` whole or not at all; a failure is a UserError naming the file."""
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(temporary, "w") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except OSError as exc:
        try:
            temporary.unlink(missing_ok=True)
        except OSError:
            pass
        raise UserError(f"{path}: cannot write it: {_reason(exc)}") from None

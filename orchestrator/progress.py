"""A one-line progress display for long runs on a terminal (nothing when stderr is not a terminal)."""

from __future__ import annotations

import sys
from typing import TextIO


class Progress:
    def __init__(self, stream: TextIO | None = None, enabled: bool | None = None, width: int = 30) -> None:
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.width = width
        self._last = -1.0

    def __call__(self, t: float, stop: float, wall: float) -> None:
        if not self.enabled:
            return
        fraction = min(1.0, max(0.0, t / stop if stop > 0 else 1.0))
        if fraction - self._last < 0.005 and fraction < 1.0:
            return
        self._last = fraction
        filled = int(round(fraction * self.width))
        rtf = t / wall if wall > 0 else 0.0
        self.stream.write(f"\r[{'#' * filled}{'.' * (self.width - filled)}] {100 * fraction:5.1f} %  "
                          f"t = {t:7.2f} / {stop:.2f} s  {rtf:6.2f}x real time ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self._last >= 0:
            self.stream.write("\n")
            self.stream.flush()

"""The terminal progress display."""

from __future__ import annotations

import io

from orchestrator.progress import Progress


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_on_a_terminal() -> None:
    stream = _Tty()
    progress = Progress(stream=stream)
    for k in range(1, 101):
        progress(k * 0.1, 10.0, k * 0.01)
    progress.close()
    text = stream.getvalue()
    assert text.count("\r") >= 50
    assert "100.0 %" in text and "t =   10.00 / 10.00 s" in text and "10.00x real time" in text
    assert text.endswith("\n")


def test_no_progress_when_not_a_terminal() -> None:
    stream = io.StringIO()
    progress = Progress(stream=stream)
    progress(5.0, 10.0, 1.0)
    progress.close()
    assert stream.getvalue() == ""
    forced = io.StringIO()
    Progress(stream=forced, enabled=True)(5.0, 10.0, 1.0)
    assert " 50.0 %" in forced.getvalue()

"""Human-intent schedules: steps and linear ramps of plant inputs such as ``walk`` and ``speed_cmd``."""

from __future__ import annotations

from typing import Any

from orchestrator.scenario import IntentEvent

EPS = 1e-9


def start_value(port_type: str, start: str | None) -> Any:
    """The Python value of a model-description start attribute."""
    if port_type == "Boolean":
        return str(start).lower() in ("true", "1")
    if port_type in ("Integer", "Enumeration"):
        return int(start) if start is not None else 0
    if port_type == "String":
        return start or ""
    return float(start) if start is not None else 0.0


class Schedule:
    """Value of one signal over time: held before the first item; a step switches at its time
    (inclusive); a ramp goes linearly from the value it starts from to its value over [start, end]."""

    def __init__(self, initial: Any, events: list[IntentEvent]) -> None:
        self.initial = initial
        self.events = events

    def __call__(self, t: float) -> Any:
        value = self.initial
        for event in self.events:
            if t + EPS < event.start:
                break
            if event.end > event.start and t < event.end - EPS:
                fraction = (t - event.start) / (event.end - event.start)
                return value + fraction * (event.value - value)
            value = event.value
        return value

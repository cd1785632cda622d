"""Gait metrics from recorded signals: strides, stance/swing, double support, per-stride peaks, speed, fall time.

Contact: the residual (prosthetic) leg is in stance while ``grf_y`` exceeds the contact threshold, the intact
leg while the SLIP force magnitude ``hypot(slip_force_x, slip_force_y)`` does. A residual heel strike is a
rising edge of residual contact (edges closer than ``min_swing`` to the previous lift-off are bounces and are
merged). A stride runs from one residual heel strike to the next.

Per stride: duration, mean speed (hip_x travel / duration), stance fractions of both legs, double-support
fraction (both in contact), knee flexion peak in swing (max knee_angle in residual swing) and in stance (max
over the first 40 % of residual stance: the loading-response peak, before pre-swing flexion), peak |knee_torque|
and |ankle_torque| per kg, peak hip_y in residual and in intact single stance, minimum toe (ball_y) clearance
over the middle half of the residual swing.

Steady strides: walk true and speed_cmd the same at both heel strikes; in each run of strides at one
intended speed the first ``skip_strides`` are transients and left out. Metrics are averaged per intended speed,
keyed by the speed with two decimals ("1.10").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

REQUIRED = ("grf_y", "slip_force_x", "slip_force_y", "hip_x")
OPTIONAL = ("hip_y", "knee_angle", "knee_torque", "ankle_torque", "ball_y", "speed_cmd", "walk", "fallen")
METRIC_SIGNALS = REQUIRED + OPTIONAL


@dataclass
class Stride:
    start: float
    end: float
    speed_cmd: float | None
    steady: bool
    values: dict[str, float]


def rising_edges(time: np.ndarray, contact: np.ndarray, min_gap: float) -> list[int]:
    """Indices where contact starts; a start less than ``min_gap`` after the previous end is a bounce."""
    starts: list[int] = []
    last_end = -math.inf
    for i in range(1, len(contact)):
        if contact[i] and not contact[i - 1]:
            if time[i] - last_end >= min_gap or not starts:
                starts.append(i)
        if contact[i - 1] and not contact[i]:
            last_end = time[i]
    if len(contact) and contact[0]:
        pass  # the run starts in contact: not a heel strike
    return starts


def _fraction(weights: np.ndarray, mask: np.ndarray) -> float:
    total = float(np.sum(weights))
    return float(np.sum(weights[mask]) / total) if total > 0 else math.nan


def _peak(values: np.ndarray, mask: np.ndarray, absolute: bool = False) -> float:
    selected = values[mask]
    if selected.size == 0:
        return math.nan
    return float(np.max(np.abs(selected)) if absolute else np.max(selected))


def fall_time(data: dict[str, np.ndarray]) -> float | None:
    if "fallen" not in data or data["fallen"].size == 0:
        return None
    hits = np.nonzero(data["fallen"] > 0.5)[0]
    return float(data["time"][hits[0]]) if hits.size else None


def strides(data: dict[str, np.ndarray], body_mass: float = 75.0, threshold: float = 20.0,
            skip_strides: int = 2, min_swing: float = 0.1) -> list[Stride]:
    """Detects strides and computes the per-stride quantities (see the module text)."""
    if any(name not in data for name in REQUIRED):
        return []
    time = data["time"]
    order = np.argsort(time, kind="stable")
    time = time[order]
    d = {name: data[name][order] for name in data if name != "time"}
    contact_res = d["grf_y"] > threshold
    contact_int = np.hypot(d["slip_force_x"], d["slip_force_y"]) > threshold
    dt = np.empty_like(time)
    if time.size > 1:
        dt[:-1] = np.diff(time)
        dt[-1] = 0.0
    strikes = rising_edges(time, contact_res, min_swing)
    out: list[Stride] = []
    previous_speed: float | None = None
    run_length = 0
    for a, b in zip(strikes[:-1], strikes[1:]):
        window = slice(a, b)
        w = dt[window]
        res, intact = contact_res[window], contact_int[window]
        t = time[window]
        duration = float(time[b] - time[a])
        values: dict[str, float] = {
            "duration_s": duration,
            "mean_speed_mps": float((d["hip_x"][b] - d["hip_x"][a]) / duration) if duration > 0 else math.nan,
            "stance_fraction_residual": _fraction(w, res),
            "stance_fraction_intact": _fraction(w, intact),
            "double_support_fraction": _fraction(w, res & intact),
        }
        swing = ~res
        if "knee_angle" in d:
            knee = np.degrees(d["knee_angle"][window])
            values["knee_flexion_peak_swing_deg"] = _peak(knee, swing)
            stance_idx = np.nonzero(res)[0]
            early = np.zeros_like(res)
            if stance_idx.size:
                stance_end = t[stance_idx[-1]]
                early = res & (t <= t[stance_idx[0]] + 0.4 * (stance_end - t[stance_idx[0]]))
            values["knee_flexion_peak_stance_deg"] = _peak(knee, early)
        if "knee_torque" in d:
            values["knee_torque_peak_Nm_per_kg"] = _peak(d["knee_torque"][window], np.ones_like(res), True) / body_mass
        if "ankle_torque" in d:
            values["ankle_torque_peak_Nm_per_kg"] = _peak(d["ankle_torque"][window], np.ones_like(res), True) / body_mass
        if "hip_y" in d:
            hip = d["hip_y"][window] * 1000.0
            values["hip_height_peak_residual_stance_mm"] = _peak(hip, res & ~intact)
            values["hip_height_peak_intact_stance_mm"] = _peak(hip, intact & ~res)
        if "ball_y" in d:
            swing_idx = np.nonzero(swing)[0]
            middle = np.zeros_like(res)
            if swing_idx.size:
                s0, s1 = t[swing_idx[0]], t[swing_idx[-1]]
                middle = swing & (t >= s0 + 0.25 * (s1 - s0)) & (t <= s0 + 0.75 * (s1 - s0))
            selected = d["ball_y"][window][middle] * 1000.0
            values["min_toe_clearance_swing_mm"] = float(np.min(selected)) if selected.size else math.nan
        speed: float | None = None
        steady = True
        if "speed_cmd" in d:
            v0, v1 = float(d["speed_cmd"][a]), float(d["speed_cmd"][b])
            speed = v0
            steady = abs(v1 - v0) < 1e-9
        if "walk" in d:
            steady = steady and bool(np.all(d["walk"][a:b + 1] > 0.5))
        if steady and speed == previous_speed:
            run_length += 1
        elif steady:
            run_length = 1
        else:
            run_length = 0
        previous_speed = speed if steady else None
        out.append(Stride(float(time[a]), float(time[b]), speed, steady and run_length > skip_strides, values))
    return out


def summarize(data: dict[str, np.ndarray], body_mass: float = 75.0, threshold: float = 20.0,
              skip_strides: int = 2) -> dict[str, dict[str, float]]:
    """Mean metrics of the steady strides per intended speed, keyed "1.10"; 'strides' counts them."""
    groups: dict[str, list[Stride]] = {}
    for stride in strides(data, body_mass, threshold, skip_strides):
        if not stride.steady:
            continue
        key = f"{stride.speed_cmd:.2f}" if stride.speed_cmd is not None else "unknown"
        groups.setdefault(key, []).append(stride)
    out: dict[str, dict[str, float]] = {}
    for key, members in sorted(groups.items()):
        entry: dict[str, float] = {"strides": len(members)}
        for name in members[0].values:
            column = np.array([s.values.get(name, math.nan) for s in members], dtype=float)
            finite = column[np.isfinite(column)]
            entry[name] = round(float(np.mean(finite)), 6) if finite.size else None  # type: ignore[assignment]
        out[key] = entry
    return out

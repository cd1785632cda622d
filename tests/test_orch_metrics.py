"""Gait metrics on synthetic signals whose strides, phases and peaks are known by construction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator import metrics

DT = 0.005
MASS = 75.0


def _synthetic(fall_at: float | None = None) -> dict[str, np.ndarray]:
    """Residual stance [0, 0.55 T), intact stance [0.45 T, 1.05 T) of each stride; strides of 1.2 s at 1.1 m/s
    from t = 1 s; the intent steps to 1.4 m/s at t = 10 s and strides of 1.0 s start at 10.6 s."""
    n = 4001
    time = np.arange(n) * DT
    strikes = [200 + 240 * i for i in range(9)]  # samples 200 (1.0 s) ... 2120 (10.6 s)
    strikes += [2120 + 200 * i for i in range(1, 10)]  # ... 3920 (19.6 s)
    periods = {s: (240 if s < 2120 else 200) for s in strikes}
    d = {name: np.zeros(n) for name in ("grf_y", "slip_force_x", "slip_force_y", "hip_x", "hip_y", "knee_angle",
                                         "knee_torque", "ankle_torque", "ball_y", "speed_cmd", "walk", "fallen")}
    d["slip_force_y"][:200] = 700.0  # standing on the intact leg before the first step
    d["hip_y"][:] = 0.85
    d["ball_y"][:] = 0.03
    for i in range(n):
        d["speed_cmd"][i] = 1.1 if time[i] < 10.0 else 1.4
        d["walk"][i] = 1.0 if time[i] >= 1.0 else 0.0
        d["hip_x"][i] = 1.1 * max(0.0, time[i] - 1.0) if i < 2120 else 1.1 * 9.6 + 1.4 * (time[i] - 10.6)
    for s in strikes:
        period = periods[s]
        res_end, int_start = round(0.55 * period), round(0.45 * period)
        for j in range(period if s != strikes[-1] else n - s):
            i = s + j
            if i >= n:
                break
            residual = j < res_end
            intact = j >= int_start or j < round(0.05 * period)
            if residual:
                d["grf_y"][i] = 600.0
                d["knee_torque"][i] = -MASS * 1.0 * math.sin(math.pi * j / res_end)
                d["ankle_torque"][i] = MASS * 1.5 * math.sin(math.pi * j / res_end)
                early = round(0.2 * period)
                if j < early:
                    d["knee_angle"][i] = math.radians(15.0) * math.sin(math.pi * j / early)
            else:
                q = (j - res_end) / (period - res_end)
                d["knee_angle"][i] = math.radians(60.0) * math.sin(math.pi * q)
                d["ball_y"][i] = 0.03 - 0.018 * math.sin(math.pi * q)
            if intact:
                d["slip_force_x"][i] = 100.0
                d["slip_force_y"][i] = 500.0
            if residual and not intact:  # residual single stance [0.05 T, 0.45 T)
                q = (j - round(0.05 * period)) / (int_start - round(0.05 * period))
                d["hip_y"][i] = 0.88 + 0.022 * math.sin(math.pi * q)
            if intact and not residual:  # intact single stance [0.55 T, T)
                q = (j - res_end) / (period - res_end)
                d["hip_y"][i] = 0.88 + 0.020 * math.sin(math.pi * q)
    if fall_at is not None:
        d["fallen"][time >= fall_at] = 1.0
    d["time"] = time
    return d


def test_strides_detected() -> None:
    found = metrics.strides(_synthetic(), MASS)
    assert len(found) == 17
    assert found[0].start == pytest.approx(1.0) and found[-1].end == pytest.approx(19.6)
    assert [s.steady for s in found].count(True) == 5 + 7
    straddling = [s for s in found if s.start < 10.0 < s.end]
    assert len(straddling) == 1 and not straddling[0].steady


def test_summary_per_intended_speed() -> None:
    summary = metrics.summarize(_synthetic(), MASS, skip_strides=2)
    assert set(summary) == {"1.10", "1.40"}
    slow, fast = summary["1.10"], summary["1.40"]
    assert slow["strides"] == 5 and fast["strides"] == 7
    assert slow["mean_speed_mps"] == pytest.approx(1.1, abs=1e-9)
    assert fast["mean_speed_mps"] == pytest.approx(1.4, abs=1e-9)
    for entry in (slow, fast):
        assert entry["stance_fraction_residual"] == pytest.approx(0.55, abs=1e-9)
        assert entry["stance_fraction_intact"] == pytest.approx(0.60, abs=1e-9)
        assert entry["double_support_fraction"] == pytest.approx(0.15, abs=1e-9)
        assert entry["knee_flexion_peak_swing_deg"] == pytest.approx(60.0, abs=0.05)
        assert entry["knee_flexion_peak_stance_deg"] == pytest.approx(15.0, abs=0.05)
        assert entry["knee_torque_peak_Nm_per_kg"] == pytest.approx(1.0, abs=1e-3)
        assert entry["ankle_torque_peak_Nm_per_kg"] == pytest.approx(1.5, abs=1e-3)
        assert entry["hip_height_peak_residual_stance_mm"] == pytest.approx(902.0, abs=0.1)
        assert entry["hip_height_peak_intact_stance_mm"] == pytest.approx(900.0, abs=0.1)
        assert entry["min_toe_clearance_swing_mm"] == pytest.approx(12.0, abs=0.05)
    assert slow["duration_s"] == pytest.approx(1.2) and fast["duration_s"] == pytest.approx(1.0)


def test_skip_strides_setting() -> None:
    summary = metrics.summarize(_synthetic(), MASS, skip_strides=0)
    assert summary["1.10"]["strides"] == 7 and summary["1.40"]["strides"] == 9


def test_fall_time() -> None:
    assert metrics.fall_time(_synthetic()) is None
    assert metrics.fall_time(_synthetic(fall_at=12.345)) == pytest.approx(12.345, abs=DT)


def test_bounces_merged_into_one_heel_strike() -> None:
    time = np.arange(12) * 0.01
    contact = np.array([0, 0, 1, 0, 1, 1, 1, 0, 0, 0, 0, 0], dtype=bool)
    assert metrics.rising_edges(time, contact, min_gap=0.05) == [2]
    contact2 = np.array([0, 1, 1, 0, 0, 0, 0, 0, 0, 1, 1, 0], dtype=bool)
    assert metrics.rising_edges(time, contact2, min_gap=0.05) == [1, 9]


def test_missing_signals_give_no_strides() -> None:
    assert metrics.strides({"time": np.arange(3.0), "grf_y": np.zeros(3)}) == []
    assert metrics.summarize({"time": np.arange(3.0)}) == {}

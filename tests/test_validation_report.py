"""The validation report generator turns given summaries into rows (no simulation)."""

from __future__ import annotations

from pathlib import Path

from validation.analysis import gait_rows, speed_range_row, trial_row
from validation.cases import Case
from validation.report import Row, render_report


def summary(status: str, fall: float | None = None, metrics: dict | None = None) -> dict:
    return {"status": status, "fall_time": fall, "realtime_factor": 10.0, "end_time": 45.0,
            "metrics": metrics or {}}


GOOD = {"strides": 10, "mean_speed_mps": 1.1, "stance_fraction_residual": 0.55,
        "stance_fraction_intact": 0.55, "double_support_fraction": 0.10,
        "knee_flexion_peak_swing_deg": 62.0, "knee_flexion_peak_stance_deg": 16.0,
        "knee_torque_peak_Nm_per_kg": 1.1, "ankle_torque_peak_Nm_per_kg": 1.6,
        "hip_height_peak_residual_stance_mm": 903.0, "hip_height_peak_intact_stance_mm": 899.0}


def test_trial_row_pass_and_miss() -> None:
    case = Case("trial_40s", "scenarios/walk_40s_damping.yaml")
    ok = trial_row(case, Path("results/validation/runs/trial_40s"), summary("completed", metrics={"1.10": GOOD}))
    assert ok.passed is True and "walk_40s_damping.yaml" in ok.commands[0]
    bad = trial_row(case, Path("x"), summary("fell", 12.5))
    assert bad.passed is False and "12.5" in bad.ours and bad.note


def test_gait_rows_judge_bands() -> None:
    case = Case("speed_1.1", "scenarios/validation/steady.yaml")
    rows = gait_rows(case, Path("x"), summary("completed", metrics={"1.10": GOOD}))
    assert rows and all(r.passed is True for r in rows)
    off = dict(GOOD, hip_height_peak_residual_stance_mm=950.0, knee_flexion_peak_stance_deg=25.0)
    rows = gait_rows(case, Path("x"), summary("completed", metrics={"1.10": off}))
    missed = [r for r in rows if r.passed is False]
    assert {r.quantity.split(" ")[0] for r in missed} == {"hip", "knee"}
    assert all(r.note for r in missed)


def test_speed_range_row_needs_every_speed() -> None:
    cases = {v: Case(f"speed_{v:.1f}", "s.yaml") for v in (0.8, 1.4)}
    sums = {0.8: summary("completed", metrics={"0.80": dict(GOOD, mean_speed_mps=0.8)}),
            1.4: summary("fell", 7.0)}
    row = speed_range_row(cases, {v: Path("x") for v in cases}, sums)
    assert row.passed is False and "1.4" in row.ours


def test_render_has_every_row_and_its_command() -> None:
    rows = [Row("a quantity", "1", "2", "1..3", True, ["python -m orchestrator run a.yaml"], ["a.yaml"]),
            Row("other", "x", "y", "z", False, ["python -m orchestrator run b.yaml"], ["b.yaml"], note="defect")]
    text = render_report(rows, ["## extra\n"])
    assert "| 1 | a quantity | 1 | 2 | 1..3 | pass |" in text
    assert "| 2 | other | x | y | z | **miss** |" in text
    assert "python -m orchestrator run b.yaml" in text and "Why it misses: defect" in text
    assert "1 pass, 1 miss" in text


def test_cells_escape_pipes_and_keep_hyphens() -> None:
    from validation.report import cell
    assert cell("|I| -12.6 (+8.3/-8.7) c_end=0 x-1") == "\\|I\\| −12.6 (+8.3/−8.7) c_end=0 x-1"

"""bench/compare.py: the per-pair ratios it reports (the runs themselves are a benchmark, not a test)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.compare import paired_ratios  # noqa: E402


def test_ratios_are_taken_per_pair_not_of_the_medians() -> None:
    # before 1, 2, 4, 8 and after 2 each: ratios 2, 1, 0.5, 0.25 (the medians' ratio would be 2 / 3)
    ratio = paired_ratios([1.0, 2.0, 4.0, 8.0], [2.0, 2.0, 2.0, 2.0])
    assert ratio["median"] == pytest.approx(0.75)
    assert ratio["q1"] == pytest.approx(0.3125)  # exclusive quartiles of 0.25, 0.5, 1, 2
    assert ratio["q3"] == pytest.approx(1.75)


def test_unpaired_runs_are_refused() -> None:
    with pytest.raises(ValueError, match="pairs"):
        paired_ratios([1.0, 2.0], [1.0])

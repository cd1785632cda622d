"""Every run of the validation report is a valid scenario with valid overrides (orchestrator validate)."""

from __future__ import annotations

import os

import pytest

from conftest import ROOT, product_fmu
from orchestrator.cli import main as cli
from validation.cases import all_cases


def test_case_ids_are_unique() -> None:
    ids = [c.id for c in all_cases()]
    assert len(ids) == len(set(ids)) and len(ids) >= 20


def one_per_kind() -> list:
    """One case per scenario and set of overridden keys (the values differ only within a family)."""
    seen: dict[tuple, object] = {}
    for c in all_cases():
        seen.setdefault((c.scenario, tuple(s.split("=")[0] for s in c.sets), c.controllers), c)
    return list(seen.values())


@pytest.fixture(scope="module")
def fmus() -> None:
    product_fmu("plant"), product_fmu("damping_knee"), product_fmu("powered_knee")


@pytest.mark.parametrize("case", one_per_kind(), ids=lambda c: c.id)
def test_case_validates(case, fmus: None, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    args = ["validate", case.scenario]
    for item in case.controllers:
        args += ["--controller", item]
    for item in case.sets:
        args += ["--set", item]
    assert cli(args) == 0, case.command(ROOT / "results" / "validation" / "runs" / case.id)
    assert os.path.exists(ROOT / case.scenario)

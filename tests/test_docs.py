"""The FMU port and parameter tables in docs/fmus/ are generated from the variable tables: never stale."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "fmu_common"))

from generate import markdown_table  # noqa: E402
from model_table import load_table  # noqa: E402

FOLDERS = sorted(p.parent for p in [*ROOT.glob("controller_src/*/model.yaml"), *ROOT.glob("plant_src/model.yaml")])


@pytest.mark.parametrize("folder", FOLDERS, ids=[f.name for f in FOLDERS])
def test_committed_fmu_docs_match_the_variable_table(folder: Path) -> None:
    table = load_table(folder)
    committed = ROOT / "docs" / "fmus" / f"{table.identifier}.md"
    assert committed.exists(), f"{committed} is missing: run `make docs`"
    assert committed.read_text() == markdown_table(table), f"{committed} is stale: run `make docs`"

"""The cause-isolation experiment of validation/causes.py is one change at a time, and its table covers every
(candidate, row) pair (no simulation; the judges are stubbed)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from conftest import ROOT, product_fmu
from orchestrator.cli import main as cli
from validation import causes as C
from validation.cases import Outcome, all_cases


def value(item: str) -> str:
    return item.split("=", 1)[1]


def scenario_keys(path: Path) -> set[str]:
    """The parameters a scenario file sets itself, as --set keys."""
    doc = yaml.safe_load(path.read_text())
    keys = {f"plant.parameters.{k}" for k in (doc.get("plant") or {}).get("parameters") or {}}
    for name, ctl in (doc.get("controllers") or {}).items():
        keys |= {f"controllers.{name}.parameters.{k}" for k in (ctl or {}).get("parameters") or {}}
    return keys


def test_ids_unique_and_rows_known() -> None:
    ids = [c.id for c in C.CANDIDATES] + [c.id for c in C.CODE_CANDIDATES]
    assert len(ids) == len(set(ids))
    known = {c.id for c in all_cases()}
    for t in C.TARGETS.values():
        assert t.bases and set(t.bases) <= known, t.id
    for c in C.CANDIDATES:
        assert c.rows and len(c.rows) == len(set(c.rows)) and set(c.rows) <= set(C.TARGETS), c.id
    variants = [v.id for v in C.cases()]
    assert len(variants) == len(set(variants)) and not set(variants) & known


@pytest.mark.parametrize("cand", C.CANDIDATES, ids=lambda c: c.id)
def test_candidate_sets_exactly_one_thing(cand: C.Candidate) -> None:
    keys = [C.key(s) for s in cand.sets]
    assert keys and len(keys) == len(set(keys)) and all("=" in s for s in cand.sets)
    # several keys only for one parameter kept in several places: one value, names differing in one part
    assert len({value(s) for s in cand.sets}) == 1
    if len(keys) > 1:
        parts = [k.split(".") for k in keys]
        assert len({len(p) for p in parts}) == 1
        assert sum(len({p[i] for p in parts}) > 1 for i in range(len(parts[0]))) == 1


@pytest.mark.parametrize("cand", C.CANDIDATES, ids=lambda c: c.id)
def test_candidate_changes_only_itself(cand: C.Candidate) -> None:
    """Each variant is its row's case plus the candidate's overrides, none of which the case or its scenario
    file already sets (else it would redefine the row, not set a default back)."""
    for t in cand.rows:
        for b in C.TARGETS[t].bases:
            base, v = C.BASES[b], C.variant(cand, b)
            assert v.scenario == base.scenario and v.controllers == base.controllers
            assert v.sets == base.sets + cand.sets
            own = {C.key(s) for s in base.sets} | scenario_keys(ROOT / base.scenario)
            assert not {C.key(s) for s in cand.sets} & own, (cand.id, b)


def test_code_candidates_say_where() -> None:
    for cc in C.CODE_CANDIDATES:
        assert (ROOT / cc.where.split(",")[0]).exists() and 1 <= cc.residual_state <= 3


def fake(case) -> Outcome:
    return Outcome(case, Path("runs") / case.id, f"python -m orchestrator run {case.scenario}", 0.0, 0,
                   {"status": "completed"})


def test_table_has_a_row_per_candidate_and_row(monkeypatch: pytest.MonkeyPatch) -> None:
    judges = {t: (lambda r, t=t: ("|".join(sorted(o.case.id for o in r.values())), False)) for t in C.TARGETS}
    monkeypatch.setattr(C, "JUDGES", judges)
    monkeypatch.setattr(C, "_code_outcome", lambda cc, t, today: "by construction")
    res = {c.id: fake(c) for c in C.today_cases() + C.cases()}
    body = C.table_rows(res, res)
    pairs = [(c.label, t) for c in C.CANDIDATES for t in c.rows]
    pairs += [(cc.label, t) for cc in C.CODE_CANDIDATES for t in C.TARGETS]
    assert len(body) == len(pairs)
    for label, t in pairs:
        hits = [r for r in body if r[0].startswith(label) and r[1] == C.TARGETS[t].label]
        assert len(hits) == 1, (label, t)
    for row in body[:len(body) - len(C.CODE_CANDIDATES) * len(C.TARGETS)]:
        assert "cause_" in row[2] and "today" in row[2]  # the candidate's runs, against today's
    text = "\n".join(C.section(res))
    assert text.count("\n| ") == len(pairs) + 1  # the header and one line per pair


@pytest.fixture(scope="module")
def fmus() -> None:
    product_fmu("plant"), product_fmu("damping_knee"), product_fmu("powered_knee")


@pytest.mark.parametrize("cand", C.CANDIDATES, ids=lambda c: c.id)
def test_variant_validates(cand: C.Candidate, fmus: None, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    v = C.variant(cand, C.TARGETS[cand.rows[0]].bases[0])
    args = ["validate", v.scenario]
    for item in v.controllers:
        args += ["--controller", item]
    for item in v.sets:
        args += ["--set", item]
    assert cli(args) == 0, v.command(ROOT / "results" / "validation" / "runs" / v.id)

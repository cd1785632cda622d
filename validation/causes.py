"""Issue 22, isolating the causes of the reduced-order model's misses: each candidate is one parameter or
behaviour set back to the paper's text (or, for the rotor power, one part of the drive train changed) while
everything else stays at today's defaults, and the rows of interest are run again with it.

python -m validation.causes --out DIR [--workers 1] [--reuse]   (make validate writes the same table)
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from validation import analysis as A  # noqa: E402
from validation.cases import Case, Outcome, all_cases, speed_set  # noqa: E402
from validation.report import render_table  # noqa: E402

PLANT, KNEE = "plant.parameters.", "controllers.knee.parameters."


@dataclass(frozen=True)
class Target:
    """A row of the validation report, judged from validation/analysis.py on the runs of the cases ``bases``."""

    id: str
    label: str
    bases: tuple[str, ...]  # ids of validation.cases.all_cases(); run again with each candidate


@dataclass(frozen=True)
class Candidate:
    """One parameter or behaviour set back alone: ``sets`` are its --set overrides (one key, or one parameter
    that the model keeps in several places, all given the same value)."""

    id: str
    label: str
    sets: tuple[str, ...]
    rows: tuple[str, ...]  # Target ids it applies to


@dataclass(frozen=True)
class CodeCandidate:
    """A behaviour without a parameter: it acts only in one residual-leg state (the tens digit of human_state), so
    a run that never enters that state is unchanged by it."""

    id: str
    label: str
    where: str
    residual_state: int


TARGETS: dict[str, Target] = {t.id: t for t in (
    Target("trial", "40 s trial (passes today)", ("trial_40s",)),
    Target("socket", "socket variant; half stiffness", ("socket", "socket_half_stiffness")),
    Target("tuning_step2", "tuning step 2", ("tuning_step2",)),
    Target("no_thrust", "no forward thrust", ("no_thrust",)),
    Target("stance", "stance fraction at 1.1 m/s, residual / intact", ("speed_1.1",)),
    Target("rotor", "powered knee rotor net power", ("powered",)),
)}

DAMPER = ("trial", "socket", "tuning_step2", "no_thrust", "stance")
HUMAN = DAMPER + ("rotor",)
# tuning step 2 is defined by zero controller output: its scenario sets the stance damping to 0
NOT_STEP2 = tuple(t for t in DAMPER if t != "tuning_step2")
ROTOR = ("rotor",)

CANDIDATES: tuple[Candidate, ...] = (
    Candidate("slip_contact", "SLIP contact time 1/2 of t̃ (text), not 1/4",
              (PLANT + "human.slip.contact_fraction=0.5",), HUMAN),
    Candidate("knee_spring", "damper knee spring k_k 1 N·m/rad (text), not 2", (PLANT + "knee.spring_stiffness=1",),
              DAMPER),
    Candidate("stance_damping", "stance damping 10 (text), not 20, in states 1 and 2",
              (KNEE + "damping_early_stance=10", KNEE + "damping_mid_stance=10"), NOT_STEP2),
    Candidate("filter_delay", "filter delay t_d = 0.1·t̃ (paper), not shortened below t̃ = 1.15 s",
              (PLANT + "human.reference.delay_cycle_ref=0",), HUMAN),
    Candidate("stride_estimate", "stride estimate = the last stride (paper), not 0.3 of the way",
              (PLANT + "human.stride_adaptation=1",), HUMAN),
    Candidate("start_rule", "start at the intended speed (paper), not 3 strides at 0.9 m/s below 0.9",
              (PLANT + "human.start.min_speed=0",), HUMAN),
    Candidate("stop_rule", "stop step at once (paper), not slowing down first above 1.1 m/s",
              (PLANT + "human.stop.max_speed=0",), HUMAN),
    # further deviations of docs/deviations.md that act in these rows (not named by the issue)
    Candidate("accelerate_once", "eq. 2 against the new target while it rises (paper), not the stride's own",
              (PLANT + "human.thrust.accelerate_once=false",), HUMAN),
    Candidate("heel_strike_rule", "residual heel strike at F_n > 0 (paper), not 0.05 body weights after 1 cm "
              "clearance", (PLANT + "human.strike_force=0", PLANT + "human.foot_clearance=0"), HUMAN),
    Candidate("no_flexed_stance_damping", "no extra damping of a far-flexed stance knee (Fig. 6 has none)",
              (KNEE + "stance_flexion_gain=0",), DAMPER),
    Candidate("no_stance_exit", "no T14/T24 stance-to-swing recovery (Fig. 6 has none)",
              (KNEE + "stance_exit_duration=0",), DAMPER),
    # the rotor power: one part of the drive train, or of what drives it, changed at a time
    Candidate("gear_no_load_loss", "friction law: no load-dependent gear loss (η = 1 both ways)",
              (PLANT + "gear.forward.efficiency=1", PLANT + "gear.backward.efficiency=1"), ROTOR),
    Candidate("gear_backward_loss", "friction law: back-driven load loss equal to the forward-driven (η_b 0.75)",
              (PLANT + "gear.backward.efficiency=0.75",), ROTOR),
    Candidate("gear_no_viscous", "friction law: running torque flat at the 500 rpm point (no viscous term)",
              (PLANT + "gear.forward.viscous=0", PLANT + "gear.backward.viscous=0"), ROTOR),
    Candidate("gear_sharp_sign", "friction law: sign smoothed over 0.1 rad/s, not 1",
              (PLANT + "gear.smoothing_velocity=0.1",), ROTOR),
    Candidate("supply_unlimited", "current path: no supply-voltage limit (an ideal current source)",
              (PLANT + "motor.voltage_max=1000",), ROTOR),
    Candidate("t51_paper", "current controller: T51 at −0.05 N·m/kg (the paper's list), not −0.1",
              (KNEE + "t51_moment=-0.05",), ROTOR),
    Candidate("walk_1.0", "knee trajectory: walk at 1.0 m/s", (speed_set(1.0),), ROTOR),
    Candidate("walk_1.2", "knee trajectory: walk at 1.2 m/s", (speed_set(1.2),), ROTOR),
)

CODE_CANDIDATES: tuple[CodeCandidate, ...] = (
    CodeCandidate("stop_template", "stop-step swing hip template back to 0° at 0.75·t̃ ([S]), not held to 0.8·t̃",
                  "plant_src/human_walk.c, TEMPLATES", 3),
)

BASES: dict[str, Case] = {c.id: c for c in all_cases()}


def key(item: str) -> str:
    return item.split("=", 1)[0]


def variant(cand: Candidate, base_id: str) -> Case:
    base = BASES[base_id]
    return Case(f"cause_{cand.id}_{base_id}", base.scenario, base.sets + cand.sets, base.controllers)


def today_cases() -> list[Case]:
    """The runs of today's defaults the table compares with (all among validation.cases.all_cases())."""
    return [BASES[b] for b in dict.fromkeys(b for t in TARGETS.values() for b in t.bases)]


def cases() -> list[Case]:
    """Every variant run: each candidate on the cases of each row it applies to."""
    return [variant(c, b) for c in CANDIDATES for t in c.rows for b in TARGETS[t].bases]


# Each judge: (the row's value, whether it meets the paper) from the row's runs, keyed by base case id.
Judge = Callable[[dict[str, Outcome]], tuple[str, bool]]


def _trial(r: dict[str, Outcome]) -> tuple[str, bool]:
    o = r["trial_40s"]
    row = A.trial_row(o.case, o.out, o.summary)
    return row.ours, bool(row.passed)


def _socket(r: dict[str, Outcome]) -> tuple[str, bool]:
    full, half = r["socket"].summary, r["socket_half_stiffness"].summary
    # the verdict of analysis.socket_row: the full variant completes, the half-stiffness one falls at 8-14 s
    ok = full.get("status") == "completed" and 8.0 <= (half.get("fall_time") or 0.0) <= 14.0
    return f"{A.outcome_text(full)}; half {A.outcome_text(half)}", ok


def _step2(r: dict[str, Outcome]) -> tuple[str, bool]:
    o = r["tuning_step2"]
    row = A.tuning_rows({i: o.case for i in (1, 2, 3)}, {i: o.out for i in (1, 2, 3)},
                        {i: o.summary for i in (1, 2, 3)})[1]
    return row.ours, bool(row.passed)


def _no_thrust(r: dict[str, Outcome]) -> tuple[str, bool]:
    o = r["no_thrust"]
    row = A.no_thrust_row(o.case, o.out, o.summary, {})
    return row.ours, bool(row.passed)


STANCE_PAPER, STANCE_BAND = (53.0, 57.0), 2.0  # the tightened band, which implies the paper's sign


def _stance(r: dict[str, Outcome]) -> tuple[str, bool]:
    s = r["speed_1.1"].summary
    m = A.speed_metrics(s, 1.1)
    if m is None:
        return A.outcome_text(s) + ", no steady strides", False
    res, intact = 100 * m["stance_fraction_residual"], 100 * m["stance_fraction_intact"]
    ok = abs(res - STANCE_PAPER[0]) <= STANCE_BAND and abs(intact - STANCE_PAPER[1]) <= STANCE_BAND
    return f"{res:.1f} / {intact:.1f} %", ok


def _rotor(r: dict[str, Outcome]) -> tuple[str, bool]:
    o = r["powered"]
    if o.summary.get("status") != "completed":  # the energy window's mean powers mean nothing then
        return A.outcome_text(o.summary), False
    rows, e = A.powered_rows(o.case, o.out, o.summary, o.case, o.out, o.summary, o.case, o.out, o.summary)
    # rotor work = drive-train losses (gear friction, series damper) + work into the knee (+ stored change)
    text = (f"net {e['rotor_net']:+.1f} W (+{e['rotor_pos']:.1f}/{e['rotor_neg']:.1f}); ∫q̇T_A {e['actuator']:.1f}, "
            f"losses {e['rotor_net'] - e['actuator']:.1f}")
    return text, bool(rows[2].passed)


JUDGES: dict[str, Judge] = {"trial": _trial, "socket": _socket, "tuning_step2": _step2, "no_thrust": _no_thrust,
                            "stance": _stance, "rotor": _rotor}


def _verdict(ok: bool) -> str:
    return "meets the paper" if ok else "misses the paper"


def _code_outcome(cc: CodeCandidate, target: Target, today: dict[str, Outcome]) -> str:
    entered = []
    for b in target.bases:
        d = A.load(today[b].out)
        at = d["time"][(d["human_state"] // 10) % 10 == cc.residual_state]
        if len(at):
            entered.append(f"{b} from {at[0]:.1f} s")
    if not entered:
        return "the runs never enter the state it acts in: unchanged by construction"
    return f"acts in {', '.join(entered)}: not measured here (no parameter)"


def table_rows(today: dict[str, Outcome], runs: dict[str, Outcome]) -> list[list[str]]:
    """candidate | row | outcome, for every (candidate, row) pair; ``runs`` holds the variant cases by id."""
    now = {t: JUDGES[t]({b: today[b] for b in TARGETS[t].bases}) for t in TARGETS}
    body = []
    for c in CANDIDATES:
        what = f"{c.label} (`{'`, `'.join(s.removeprefix(PLANT).removeprefix(KNEE) for s in c.sets)}`)"
        for t in c.rows:
            value, ok = JUDGES[t]({b: runs[variant(c, b).id] for b in TARGETS[t].bases})
            base = "unchanged" if value == now[t][0] else f"today {now[t][0]}"
            body.append([what, TARGETS[t].label, f"{value} ({base}); {_verdict(ok)}"])
    for cc in CODE_CANDIDATES:
        for t in TARGETS.values():
            body.append([f"{cc.label} ({cc.where})", t.label,
                         f"{_code_outcome(cc, t, today)}; today {_verdict(now[t.id][1])}"])
    return body


def section(res: dict[str, Outcome]) -> list[str]:
    """The report section; ``res`` holds today's cases and the variants by case id."""
    rows = table_rows(res, res)
    commands = [res[variant(c, TARGETS[c.rows[0]].bases[0]).id].command for c in CANDIDATES]
    return ["## Isolating the causes (issue 22): one deviation set back at a time\n",
            "Each candidate is one parameter or behaviour of docs/deviations.md set back to the paper's text (for "
            "the rotor power: one part of the drive train, the current path or the knee trajectory changed), every "
            "other value at today's default. Each row is judged as the report's row is (validation/analysis.py), "
            f"except the stance row, which asks for the issue's band: each leg within ±{STANCE_BAND:g} points of "
            "the paper's 53 / 57 % (intact longer). Outcome: the row's value with the candidate, today's value (or "
            "unchanged), and the verdict. Rotor: the net rotor power is the work into the knee ∫q̇T_A plus the drive "
            "train's losses (gear friction, series damper; the difference).\n",
            render_table(["candidate", "row", "outcome"], rows) + "\n",
            "Each run is its row's command with the candidate's `--set` added; one per candidate:\n",
            "```sh\n" + "\n".join(commands) + "\n```\n"]


def main(argv: list[str] | None = None) -> int:
    from validation.run import reuse_or_run_cases  # the validation's own runner, reuse included

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--reuse", action="store_true", help="reuse runs already in OUT/runs")
    args = ap.parse_args(argv)
    out = args.out.resolve()
    res = reuse_or_run_cases(today_cases() + cases(), out / "runs", args.workers, args.reuse)
    broken = [k for k, o in res.items() if not o.summary]
    for k in broken:
        print(f"{k}: no summary.json: {res[k].stderr}", file=sys.stderr)
    if broken:
        return 1
    (out / "causes.md").write_text("\n".join(section(res)) + "\n")
    print(f"wrote {out / 'causes.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The second paper's section of the validation report: the biped of Sinnet, Zhao & Ames (2011).

Eight runs, the scenarios ``scenarios/biped/{healthy,prosthesis}_s{1..4}.yaml`` as they are (Model Exchange, 40 s):
status, steps walked, the mean hip speed over the last 20 steps (summary.json ``metrics.all``) against the
subject's vbar (``human.p_hip.a6``, Table I). Pass: at least ``MIN_STEPS`` steps, no fall, the mean hip speed
within ``SPEED_BAND`` of vbar. Reported without a band: the HU / PR means with the prosthesis and the lowest
swing-foot height over the last 20 steps (from result.csv; below ``PENETRATION_MM`` the swing foot passes through
the ground, h(q) < 0, which the paper's gait does not do in swing).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from validation.cases import ROOT, Case
from validation.report import Row, render_details, render_table

from orchestrator.biped_metrics import WINDOW, impacts
from orchestrator.recorder import read_csv

SUBJECTS = (1, 2, 3, 4)
KINDS = ("healthy", "prosthesis")
VBAR_TABLE_I = {1: 1.177, 2: 1.192, 3: 1.532, 4: 0.946}  # m/s, the paper's Table I (p_hip a6)
MIN_STEPS = 50
SPEED_BAND = 0.10
PENETRATION_MM = -10.0
HEADER = ["#", "scenario", "status", "steps", f"mean hip speed, last {WINDOW} steps", "vbar (Table I)", "ratio",
          "HU / PR mean speed", "lowest swing foot", "result"]


def case_id(kind: str, subject: int) -> str:
    return f"biped_{kind}_s{subject}"


def biped_cases() -> list[Case]:
    return [Case(case_id(k, n), f"scenarios/biped/{k}_s{n}.yaml") for k in KINDS for n in SUBJECTS]


PAPER_STATES = ("q0", "q_stk", "q_hip", "q_swk", "qd0", "qd_stk", "qd_hip", "qd_swk")  # Fig. 5(a)'s rows
POSITION_BAND = 0.05  # rad: the orbit issue's goal for every position component
CONTINUOUS = "plant.parameters.prosthesis.control=2"


def _scenario_data(kind: str, subject: int) -> dict:
    import yaml

    return yaml.safe_load((ROOT / f"scenarios/biped/{kind}_s{subject}.yaml").read_text())


def paper_point(kind: str, subject: int) -> dict[str, float]:
    """Fig. 5(a)'s fixed point (H or P), as the scenario's initial state gives it (the one place it is typed)."""
    parameters = _scenario_data(kind, subject)["plant"]["parameters"]
    return {name: float(parameters[name]) for name in PAPER_STATES}


def continuous_sets(subject: int) -> tuple[str, ...]:
    """The plant's internal continuous PD with pd_knee's gains of the scenario: the paper's idealization of the
    same law."""
    gains = _scenario_data("prosthesis", subject)["controllers"]["knee"]["parameters"]
    return (CONTINUOUS, *(f"plant.parameters.pd.{g}={gains[g]}" for g in ("kp_hu", "kd_hu", "kp_pr", "kd_pr")))


def orbit_id(kind: str, subject: int, continuous: bool = False) -> str:
    return f"orbit_{kind}_s{subject}" + ("_continuous" if continuous else "")


def orbit_cases() -> list[Case]:
    cases = [Case(orbit_id(k, n), f"scenarios/biped/{k}_s{n}.yaml", verb="orbit") for k in KINDS for n in SUBJECTS]
    cases += [Case(orbit_id("prosthesis", n, True), f"scenarios/biped/prosthesis_s{n}.yaml", continuous_sets(n),
                   verb="orbit") for n in SUBJECTS]
    return cases


def _radius(s: dict) -> str:
    radius = s.get("spectral_radius")
    return "–" if radius is None else f"{radius:.3f}"


def _verdict(s: dict) -> str:
    verdict = s.get("verdict", "not run")
    if s.get("approximate"):
        verdict += " (approximate)"
    return verdict


def multiplier_difference(a: list[list[float]], b: list[list[float]]) -> float:
    """The largest distance between paired multipliers ([re, im] lists), paired so that the sum of the distances
    is least (the two sets need not be in the same order)."""
    from scipy.optimize import linear_sum_assignment

    za, zb = np.array([complex(*v) for v in a]), np.array([complex(*v) for v in b])
    cost = np.abs(za[:, None] - zb[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


def orbit_section(cases: dict[str, Case], outs: dict[str, Path], sums: dict[str, dict]) -> list[str]:
    """The fixed points and multipliers (python -m orchestrator orbit) against Fig. 5."""
    header = ["model", "verdict", "spectral radius", "residual", *PAPER_STATES, "positions within 0.05 rad"]
    body, notes, within = [], [], 0
    for kind in KINDS:
        for subject in SUBJECTS:
            key = orbit_id(kind, subject)
            s = sums.get(key, {})
            paper = paper_point(kind, subject)
            ours = s.get("fixed_point") or {}
            label = f"{'H' if kind == 'healthy' else 'P'}{subject}"
            cells = []
            for name in PAPER_STATES:
                if name in ours:
                    cells.append(f"{ours[name]:.3f} / {paper[name]:.3f}")
                else:
                    cells.append(f"– / {paper[name]:.3f}")
            positions = [abs(ours[n] - paper[n]) for n in PAPER_STATES[:4] if n in ours]
            ok = len(positions) == 4 and max(positions) <= POSITION_BAND
            within += ok
            body.append([label, _verdict(s), _radius(s), "–" if s.get("residual") is None else f"{s['residual']:.1e}",
                         *cells, ("yes" if ok else f"no (largest {max(positions):.3f} rad)") if positions else "–"])
            if s.get("why"):
                notes.append(f"- {label}: {s['why']}.")
    compare_header = ["subject", "pd_knee.fmu at 200 Hz", "spectral radius", "internal continuous PD",
                      "spectral radius", "largest multiplier difference (paired)"]
    compare = []
    for subject in SUBJECTS:
        sampled, continuous = sums.get(orbit_id("prosthesis", subject), {}), \
            sums.get(orbit_id("prosthesis", subject, True), {})
        difference = "–"
        a, b = sampled.get("eigenvalues") or [], continuous.get("eigenvalues") or []
        if a and b:
            difference = f"{multiplier_difference(a, b):.3f}"
        compare.append([f"S{subject}", _verdict(sampled), _radius(sampled), _verdict(continuous), _radius(continuous),
                        difference])
        if continuous.get("why") and continuous.get("verdict") == "no fixed point found":
            notes.append(f"- P{subject}, continuous PD: {continuous['why']}.")
    commands = [cases[k].command(outs[k]) for k in [orbit_id(k, n) for k in KINDS for n in SUBJECTS]
                + [orbit_id("prosthesis", n, True) for n in SUBJECTS] if k in cases]
    return [
        "### Fixed points and eigenvalues of the Poincaré map (Fig. 5)\n",
        f"{within} of 8 fixed points have every position within {POSITION_BAND} rad of Fig. 5(a). Each is "
        "`python -m orchestrator orbit` on the scenario (its `orbit:` block: the section just after an impact, "
        "nine states with `phase_origin`, two constraints; one step per period healthy, two with the prosthesis; "
        "docs/orbit.md). Cells: ours / the paper's. The paper's eigenvalues (Fig. 5b) are a plot whose numbers "
        "are not printed; it says every one is below 1 in modulus.\n",
        render_table(header, body) + "\n",
        *(["\n".join(notes) + "\n"] if notes else []),
        "Where a point differs, the orbit the model walks is another one than the paper's: subjects 1 and 3 "
        "settle on short steps (see the runs above), and with the prosthesis the 200 Hz controller's gains are "
        "ours (the paper gives none). Newton started one step after the paper's point (`--set orbit.settle=1`) "
        "finds the same orbits: the model has no other periodic orbit near the paper's points. The sampled controller leaves a residual floor: the impact falls elsewhere "
        "between its samples each step, so Newton stalls above the integration's floor (`approximate`).\n",
        "#### The 200 Hz controller against the plant's internal continuous PD (the same gains)\n",
        render_table(compare_header, compare) + "\n",
        "Commands:\n", "```sh\n" + "\n".join(commands) + "\n```\n",
    ]


def _fmt(value: float | None, spec: str, unit: str = "") -> str:
    return "–" if value is None else f"{value:{spec}}{unit}"


def lowest_swing_foot_mm(d: dict[str, np.ndarray]) -> float | None:
    """The lowest swing_foot_y (mm) over the last WINDOW complete steps (None with fewer)."""
    if "swing_foot_y" not in d:
        return None
    hits = impacts(d)
    if hits.size < WINDOW:
        return None
    first = int(hits[-WINDOW - 1]) if hits.size > WINDOW else 0
    return float(np.min(d["swing_foot_y"][first:int(hits[-1])])) * 1000.0


def outcome(s: dict, d: dict[str, np.ndarray] | None) -> str:
    status = s.get("status", "missing")
    if status == "completed":
        return f"completes {s.get('end_time', 0):.0f} s"
    if status == "fell":
        text = f"falls at {s.get('fall_time') or 0:.2f} s"
        reason = s.get("reason", "")
        if ", " in reason:
            text += f" ({reason.split(', ', 1)[1].split(' (')[0]})"
        if d is not None and "domain" in d and d["domain"].size:
            steps = int((s.get("metrics") or {}).get("all", {}).get("steps", 0))
            where = {1: "HU, on the human leg", 2: "PR, on the prosthesis"}.get(int(d["domain"][-1]), "?")
            text += f" in step {steps + 1} ({where})"
        return text
    return f"run {status}: {s.get('reason', '')[:80]}"


def row(case: Case, out: Path, s: dict, kind: str, subject: int) -> tuple[list[str], Row]:
    """The table row and its Row (verdict, command, note) for one run."""
    d = read_csv(out / "result.csv") if (out / "result.csv").exists() else None
    m = (s.get("metrics") or {}).get("all", {})
    steps = int(m.get("steps", 0))
    mean, vbar, ratio = m.get("mean_hip_speed_last_20_steps_mps"), m.get("vbar_mps"), m.get("speed_ratio")
    paper_vbar = VBAR_TABLE_I[subject]
    completed = s.get("status") == "completed"
    speed_ok = ratio is not None and abs(ratio - 1.0) <= SPEED_BAND
    passed = completed and steps >= MIN_STEPS and speed_ok
    domains = "–"
    if "HU" in (s.get("metrics") or {}) and mean is not None:
        hu, pr = s["metrics"]["HU"], s["metrics"].get("PR", {})
        domains = (f"{_fmt(hu.get('mean_hip_speed_last_20_steps_mps'), '.3f')} / "
                   f"{_fmt(pr.get('mean_hip_speed_last_20_steps_mps'), '.3f')} m/s")
    foot = lowest_swing_foot_mm(d) if d is not None else None
    text = outcome(s, d)
    cells = [f"{kind}, subject {subject}", text, str(steps), _fmt(mean, ".3f", " m/s"),
             f"{paper_vbar:.3f} m/s" + ("" if vbar is None or abs(vbar - paper_vbar) < 1e-9
                                         else f" (plant: {vbar:.3f})"),
             _fmt(None if ratio is None else 100 * (ratio - 1), "+.1f", " %"), domains,
             _fmt(None if foot is None else round(foot), "d", " mm")]
    notes = []
    if not completed:
        notes.append(f"the run {text}" + ("" if s.get("status") == "fell" else f": {s.get('reason', '')}"))
    elif steps < MIN_STEPS:
        notes.append(f"only {steps} steps in {s.get('end_time', 0):.0f} s (at least {MIN_STEPS} asked)")
    elif not speed_ok:
        notes.append(f"the mean hip speed is {100 * (ratio - 1):+.1f} % off vbar" if ratio is not None
                     else "no mean hip speed (fewer than 20 steps)")
    if foot is not None and foot < PENETRATION_MM:
        notes.append(f"over the last {WINDOW} steps the swing foot goes {-foot:.0f} mm below the ground (h(q) < 0 "
                     "in swing; the paper's gait keeps it above)")
    if domains != "–":
        notes.append(f"HU / PR: the means over the HU and the PR steps among the last {WINDOW}")
    band = f"≥ {MIN_STEPS} steps, no fall, mean hip speed within {100 * SPEED_BAND:.0f} % of vbar"
    return cells, Row(f"{kind}, subject {subject}: walks 40 s at vbar", f"vbar {paper_vbar:.3f} m/s (Table I)",
                      f"{text}, {steps} step{'' if steps == 1 else 's'}"
                      + ("" if mean is None else f", {mean:.3f} m/s over the last {WINDOW}"), band, passed,
                      [case.command(out)],
                      [case.scenario], "; ".join(notes))


def section(cases: dict[str, Case], outs: dict[str, Path], sums: dict[str, dict]) -> list[str]:
    """The Markdown of the biped section (its own table, then how each row was obtained)."""
    body, rows = [], []
    for kind in KINDS:
        for subject in SUBJECTS:
            key = case_id(kind, subject)
            cells, r = row(cases[key], outs[key], sums[key], kind, subject)
            body.append([str(len(body) + 1), *cells, r.verdict])
            rows.append(r)
    passed = sum(r.passed is True for r in rows)
    return [
        "## Second paper: Sinnet, Zhao & Ames (2011), the biped with and without a transfemoral prosthesis\n",
        f"{passed} pass, {len(rows) - passed} miss. Each run is the scenario as it is (Model Exchange, CVODE, "
        "40 s, from the paper's fixed point of Fig. 5(a)); healthy: `biped.fmu` alone, prosthesis: the knee "
        "driven by `pd_knee.fmu` at 200 Hz. Pass: at least 50 steps, no fall, and the mean hip speed (step "
        "length / step time summed over the last 20 steps, summary.json `metrics.all`) within 10 % of the "
        "subject's vbar (Table I, `human.p_hip.a6`, as the plant reports it after initialization). Without a "
        "band: the HU / PR means and the lowest swing-foot height over the last 20 steps (result.csv): a "
        f"row may pass on speed while its swing foot goes through the ground (more than {-PENETRATION_MM:.0f} mm: "
        "said under the row).\n",
        render_table(HEADER, body) + "\n",
        "The runs start from the paper's fixed points; the rows show whether the gait that follows keeps walking "
        "at the subject's speed. The fixed points and eigenvalues follow the table of rows.\n",
        *orbit_section(cases, outs, sums),
        "### Biped rows: how each was obtained\n",
        render_details(rows).replace("### ", "#### B"),
    ]

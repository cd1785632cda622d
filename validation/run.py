"""make validate: run the case studies of both papers (the reduced-order model; the biped of Sinnet, Zhao & Ames 2011)

python validation/run.py --out results/validation [--workers 2] [--reuse]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from validation import analysis as A  # noqa: E402
from validation import biped as B  # noqa: E402
from validation import causes as CZ  # noqa: E402
from validation import stride_orbit as SO  # noqa: E402
from validation.cases import (DELAYS, ENCODER_BITS, NOISE_LEVELS, ROOT, SPEEDS, Outcome,  # noqa: E402
                              all_cases, run_all, timing_pair)
from validation.report import render_report, render_table  # noqa: E402


def speed_plot(path: Path, sums: dict[float, dict]) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    vs = [v for v in SPEEDS if A.speed_metrics(sums[v], v)]
    ms = [A.speed_metrics(sums[v], v) for v in vs]
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    ax[0].plot(vs, [100 * m["stance_fraction_residual"] for m in ms], "o-", label="residual")
    ax[0].plot(vs, [100 * m["stance_fraction_intact"] for m in ms], "s-", label="intact")
    ax[0].plot(vs, [100 * m["double_support_fraction"] for m in ms], "^-", label="double support")
    ax[0].plot([1.1, 1.1, 1.1], [53, 57, 10], "kx", label="paper at 1.1")
    ax[0].set(xlabel="intended speed (m/s)", ylabel="% of stride", title="stance fractions")
    ax[1].plot(vs, [m["knee_flexion_peak_swing_deg"] for m in ms], "o-", label="swing")
    ax[1].plot(vs, [m["knee_flexion_peak_stance_deg"] for m in ms], "s-", label="stance")
    ax[1].plot([1.1, 1.1], [60, 15], "kx", label="paper at 1.1")
    ax[1].set(xlabel="intended speed (m/s)", ylabel="deg", title="knee flexion peaks")
    ax[2].plot(vs, [m["knee_torque_peak_Nm_per_kg"] for m in ms], "o-", label="knee")
    ax[2].plot(vs, [m["ankle_torque_peak_Nm_per_kg"] for m in ms], "s-", label="ankle")
    ax[2].plot([1.1, 1.1], [1.0, 1.5], "kx", label="paper at 1.1")
    ax[2].set(xlabel="intended speed (m/s)", ylabel="N·m/kg", title="peak torques")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def reuse_or_run(out_dir: Path, workers: int, reuse: bool) -> dict[str, Outcome]:
    runs = out_dir / "runs"
    done = reuse_or_run_cases(all_cases() + B.biped_cases() + B.orbit_cases() + SO.stride_cases() + CZ.cases(),
                              runs, workers, reuse)
    # the socket's run-time ratio needs the socket run's end time: a second phase, in one worker
    socket = done["socket"].summary
    end = float(socket.get("end_time", 0.0)) or 45.0
    done.update(reuse_or_run_cases(timing_pair(end, float(socket.get("base_step", 0.005))), runs, 1, reuse))
    return done


def reuse_or_run_cases(cases: list, runs: Path, workers: int, reuse: bool) -> dict[str, Outcome]:
    if not reuse:
        return run_all(cases, runs, workers)
    import json
    done: dict[str, Outcome] = {}
    todo = []
    for c in cases:
        p = runs / c.id / c.summary_name
        if p.exists():
            done[c.id] = Outcome(c, runs / c.id, c.command(runs / c.id), float("nan"), 0, json.loads(p.read_text()))
        else:
            todo.append(c)
    done.update(run_all(todo, runs, workers) if todo else {})
    return done


def build(out_dir: Path, res: dict[str, Outcome], wall: float, reused: bool = False) -> str:
    S = {k: o.summary for k, o in res.items()}
    O = {k: o.out for k, o in res.items()}
    C = {k: o.case for k, o in res.items()}
    rows = [A.trial_row(C["trial_40s"], O["trial_40s"], S["trial_40s"])]
    sp = {v: f"speed_{v:.1f}" for v in SPEEDS}
    rows.append(A.speed_range_row({v: C[k] for v, k in sp.items()}, {v: O[k] for v, k in sp.items()},
                                  {v: S[k] for v, k in sp.items()}))
    gait = A.gait_rows(C["speed_1.1"], O["speed_1.1"], S["speed_1.1"])
    rows += gait[:2]
    rows.append(A.no_thrust_row(C["no_thrust"], O["no_thrust"], S["no_thrust"], S["trial_40s"]))
    rows.append(A.no_lift_row(C["no_lift"], O["no_lift"], S["no_lift"], O["trial_40s"]))
    rows += gait[2:]
    tn = {i: f"tuning_step{i}" for i in (1, 2, 3)}
    rows += A.tuning_rows({i: C[k] for i, k in tn.items()}, {i: O[k] for i, k in tn.items()},
                          {i: S[k] for i, k in tn.items()})
    rows.append(A.socket_row(C["socket"], O["socket"], S["socket"], C["socket_half_stiffness"],
                             O["socket_half_stiffness"], S["socket_half_stiffness"], O["trial_40s"],
                             S["rigid_to_socket_end"], S["socket_timing"],
                             [C["socket_timing"], C["rigid_to_socket_end"]], [O["socket_timing"], O["rigid_to_socket_end"]]))
    prow, energy = A.powered_rows(C["powered"], O["powered"], S["powered"], C["powered_no_output"],
                                  O["powered_no_output"], S["powered_no_output"], C["powered_no_end_damping"],
                                  O["powered_no_end_damping"], S["powered_no_end_damping"])
    rows += prow
    rows.append(A.runtime_row(C["trial_40s"], O["trial_40s"], S["trial_40s"]))

    speed_plot(out_dir / "speed_range.png", {v: S[k] for v, k in sp.items()})
    extra = ["## Speed range (steady walking, 24 s at each intended speed)\n",
             "![stance fractions, knee peaks and torques against speed](speed_range.png)\n",
             render_table(A.STEADY_HEADER, [A.steady_table_row(f"{v:.1f} m/s", S[k], v) for v, k in sp.items()]) + "\n",
             "Scenario `scenarios/validation/steady.yaml`, one run per speed: "
             "`python -m orchestrator run scenarios/validation/steady.yaml --set 'intent.speed_cmd=[{at: 0.0, value: V}]'` "
             "(exact commands under row 2). Metrics: steady strides (the first two at a speed left out).\n"]
    sens = [("encoder 12 bit (baseline, 1.1 m/s)", "speed_1.1")]
    sens[1:1] = [(f"encoder {b} bit", f"encoder_{b}") for b in ENCODER_BITS if b < 12]
    sens += [(f"encoder {b} bit", f"encoder_{b}") for b in ENCODER_BITS if b > 12]
    sens += [(f"tube noise σ {f:g} N / {m:g} N·m", f"noise_{i + 1}") for i, (f, m) in enumerate(NOISE_LEVELS)]
    sens += [(f"delay {k} sample{'s' if k > 1 else ''} (5 ms each) on angle, force, moment", f"delay_{k}") for k in DELAYS]
    extra += ["## Sensor sensitivity (the paper's discussion; at 1.1 m/s, 24 s)\n",
              "The paper gives no numbers here, so there is no band: fall or not, and the gait metrics.\n",
              render_table(A.STEADY_HEADER + ["swing samples in stance states %"],
                           [A.steady_table_row(lbl, S[k]) + [f"{100 * A.stance_states_in_swing(A.load(O[k])):.1f}"]
                            for lbl, k in sens]) + "\n",
              "Last column: share of the residual foot's swing samples (grf_y < 20 N, after 1.5 s) in which "
              "damping_knee.fmu is in stance state 1 or 2. Tube-sensor noise of σ 20 N (0.03 body weights) makes "
              "T51 (F_u > 0.05 body weights) fire in swing, so the knee gets stance damping (20) while it should "
              "swing; at σ 50 N the gait is lost in the first steps. The encoder resolution (8–16 bits) and 1–2 "
              "samples of delay change the gait metrics little at 1.1 m/s. Measured, not a paper row.\n",
              "Commands:\n", "```sh\n" + "\n".join(res[k].command for _, k in sens) + "\n```\n"]
    extra += ["## Powered knee: energy over 3.52–9.24 s (mean power, W)\n",
              render_table(["quantity", "paper", "ours"], [
                  ["∫q̇·T_A (energy.actuator_work)", "−9.9", f"{energy['actuator']:.1f}"],
                  ["rotor positive (energy.rotor_positive)", "+10.9", f"{energy['rotor_pos']:.1f}"],
                  ["rotor negative (energy.rotor_negative)", "−8.3", f"{energy['rotor_neg']:.1f}"],
                  ["rotor net", "2.6", f"{energy['rotor_net']:.1f}"],
                  ["electrical consumption (energy.electrical_positive)", "15.8", f"{energy['elec_pos']:.1f}"],
                  ["regenerable (−energy.electrical_negative)", "6.3", f"{-energy['elec_neg']:.1f}"],
                  ["Joule loss (energy.joule)", "6.9", f"{energy['joule']:.1f}"],
                  ["motor efficiency, rotor + / electrical +", "–", f"{100 * energy['efficiency']:.0f} %"]]) + "\n"]
    extra += CZ.section(res)  # issue 22: each deviation set back alone, the misses run again
    extra += ["## Notes on method\n",
              "- Every run is the orchestrator CLI on a scenario file with `--set` overrides, as printed; the runs "
              "live in `results/validation/runs/<case>/` (summary.json, result.csv, report.png).",
              "- Quantities the summary lacks are computed here from result.csv (validation/analysis.py): end-stop "
              "impact peaks (min `end_stop_torque` after the start step), toe touches in swing (ball force rising "
              "while the heel is off), tube-force peaks, mean powers (accumulator difference / 5.72 s), "
              "commanded torque |knee.knee_current_cmd|·0.0369·100.",
              "- The orchestrator has no run-time comparison; the socket's run-time ratio is the ratio of the "
              "real-time factors in summary.json of the socket run (to its end) and of the rigid trial cut at the "
              "socket run's end time (cases socket_timing and rigid_to_socket_end, run one after the other in one "
              "worker after the pool, so that both see the same load).",
              (f"- {len(res)} runs; this report regenerated from runs already in runs/ ({wall:.0f} s)." if reused else
               f"- {len(res)} runs, 2 workers, {wall:.0f} s wall for the whole validation.\n"),
              "## Not covered yet\n",
              "- The paper gives no motor efficiency number; ours is reported only (rotor positive / electrical "
              "positive power).",
              "- Socket (row 12): the tube-force comparison and the run-time ratio cover only the steps before the "
              f"socket variant's end, {A.outcome_text(S['socket'])}; the paper's comparison over the whole trial "
              "waits on that defect.",
              "- No thrust (row 5): the paper's stance fractions 65 % / 45 % and its poor speed tracking are compared "
              f"over a trial that {A.outcome_text(S['no_thrust'])} (the band asks for no fall).",
              "- Short early-outcome tests: the tuning-step-1 fall and the powered knee tripping are in "
              "tests/test_tuning_steps.py and tests/test_powered_walk.py; tests/test_validation_cases.py checks "
              "that every run here is a valid scenario with valid overrides; tests/test_validation_early.py checks "
              "the start straight into 1.4 m/s and the early fall under σ 50 N tube noise; tests/test_validation_report.py "
              "checks the row generator on given summaries.\n"]
    sc = [c.id for c in SO.stride_cases()]
    extra += SO.section({k: C[k] for k in sc}, {k: O[k] for k in sc}, {k: S[k] for k in sc})
    bc = [c.id for c in B.biped_cases() + B.orbit_cases()]
    extra += B.section({k: C[k] for k in bc}, {k: O[k] for k in bc}, {k: S[k] for k in bc})
    pre = ("Generated by `make validate` (`validation/run.py`). Bands: the gait bands are those of "
           "`tests/test_human_walk.py`; the others are stated per row. A miss is explained under its row.")
    return render_report(rows, extra, pre)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "validation")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--reuse", action="store_true", help="reuse runs already in OUT/runs")
    args = ap.parse_args(argv)
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    res = reuse_or_run(out, args.workers, args.reuse)
    broken = [k for k, o in res.items() if not o.summary]
    if broken:
        for k in broken:
            print(f"{k}: no summary.json: {res[k].stderr}", file=sys.stderr)
        return 1
    text = build(out, res, time.perf_counter() - start, args.reuse)
    (out / "report.md").write_text(text)
    print(f"wrote {out / 'report.md'} ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``sbg paper`` and ``sbg calibrate``: the paper's study with its scorecards, and the search for the
paper reading's unstated values.

``add_parser(subparsers)`` registers both; each parser sets ``func=run_<name>``. The model and
back-end options are those of ``sbg sweep`` (:mod:`sbg.sweep`).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from harness.regimes import LOW_TORQUE, NOMINAL_TORQUE

from .sweep import (_add_backend_options, _add_omega_n_option, _add_parallel_options, _fmu_refusals_as_one_line,
                    resolve_fmu)


def add_parser(subparsers) -> None:
    """Register ``paper`` and ``calibrate`` on an argparse subparsers object."""
    p = subparsers.add_parser(
        "paper", formatter_class=argparse.ArgumentDefaultsHelpFormatter, help="the paper's study: all sweeps, figures and the scorecard",
        description=f"Run the study of Sec. 4 (T_m = {NOMINAL_TORQUE:g} and {LOW_TORQUE:g} N m, average and adaptive MS, forward"
                    " and backward, omega_m/omega_n in [0.1, 3.5] and the [1.8, 2.8] zoom, case traces at"
                    " 2.34, 2.09, 2.60 analysed as Tables 1 and 3, a regime map over torque) for both readings of"
                    " the GTE sign (data sets paper_tables_gte and paper_study_gte) into OUT/<reading>/, and print the two"
                    " scorecards side by side (also OUT/scorecard.md and OUT/scorecard.json).")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    p.add_argument("--quick", action="store_true",
                   help="reduced grid and periods (make demo; < 5 min on 2 cores)")
    p.add_argument("--half-backlash", type=float, default=None, metavar="M",
                   help="half backlash b [m] for every sweep (default: the data set's)")
    p.add_argument("--damping-ratio", type=float, default=None, metavar="XI",
                   help="damping ratio xi [-] for every sweep (default: the data set's)")
    p.add_argument("--data-set", default=None, metavar="NAME",
                   help="run one reading only, on this data set (default: both, paper_tables_gte and paper_study_gte)")
    p.add_argument("--load-factor", type=float, default=None, metavar="S",
                   help="hypothesis: adaptive MS read at S x the load (1/a = 1.321, 1/cos(beta) = 1.221;"
                        " direct backend only; default 1, the model)")
    p.add_argument("--chaos-test", choices=("surrogates", "aperiodic"), default="surrogates",
                   help="what the chaos items count: aperiodic points that the 0-1 test calls chaotic and a rank"
                        " test against 19 iAAFT surrogates confirms (harness.chaos), or every aperiodic point")
    _add_omega_n_option(p)
    _add_backend_options(p)
    _add_parallel_options(p)
    p.set_defaults(func=run_paper)
    add_calibrate_parser(subparsers)


def add_calibrate_parser(subparsers) -> None:
    """Register ``calibrate``: the search for the paper reading's unstated values (docs/calibration.md §5)."""
    p = subparsers.add_parser(
        "calibrate", formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        help="search b, xi, the damping term and the GTE mean closest to the paper's located points",
        description="Sweep every candidate (backward, adaptive MS, direct backend), score it with the objective"
                    " of docs/calibration.md §5, refine the best at a finer step with continuation; writes"
                    " OUT/ranking.json, OUT/ranking.md, OUT/landscape.png; sweeps cached in OUT (resumable).")
    p.add_argument("--out", type=Path, required=True, metavar="DIR")
    p.add_argument("--data-set", default="paper_study_gte", metavar="NAME")
    p.add_argument("--torque", type=float, default=LOW_TORQUE, metavar="N·m")
    p.add_argument("--b", type=float, nargs="+", default=None, metavar="M", help="half backlash values [m]")
    p.add_argument("--xi", type=float, nargs="+", default=None, help="damping ratios [-]")
    p.add_argument("--damping-on", nargs="+", default=None, choices=("dte_rate", "relative_rate"))
    p.add_argument("--gte-mean", nargs="+", default=None, choices=("removed", "kept"))
    p.add_argument("--load-factor", nargs="+", type=float, default=None, metavar="S",
                   help="hypothesis: adaptive MS read at S x the load (1/a = 1.321, 1/cos(beta) = 1.221; default 1)")
    p.add_argument("--omega-min", type=float, default=1.8)
    p.add_argument("--omega-max", type=float, default=2.8)
    p.add_argument("--step", type=float, default=0.01, help="coarse grid step")
    p.add_argument("--refine", type=int, default=4, help="best candidates rerun at --refine-step (0: none)")
    p.add_argument("--refine-step", type=float, default=0.0025)
    p.add_argument("--transient", type=int, default=500)
    p.add_argument("--record", type=int, default=200)
    p.add_argument("--no-continuation", action="store_true", help="skip locating the first doubling by continuation")
    p.add_argument("--workers", type=int, default=None)
    p.set_defaults(func=run_calibrate)


def run_calibrate(args) -> int:
    """``sbg calibrate``: coarse grid, ranking, refinement of the best, landscape figure."""
    from harness import calibration as C
    from harness.figures import save
    kw = {k: v for k, v in (("b", args.b), ("xi", args.xi), ("damping_on", args.damping_on),
                            ("gte_mean", args.gte_mean), ("load_factor", args.load_factor)) if v is not None}
    cands = C.candidates(**kw)
    common = dict(data_set=args.data_set, transient=args.transient, record=args.record,
                  omega=(args.omega_min, args.omega_max), torque=args.torque)
    t0 = time.perf_counter()
    rows = C.run_search(args.out / "coarse", cands, workers=args.workers, step=args.step, **common)
    best = [r["candidate"] for r in rows if r["J"] is not None][:args.refine]
    fine = C.run_search(args.out / "fine", best, workers=args.workers, step=args.refine_step, **common) if best else []
    for row in fine:
        row["continuation_first_doubling"] = (None if args.no_continuation else
                                              C.continuation_first_doubling(row["candidate"], args.data_set,
                                                                            torque=args.torque))
    text = ["## Coarse grid (step %g)" % args.step, "", C.ranking_table(rows), "",
            "## Best candidates refined (step %g)" % args.refine_step, "", C.ranking_table(fine), ""]
    for row in fine:
        text.append(f"* {row['key']}: first doubling by continuation"
                    f" {row.get('continuation_first_doubling')}")
    (args.out / "ranking.md").write_text("\n".join(text) + "\n")
    save(C.landscape_figure(rows), args.out, "landscape")
    print("\n".join(text))
    print(f"\n{len(rows)} candidates in {time.perf_counter() - t0:.0f} s -> {args.out}/ranking.md, landscape.png")
    return 0


@_fmu_refusals_as_one_line
def run_paper(args) -> int:
    """``sbg paper``: the study for each reading, its figures and the scorecards side by side."""
    from harness import scorecard
    from harness.chaos import SurrogateChaosTest
    from harness.parallel import progress_bar
    from harness.paper import READING_NOTES, READINGS, StudyPlan, plan_jobs, reading_scorecard, run_study, write_figures
    fmu = str(resolve_fmu(args.fmu).resolve()) if args.backend == "fmu" else None
    overrides = {k: v for k, v in (("half_backlash", args.half_backlash), ("damping_ratio", args.damping_ratio),
                                   ("omega_n", args.omega_n), ("load_factor", args.load_factor)) if v is not None}
    plan = (StudyPlan.quick if args.quick else StudyPlan)(backend=args.backend, fmu_path=fmu, overrides=overrides)
    readings = (args.data_set,) if args.data_set else READINGS
    t0 = time.perf_counter()
    cards, figures = {}, {}
    for name in readings:
        sub, out = plan.reading(name), args.out / name
        n = len(plan_jobs(sub, out))
        chaos_test = SurrogateChaosTest() if args.chaos_test == "surrogates" else None
        with progress_bar(total=n + 3, desc=f"{name}: sweeps, then traces", unit="job") as bar:
            study = run_study(sub, out, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                              on_sweep=lambda _n, r: bar.update(1), on_trace=lambda case: bar.update(1),
                              chaos_test=chaos_test)
        figures[name] = (out / "figures", len(write_figures(study, out / "figures")))
        cards[name] = reading_scorecard(study)
    header = (f"# Scorecards ({'quick' if args.quick else 'full'} study, backend {args.backend})\n\n"
              f"grid step {plan.full_step} (zoom {plan.zoom_step}), {plan.transient} transient +"
              f" {plan.record} recorded mesh periods per point; parameter overrides {overrides or 'none'}"
              " (else each data set's defaults); criteria: harness/regimes.py, harness/claims_nominal.py, harness/claims_low.py,"
              " harness/cases.py, harness/classify.py; chaos: "
              + (f"{SurrogateChaosTest.name} (harness/chaos.py)" if args.chaos_test == "surrogates"
                 else "every aperiodic point"))
    md, js = scorecard.write(cards, args.out, header)
    for name, card in cards.items():
        print(f"\n=== reading {name}: {READING_NOTES.get(name, '')}\n{scorecard.to_text(card)}")
    print("\n" + scorecard.side_by_side(cards))
    print("\n" + newcomer_summary(cards, figures, md, js, time.perf_counter() - t0))
    return 0


def newcomer_summary(cards: dict, figures: dict, md, js, seconds: float) -> str:
    """A few lines for someone who has just run ``make demo``: what each reading reproduces, where things are."""
    from harness import scorecard
    from harness.paper import READING_NOTES
    lines = ["What this run shows:"]
    for name, card in cards.items():
        items = card["items"]
        yes = [i.id for i in items if i.verdict == "reproduced"]
        n = scorecard.counts(items)
        lines.append(f"* {name} ({READING_NOTES.get(name, 'data set')}): {n['reproduced']} of {len(items)} claims"
                     f" reproduced, {n['shifted']} shifted, {n['absent']} absent, {n['refuted']} refuted,"
                     f" {n['not evaluated']} not evaluated (remarks, not counted: {len(card.get('remarks', []))});"
                     f" reproduced: {', '.join(yes) or 'none'}")
        lines.append(f"  omega_n used: {card['omega_n']} rad/s; figures: {figures[name][0]} ({figures[name][1]} files)")
    lines.append(f"Scorecards: {md} (tables) and {js} (numbers); {seconds:.0f} s. The physical default (`paper_tables_gte`)"
                 " keeps the GTE sign the tables fix; the paper's chaos needs the other sign (docs/paper_study.md).")
    return "\n".join(lines)

"""``sbg analyze FILE``: the analysis pipeline on one stored trace.

``add_parser(subparsers)`` registers the ``analyze`` subcommand on an argparse
subparsers object; ``run(args)`` executes it and returns the exit status: 0
when at least one estimator ran, 2 when none could or the input is bad (one
line on stderr, no traceback). Input: ``.npy`` or ``.csv`` (first column), or
a harness trace ``.h5`` (:mod:`harness.analysis.loading`). The computation is
:func:`harness.analysis.pipeline.analyse`; each estimator (``lle``, ``d2``,
``rqa``, ``zero_one``) runs on its own and one that cannot run is reported
with its reason, in the text and in the JSON (``"zero_one": {"skipped": ...}``).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from harness.analysis.embedding import KINDS
from harness.analysis.loading import load_trace
from harness.analysis.options import FixedRecurrenceRate, Metric, RecurrenceThreshold
from harness.analysis.pipeline import ESTIMATORS, Settings, analyse
from harness.analysis.recurrence import recurrence_image

DEFAULT_RECURRENCE_RATE = 0.05
RP_PIXELS = 800


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``analyze`` on an ``argparse`` subparsers object."""
    p = subparsers.add_parser(
        "analyze", help="chaos and recurrence analysis of a trace",
        description="Delay (maps: 1; flows: first AMI minimum), embedding dimension (FNN, 10 %% "
                    "rule), largest Lyapunov exponent (Rosenstein) with units, correlation "
                    "dimension, RQA and the 0-1 test of one series: .npy or .csv (first "
                    "column) or a harness .h5 trace (dataset dte_bar, attribute dt [s]). "
                    "Each estimator runs on its own; one that cannot run says why.")
    p.add_argument("file", metavar="FILE", type=Path, help=".npy, .csv or harness .h5 trace")
    p.add_argument("--dim", type=int, help="embedding dimension (default: FNN, 10 %% rule)")
    p.add_argument("--delay", type=int, help="delay in samples (default: see --kind)")
    p.add_argument("--kind", choices=KINDS, default="auto",
                   help="map: delay 1; flow: first AMI minimum; auto (default): flow if the "
                        "lag-1 autocorrelation is >= 0.707 (>= 8 samples per oscillation)")
    thr = p.add_mutually_exclusive_group()
    thr.add_argument("--threshold", type=float, help="fixed recurrence threshold eps")
    thr.add_argument("--recurrence-rate", type=float,
                     help=f"fixed recurrence rate (default {DEFAULT_RECURRENCE_RATE})")
    p.add_argument("--theiler", type=int, help="Theiler window in samples (default dim*delay)")
    p.add_argument("--lmin", type=int, default=2, help="minimal line length (default 2)")
    p.add_argument("--metric", choices=[m.value for m in Metric], default="euclidean")
    p.add_argument("--dt", type=float, help="sampling interval in s (overrides the file's)")
    p.add_argument("--samples-per-period", type=float, metavar="P",
                   help="samples per forcing (mesh) period of a forced flow (overrides the "
                        "file's): LLE per period, also from the stroboscopic section, and D2's "
                        "plateaus either side of the sampling scale named")
    p.add_argument("--rqa-points", type=int, default=30_000,
                   help="RQA on the last N embedded points (default 30000)")
    p.add_argument("--seed", type=int, default=0, help="seed for reference subsampling")
    p.add_argument("--surrogates", type=int, default=0, metavar="N",
                   help="nonlinearity test against N iAAFT surrogates (19: one-sided 0.05; "
                        "default 0: no test)")
    pick = p.add_mutually_exclusive_group()
    pick.add_argument("--only", metavar="NAMES",
                      help=f"comma-separated estimators to run, of {','.join(ESTIMATORS)}")
    pick.add_argument("--skip", metavar="NAMES", help="comma-separated estimators not to run")
    p.add_argument("--json", action="store_true", help="print a JSON object")
    p.add_argument("--figures", type=Path, metavar="DIR", help="write PNG figures to DIR")
    p.set_defaults(func=run)  # the project convention (sbg.cli dispatches args.func)
    return p


def _estimator_names(text: str, flag: str) -> set:
    names = {n.strip() for n in text.split(",") if n.strip()}
    unknown = sorted(names - set(ESTIMATORS))
    if unknown or not names:
        raise ValueError(f"{flag}: unknown estimator '{unknown[0] if unknown else text}'; "
                         f"choose from {', '.join(ESTIMATORS)}.")
    return names


def settings_from_args(args, trace) -> Settings:
    """Check the flags (ValueError naming the flag) and build the pipeline's Settings."""
    limits = [("dim", 1), ("delay", 1), ("theiler", 0), ("lmin", 1), ("rqa_points", 2),
              ("surrogates", 0)]
    for name, low in limits:
        value = getattr(args, name)
        if value is not None and value < low:
            raise ValueError(f"--{name.replace('_', '-')} must be >= {low}, got {value}.")
    for flag in ("dt", "samples_per_period"):
        value = getattr(args, flag)
        if value is not None and not value > 0:
            raise ValueError(f"--{flag.replace('_', '-')} must be > 0, got {value}.")
    per = args.samples_per_period
    if per is None:
        per = getattr(trace, "samples_per_mesh_period", None)
    chosen = set(ESTIMATORS)
    if args.only is not None:
        chosen = _estimator_names(args.only, "--only")
    elif args.skip is not None:
        chosen -= _estimator_names(args.skip, "--skip")
    return Settings(dim=args.dim, delay=args.delay, theiler=args.theiler, kind=args.kind,
                    lmin=args.lmin, metric=Metric(args.metric), threshold=_rqa_threshold(args),
                    rqa_points=args.rqa_points,
                    dt=args.dt if args.dt is not None else getattr(trace, "dt", None),
                    samples_per_mesh_period=per,
                    seed=args.seed, estimators=tuple(e for e in ESTIMATORS if e in chosen),
                    surrogates=args.surrogates)


def _rqa_threshold(args):
    if args.threshold is not None:
        if not args.threshold > 0:
            raise ValueError(f"--threshold (eps) must be > 0, got {args.threshold}.")
        return RecurrenceThreshold(args.threshold)
    rr = DEFAULT_RECURRENCE_RATE if args.recurrence_rate is None else args.recurrence_rate
    if not 0 < rr < 1:
        raise ValueError(f"--recurrence-rate must lie in (0, 1), got {rr}.")
    return FixedRecurrenceRate(rr)


def _line(label: str, entry: dict, value) -> str:
    if "skipped" in entry:
        return f"{label:<22}skipped: {entry['skipped']}"
    if "result" in entry:
        why = f" ({entry['why']})" if "why" in entry else ""
        return f"{label:<22}{entry['result']}{why}"
    return f"{label:<22}{value(entry)}"


def _lle_text(e: dict) -> str:
    text = f"{e['value']:.6g} {e['units']} ({e['per_sample']:.6g} 1/sample"
    if e["per_mesh_period"] is not None:
        text += f", {e['per_mesh_period']:.6g} 1/mesh period"
    text += ")"
    sec = e.get("section")
    if sec is not None:
        text += "\n  section: " + (sec.get("skipped") or sec["agreement"])
    return text


def _d2_text(e: dict) -> str:
    text = f"{e['value']:.3f} ± {e['uncertainty']:.3f}"
    for p in e.get("plateaus", []):
        text += (f"\n  plateau {p['value']:.3f} ± {p['uncertainty']:.3f} at r {p['r_low']:.3g}-"
                 f"{p['r_high']:.3g}: {p['meaning']}")
    return text + (f"\n  {e['note']}" if "note" in e else "")


def _surrogate_lines(e: dict) -> list:
    if "skipped" in e:
        return [f"{'surrogate test':<22}skipped: {e['skipped']}"]
    lines = [f"surrogate test        {e['verdict']} ({e['n_surrogates']} iAAFT surrogates of the "
             f"last {e['n_samples']} samples, significance <= {e['significance']:.3g})"]
    for name, t in e["tests"].items():
        lo, hi = t["surrogate_range"]
        lines.append(f"  {name:<17} data {t['value']:.4g}, surrogates {lo:.4g} to {hi:.4g}, "
                     f"rank {t['rank']}: {'rejected' if t['rejected'] else 'not rejected'} at "
                     f"{t['alpha']:.3g}")
    return lines


def format_report(r: dict) -> str:
    """Human-readable report of :func:`~harness.analysis.pipeline.analyse`'s dictionary."""
    lines = [f"samples               {r['n_samples']}"]
    if "embedding" in r:
        lines.append(f"embedding             skipped: {r['embedding']['skipped']}")
    else:
        lines += [
            f"delay                 {r['delay']} samples ({r['delay_choice']})",
            f"embedding dimension   {r['embedding_dimension']} ({r['dimension_choice']})",
            f"Theiler window        {r['theiler']} samples ({r['metric']} norm)",
        ]
    lines += [
        _line("largest Lyapunov exp.", r["lle"], _lle_text),
        _line("correlation dimension", r["d2"], _d2_text),
        _line("0-1 test K", r["zero_one"], lambda e: f"{e['K']:.3f}"),
    ]
    if "surrogates" in r:
        lines += _surrogate_lines(r["surrogates"])
    q = r["rqa"]
    if "measures" in q:
        lines.append(f"RQA ({q['n_points']} points, eps = {q['eps']:.6g}):")
        lines += [f"  {k:<5} {v:.6g}" for k, v in q["measures"].items()]
    else:
        lines.append(_line("RQA", q, str))
    return "\n".join(lines)


def write_figures(directory: Path, details: dict) -> list:
    """RP, AMI, FNN, divergence and correlation-slope figures of what ran (needs matplotlib)."""
    from harness.analysis import plots

    written = []
    if details.get("rqa") is not None:
        pts, res = details["rqa"]
        image = recurrence_image(pts, res.eps, size=RP_PIXELS, theiler=res.theiler,
                                 metric=details["metric"])
        written.append(plots.save(plots.recurrence_plot_figure(image, res.n_points),
                                  directory / "recurrence_plot.png"))
    if details.get("ami") is not None:
        written.append(plots.save(plots.ami_figure(details["ami"], details["delay"]),
                                  directory / "ami.png"))
    if details.get("fnn") is not None:
        written.append(plots.save(plots.fnn_figure(details["fnn"]), directory / "fnn.png"))
    if details.get("lle") is not None:
        curve, estimate = details["lle"]
        written.append(plots.save(plots.divergence_figure(curve, estimate),
                                  directory / "divergence.png"))
    if details.get("d2") is not None:
        written.append(plots.save(plots.slopes_figure(details["d2"]),
                                  directory / "correlation_slopes.png"))
    return written


def run(args) -> int:
    """Execute ``analyze``: 0 if at least one estimator ran, 2 if none could or on bad input."""
    try:
        settings_from_args(args, None)  # flags first: no file is read for a bad flag
        trace = load_trace(Path(args.file))
        report, details = analyse(trace.x, settings_from_args(args, trace))
        if args.figures is not None:
            write_figures(Path(args.figures), details)
    except (ValueError, OSError) as exc:
        print(f"sbg analyze: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    if not report["ran"]:
        reasons = "; ".join(report[n]["skipped"] for n in ESTIMATORS
                            if report[n].get("skipped") != "not requested")
        print(f"sbg analyze: error: no estimator could run ({reasons}).", file=sys.stderr)
        return 2
    return 0

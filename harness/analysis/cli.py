"""``sbg analyze FILE``: the analysis pipeline on one stored trace.

``add_parser(subparsers)`` registers the ``analyze`` subcommand on an argparse
subparsers object; ``run(args)`` executes it and returns the exit status
(0 success, 2 bad input). Input: ``.npy`` or ``.csv`` (first column), or a
harness trace ``.h5`` with the 1-D dataset ``dte_bar`` and the attribute
``dt`` [s] (optional ``samples_per_mesh_period``).
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .correlation import d2
from .dimension import dimension_from_fnn, fnn
from .embedding import ami, autocorrelation, delay_from_acf, delay_from_ami, embed
from .lyapunov import fit_lyapunov, lle_rosenstein
from .options import AutoRegion, FixedRecurrenceRate, Metric, RecurrenceThreshold
from .recurrence import recurrence_image
from .rqa_measures import rqa
from .zero_one import zero_one_test

DEFAULT_RECURRENCE_RATE = 0.05
MAX_FNN_REFERENCES = 20_000
MAX_LLE_REFERENCES = 200_000
D2_REFERENCES = 5_000
ZERO_ONE_SAMPLES = 5_000
RP_PIXELS = 800
MIN_SAMPLES = 200


@dataclass(frozen=True)
class Trace:
    """A scalar series with its sampling interval [s] and samples per mesh period (or None)."""

    x: np.ndarray
    dt: float | None
    samples_per_mesh_period: float | None


def load_trace(path: Path) -> Trace:
    """Read ``.npy``/``.csv`` (first column) or a harness ``.h5`` trace."""
    if not path.is_file():
        raise ValueError(f"FILE '{path}' does not exist.")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        data = np.load(path, allow_pickle=False)
    elif suffix == ".csv":
        data = np.genfromtxt(path, delimiter=",")
        data = data[~np.isnan(data if data.ndim == 1 else data[:, 0])]
    elif suffix in (".h5", ".hdf5"):
        return _load_h5(path)
    else:
        raise ValueError(f"FILE must be .npy, .csv or .h5, got '{suffix}'.")
    data = np.asarray(data, dtype=float)
    x = data if data.ndim == 1 else data[:, 0]
    return Trace(x, None, None)


def _load_h5(path: Path) -> Trace:
    import h5py

    with h5py.File(path, "r") as f:
        if "dte_bar" not in f:
            raise ValueError(f"'{path}' has no dataset 'dte_bar'.")
        x = np.asarray(f["dte_bar"][...], dtype=float)
        if x.ndim != 1:
            raise ValueError(f"dataset 'dte_bar' must be 1-D, got shape {x.shape}.")
        if "dt" not in f.attrs:
            raise ValueError(f"'{path}' has no attribute 'dt' (sampling interval in s).")
        spm = f.attrs.get("samples_per_mesh_period")
        return Trace(x, float(f.attrs["dt"]), None if spm is None else float(spm))


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``analyze`` on an ``argparse`` subparsers object."""
    p = subparsers.add_parser(
        "analyze", help="chaos and recurrence analysis of a trace",
        description="Delay (first AMI minimum), embedding dimension (FNN, 10 % rule), "
                    "largest Lyapunov exponent (Rosenstein) with units, correlation "
                    "dimension, RQA and the 0-1 test of one series: .npy or .csv (first "
                    "column) or a harness .h5 trace (dataset dte_bar, attribute dt [s]).")
    p.add_argument("file", metavar="FILE", type=Path, help=".npy, .csv or harness .h5 trace")
    p.add_argument("--dim", type=int, help="embedding dimension (default: FNN, 10 %% rule)")
    p.add_argument("--delay", type=int, help="delay in samples (default: first AMI minimum)")
    thr = p.add_mutually_exclusive_group()
    thr.add_argument("--threshold", type=float, help="fixed recurrence threshold eps")
    thr.add_argument("--recurrence-rate", type=float,
                     help=f"fixed recurrence rate (default {DEFAULT_RECURRENCE_RATE})")
    p.add_argument("--theiler", type=int, help="Theiler window in samples (default dim*delay)")
    p.add_argument("--lmin", type=int, default=2, help="minimal line length (default 2)")
    p.add_argument("--metric", choices=[m.value for m in Metric], default="euclidean")
    p.add_argument("--dt", type=float, help="sampling interval in s (overrides the file's)")
    p.add_argument("--rqa-points", type=int, default=30_000,
                   help="RQA on the last N embedded points (default 30000)")
    p.add_argument("--seed", type=int, default=0, help="seed for reference subsampling")
    p.add_argument("--json", action="store_true", help="print a JSON object")
    p.add_argument("--figures", type=Path, metavar="DIR", help="write PNG figures to DIR")
    p.set_defaults(func=run)  # the project convention (sbg.cli dispatches args.func)
    return p


def _embedding(x, args, rng):
    n = x.shape[0]
    if args.delay is None:
        lags = max(2, min(n // 10, 2000))
        curve = ami(x, lags)
        try:
            delay = delay_from_ami(curve)
        except ValueError:
            delay = delay_from_acf(autocorrelation(x, lags))
    else:
        curve, delay = None, args.delay
    fcurve = None
    if args.dim is None:
        fcurve = fnn(x, max_dim=10, delay=delay, theiler=delay,
                     n_ref=min(MAX_FNN_REFERENCES, n - 10 * delay), rng=rng)
        dim = dimension_from_fnn(fcurve)
    else:
        dim = args.dim
    return delay, dim, curve, fcurve


def check_args(args) -> None:
    """Reject impossible settings before any computation (ValueError naming the flag)."""
    limits = [("dim", 1), ("delay", 1), ("theiler", 0), ("lmin", 1), ("rqa_points", 2)]
    for name, low in limits:
        value = getattr(args, name)
        if value is not None and value < low:
            raise ValueError(f"--{name.replace('_', '-')} must be >= {low}, got {value}.")
    if args.dt is not None and not args.dt > 0:
        raise ValueError(f"--dt must be > 0, got {args.dt}.")
    _rqa_threshold(args)


def _rqa_threshold(args):
    if args.threshold is not None:
        if not args.threshold > 0:
            raise ValueError(f"--threshold (eps) must be > 0, got {args.threshold}.")
        return RecurrenceThreshold(args.threshold)
    rr = DEFAULT_RECURRENCE_RATE if args.recurrence_rate is None else args.recurrence_rate
    if not 0 < rr < 1:
        raise ValueError(f"--recurrence-rate must lie in (0, 1), got {rr}.")
    return FixedRecurrenceRate(rr)


def _correlation_dimension(x, dim, delay, theiler, rng):
    """D2 over m = dim-2..dim+2, or None (with a warning) when no plateau exists."""
    spread = float(np.std(x))
    try:
        return d2(x, dims=range(max(1, dim - 2), dim + 3), delay=delay, theiler=theiler,
                  r_min=spread / 300, r_max=spread, n_ref=D2_REFERENCES, rng=rng)
    except ValueError as exc:
        print(f"sbg analyze: warning: no correlation dimension ({exc})", file=sys.stderr)
        return None


def analyse(trace: Trace, args) -> tuple[dict, dict]:
    """Run the pipeline; returns (JSON-ready report, results for the figures)."""
    rng = np.random.default_rng(args.seed)
    x = trace.x
    if x.shape[0] < MIN_SAMPLES or not np.all(np.isfinite(x)):
        raise ValueError(f"the series must be finite with at least {MIN_SAMPLES} samples, "
                         f"got {x.shape[0]}.")
    dt = args.dt if args.dt is not None else trace.dt
    delay, dim, ami_curve, fnn_curve = _embedding(x, args, rng)
    pts = embed(x, dim, delay)
    theiler = dim * delay if args.theiler is None else args.theiler
    metric = Metric(args.metric)
    horizon = int(min(max(20, 40 * delay), pts.shape[0] // 10))  # about 10 mean periods
    curve = lle_rosenstein(pts, theiler=theiler, horizon=horizon, metric=metric,
                           n_ref=min(MAX_LLE_REFERENCES, pts.shape[0] - horizon), rng=rng)
    lle = fit_lyapunov(curve, AutoRegion(), dt=dt,
                       samples_per_mesh_period=trace.samples_per_mesh_period)
    d2e = _correlation_dimension(x, dim, delay, theiler, rng)
    rqa_pts = pts[-args.rqa_points:]
    res = rqa(rqa_pts, _rqa_threshold(args), theiler=theiler, lmin=args.lmin, metric=metric)
    step = int(round(trace.samples_per_mesh_period)) if trace.samples_per_mesh_period else delay
    k = zero_one_test(x[::max(step, 1)][-ZERO_ONE_SAMPLES:]).K
    report = {
        "n_samples": int(x.shape[0]), "delay": int(delay), "embedding_dimension": int(dim),
        "theiler": int(theiler), "metric": metric.value,
        "lle": lle.per_second if dt is not None else lle.per_sample,
        "lle_units": "1/s" if dt is not None else "1/sample",
        "lle_per_sample": lle.per_sample,
        "lle_per_mesh_period": None if np.isnan(lle.per_mesh_period) else lle.per_mesh_period,
        "lle_fit_region": [lle.fit.region.start, lle.fit.region.stop],
        "d2": None if d2e is None else d2e.value,
        "d2_uncertainty": None if d2e is None else d2e.uncertainty,
        "rqa": res.measures(), "rqa_eps": res.eps, "rqa_points": res.n_points,
        "zero_one_K": k,
    }
    results = dict(ami=ami_curve, fnn=fnn_curve, curve=curve, lle=lle, d2=d2e,
                   rqa_points=rqa_pts, rqa=res, metric=metric, delay=delay)
    return report, results


def format_report(r: dict) -> str:
    """Human-readable report of :func:`analyse`'s dictionary."""
    q = r["rqa"]
    lines = [
        f"samples               {r['n_samples']}",
        f"delay                 {r['delay']} samples",
        f"embedding dimension   {r['embedding_dimension']}",
        f"Theiler window        {r['theiler']} samples ({r['metric']} norm)",
        f"largest Lyapunov exp. {r['lle']:.6g} {r['lle_units']}"
        f" ({r['lle_per_sample']:.6g} 1/sample"
        + (f", {r['lle_per_mesh_period']:.6g} 1/mesh period)" if r["lle_per_mesh_period"]
           is not None else ")"),
        "correlation dimension " + ("none (no plateau)" if r["d2"] is None else
                                    f"{r['d2']:.3f} ± {r['d2_uncertainty']:.3f}"),
        f"0-1 test K            {r['zero_one_K']:.3f}",
        f"RQA ({r['rqa_points']} points, eps = {r['rqa_eps']:.6g}):",
    ]
    lines += [f"  {k:<5} {v:.6g}" for k, v in q.items()]
    return "\n".join(lines)


def write_figures(directory: Path, results: dict) -> list:
    """RP, AMI, FNN, divergence and correlation-slope figures as PNGs (needs matplotlib)."""
    from . import plots

    written = []
    image = recurrence_image(results["rqa_points"], results["rqa"].eps, size=RP_PIXELS,
                             theiler=results["rqa"].theiler, metric=results["metric"])
    written.append(plots.save(plots.recurrence_plot_figure(image, results["rqa"].n_points),
                              directory / "recurrence_plot.png"))
    if results["ami"] is not None:
        written.append(plots.save(plots.ami_figure(results["ami"], results["delay"]),
                                  directory / "ami.png"))
    if results["fnn"] is not None:
        written.append(plots.save(plots.fnn_figure(results["fnn"]), directory / "fnn.png"))
    written.append(plots.save(plots.divergence_figure(results["curve"], results["lle"]),
                              directory / "divergence.png"))
    if results["d2"] is not None:
        written.append(plots.save(plots.slopes_figure(results["d2"]),
                                  directory / "correlation_slopes.png"))
    return written


def run(args) -> int:
    """Execute ``analyze``; errors in the input give a message and exit status 2."""
    try:
        check_args(args)
        trace = load_trace(Path(args.file))
        report, results = analyse(trace, args)
        if args.figures is not None:
            write_figures(Path(args.figures), results)
    except (ValueError, OSError, KeyError) as exc:
        print(f"sbg analyze: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    return 0

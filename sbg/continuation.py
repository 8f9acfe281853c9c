"""``sbg continue``: continuation of periodic orbits with bifurcation location and a figure.

Writes into ``--out``: ``branches.npz`` (arrays per branch), ``continuation.json``
(metadata, located bifurcations, Feigenbaum ratios) and ``continuation.png``;
each file is written to a temporary name and renamed (atomic).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from sbg_fmu import Model, ModelConfig
from sbg_fmu.simulate import run_at_speed

from harness.continuation.bifurcation import feigenbaum_ratios, switch_at_period_doubling
from harness.continuation.continuation import ContinuationOptions, continue_branch
from harness.continuation.periodmap import PeriodMap
from harness.continuation.shooting import ConvergenceError, shoot


def add_parser(subparsers):
    """Register the ``continue`` subcommand on an ``argparse`` subparsers object."""
    p = subparsers.add_parser("continue", help="continue periodic orbits in omega_m/omega_n, locate bifurcations")
    p.add_argument("--torque", type=float, default=89.5, help="pinion torque T_m [N m] (default 89.5)")
    p.add_argument("--stiffness", choices=("adaptive", "average"), default="adaptive")
    p.add_argument("--data-set", default="paper_tables_gte")
    p.add_argument("--damping-ratio", type=float, default=None)
    p.add_argument("--half-backlash", type=float, default=None, help="[m]")
    p.add_argument("--omega-n", type=float, default=None, metavar="RAD/S",
                   help="normalising frequency of the omega_m/omega_n axis [rad/s] (default: the paper's"
                        " omega_n(T_m), Eq. 15; the model's damping does not change with it)")
    p.add_argument("--omega-start", type=float, default=2.8, help="start omega_m/omega_n")
    p.add_argument("--omega-end", type=float, default=1.8, help="end omega_m/omega_n")
    p.add_argument("--torque-end", type=float, default=None,
                   help="continue in T_m from --torque to this torque [N m] at --omega-start instead of in speed")
    p.add_argument("--period-n", type=int, default=1, help="period of the start orbit [mesh periods]")
    p.add_argument("--cascade", type=int, default=3, help="doubled branches to follow from period doublings")
    p.add_argument("--max-points", type=int, default=400)
    p.add_argument("--sweep-points", type=int, default=101, help="speeds of the overlaid sweep (0: none)")
    p.add_argument("--out", type=Path, default=Path("out/continuation"))
    p.set_defaults(func=run)
    return p


def _atomic_write(path: Path, write) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _bifurcation_record(b) -> dict:
    return {"kind": b.kind, "ratio": b.ratio, "torque": b.torque, "period_n": b.period_n,
            "z": b.z.tolist(), "multipliers_re": b.multipliers.real.tolist(),
            "multipliers_im": b.multipliers.imag.tolist()}


def compute_branches(pmap, model, args):
    """Start orbit, main branch and up to ``args.cascade`` doubled branches (breadth first)."""
    start = args.omega_start
    run = run_at_speed(model, start, transient=2000, record=1)
    orbit = shoot(pmap, run.poincare[-1], args.period_n, ratio=start, torque=args.torque)
    if args.torque_end is None:
        options = ContinuationOptions(max_points=args.max_points)
        first, last = start, args.omega_end
    else:
        options = ContinuationOptions(parameter="torque", max_points=args.max_points)
        first, last = args.torque, args.torque_end
    bounds = (min(first, last), max(first, last))
    branches = [continue_branch(pmap, orbit, bounds, options, direction=np.sign(last - first))]
    queue = [b for b in branches[0].bifurcations if b.kind == "period_doubling"]
    while queue and len(branches) <= args.cascade:
        pd = queue.pop(0)
        if any(_passes_through(b, pd) for b in branches if b.period_n == 2 * pd.period_n):
            continue  # an isola already followed from another period doubling
        try:
            orbit2, away = switch_at_period_doubling(pmap, pd, options.parameter, options=options)
            branch = continue_branch(pmap, orbit2, bounds, options, initial_tangent=away)
        except ConvergenceError:
            continue
        branches.append(branch)
        queue += [b for b in branch.bifurcations if b.kind == "period_doubling" and b.period_n == branch.period_n]
    return branches


def _relabel(branch, scale: float):
    """``branch`` with its speeds (and those of its bifurcations) multiplied by ``scale``."""
    if scale == 1.0:
        return branch
    bifs = [dataclasses.replace(b, ratio=b.ratio * scale) for b in branch.bifurcations]
    return dataclasses.replace(branch, ratio=branch.ratio * scale, bifurcations=bifs)


def _passes_through(branch, point, radius: float = 0.02) -> bool:
    """Whether ``branch`` comes within ``radius`` of ``point`` in ``(z, parameter)`` (scaled as continued)."""
    if branch.parameter == "ratio":
        dp = branch.ratio - point.ratio
    else:
        dp = (branch.torque - point.torque) / max(abs(branch.torque[0]), 1.0)
    d = np.hypot(np.linalg.norm(branch.z - point.z, axis=1), dp)
    return bool(d.min() < radius)


def _cascade_points(branches) -> list:
    """First period doubling of each period 1, 2, 4, ... branch, in cascade order."""
    firsts = {}
    for br in branches:
        pds = [b for b in br.bifurcations if b.kind == "period_doubling"]
        if pds and br.period_n not in firsts:
            firsts[br.period_n] = pds[0].ratio if br.parameter == "ratio" else pds[0].torque
    return [firsts[n] for n in sorted(firsts)]


def run(args) -> int:
    """Execute ``sbg continue``; returns the exit status."""
    if not args.omega_start > 0 or not args.omega_end > 0 or args.omega_start == args.omega_end:
        raise ValueError("`--omega-start` and `--omega-end` must be positive and different")
    if args.torque_end is not None and args.torque_end == args.torque:
        raise ValueError("`--torque-end` must differ from `--torque`")
    if args.period_n < 1:
        raise ValueError(f"`--period-n` must be >= 1, got {args.period_n}")
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    config = ModelConfig(stiffness_model=args.stiffness, data_set=args.data_set, damping_ratio=args.damping_ratio,
                         half_backlash=args.half_backlash, reference_torque=args.torque)
    model = Model(config, torque=args.torque)
    pmap = PeriodMap(model)
    # The continuation runs on the model's own axis; an --omega-n override relabels it (in and out).
    omega_n = model.gear.omega_n if args.omega_n is None else float(args.omega_n)
    if not (np.isfinite(omega_n) and omega_n > 0):
        raise ValueError(f"`--omega-n` must be finite and > 0 rad/s, got {args.omega_n!r}")
    to_model = omega_n / model.gear.omega_n
    own = argparse.Namespace(**{**vars(args), "omega_start": args.omega_start * to_model,
                                "omega_end": args.omega_end * to_model})
    branches = [_relabel(b, 1.0 / to_model) for b in compute_branches(pmap, model, own)]
    arrays = {}
    for i, br in enumerate(branches):
        for key in ("ratio", "torque", "z", "multipliers", "stable"):
            arrays[f"branch{i}_{key}"] = getattr(br, key)
        arrays[f"branch{i}_period_n"] = np.array(br.period_n)
    sweep_r = sweep_p = None
    if args.sweep_points > 0 and args.torque_end is None:
        sweep_r = np.linspace(args.omega_start, args.omega_end, args.sweep_points)
        sweep_p = np.stack([run_at_speed(model, r * to_model, transient=300, record=32).poincare for r in sweep_r])
        arrays["sweep_ratio"], arrays["sweep_poincare"] = sweep_r, sweep_p
    _atomic_write(args.out / "branches.npz", lambda tmp: np.savez(open(tmp, "wb"), **arrays))
    cascade = _cascade_points(branches)
    meta = {"config": {k: getattr(config, k) for k in config.__dataclass_fields__}, "torque": args.torque,
            "omega_start": args.omega_start, "omega_end": args.omega_end, "torque_end": args.torque_end,
            "omega_n": omega_n, "omega_n_units": "rad/s", "model_omega_n": model.gear.omega_n,
            "parameter": branches[0].parameter, "period_n": args.period_n,
            "units": {"z": "(lambda/b, lambda_bar') [-], Eq. (10)", "ratio": "omega_m/omega_n [-]", "torque": "N m"},
            "branches": [{"period_n": b.period_n, "points": int(b.ratio.size), "stop_reason": b.stop_reason}
                         for b in branches],
            "bifurcations": [_bifurcation_record(x) for b in branches for x in b.bifurcations],
            "cascade_period_doublings": cascade, "feigenbaum_ratios": feigenbaum_ratios(cascade).tolist(),
            "seconds": time.time() - t0}
    _atomic_write(args.out / "continuation.json", lambda tmp: Path(tmp).write_text(json.dumps(meta, indent=2)))
    from harness.continuation.plots import branch_figure
    fig = branch_figure(branches, sweep_r, sweep_p, f"{args.stiffness} MS, T_m = {args.torque:g} N m")
    _atomic_write(args.out / "continuation.png", lambda tmp: fig.savefig(tmp, dpi=130, format="png"))
    for x in meta["bifurcations"]:
        print(f"{x['kind']:16s} period {x['period_n']:3d}  omega_m/omega_n = {x['ratio']:.9f}"
              f"  T_m = {x['torque']:.6f} N m")
    print(f"wrote {args.out} ({meta['seconds']:.1f} s)")
    return 0

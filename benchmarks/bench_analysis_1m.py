"""Every estimator of harness.analysis at 1 M samples: time, memory, and TISEAN 3.0.1 alongside.

Each estimator runs in a fresh child process (spawn). The child imports the
package, loads the numba kernels on a short series and builds the data; its
resident memory at that point is the *baseline*. The peak counter is then reset
(``/proc/self/clear_refs``, value 5) and the estimator runs; the report gives
the wall time and the peak above the baseline (what the estimator itself
allocated). TISEAN's program for the same task runs on the same data (a text
file) when it is on the PATH, timed by wall clock with its peak RSS from
``wait4``; TISEAN reads the whole file first, so its time includes parsing
10^6 lines (about 0.2 s).

RQA, which TISEAN lacks, runs against PyRQA (OpenCL) at ``--rqa-n`` points
(30,000 by default: its cost is O(N^2)), each in a fresh process with the
peak above its own baseline, when PyRQA and an OpenCL platform are installed.

The whole ``sbg analyze`` pipeline on the 1 M-sample file runs last, as a
command, with its peak RSS (GNU ``time``) and that of a bare ``python -c "import
harness.analysis"`` for comparison.

Usage (niced; about 20 minutes on 2 cores at a load of 1-3 with TISEAN on the PATH, 10 of
them TISEAN's false_nearest; docs/analysis.md says how to build TISEAN into /tmp)::

    PATH=/tmp/tisean/bin:$PATH nice -n 10 python benchmarks/bench_analysis_1m.py
    nice -n 10 python benchmarks/bench_analysis_1m.py --n 100000       # a quick look
    nice -n 10 python benchmarks/bench_analysis_1m.py --only none --rqa-n 0  # pipeline only

Data: Lorenz x, dt = 0.01, m = 3, delay 16 (first AMI minimum), Theiler window
100 samples.
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

DT, DIM, DELAY, THEILER = 0.01, 3, 16, 100
MI_BINS, MI_LAGS = 16, 100
FNN_MAX_DIM, FNN_RTOL = 5, 10.0
# TISEAN 3.0.1's false_nearest embeds a single column with delay 1 whatever -d says
# (source_c/false_nearest.c: vemb[i] = i when comp == 1): compared at delay 1
FNN_DELAY = 1
ROS_STEPS = 300
KANTZ_EPS, KANTZ_REFS, KANTZ_STEPS = 0.1, 20_000, 100
D2_DIMS, D2_PAIRS = range(1, 8), 1000
RQA_N, RQA_EPS = 30_000, 2.0  # RQA is O(N^2) in time: 1 M points would take about an hour
RQA_KEYS = ("RR", "DET", "L", "Lmax", "ENT_nats", "LAM", "TT", "Vmax")
TIME = "/usr/bin/time"  # GNU time, for the peak RSS of commands
FIT = (20, 80)  # steps of the divergence curves fitted for the comparison [samples]


def lorenz_x(n: int) -> np.ndarray:
    from harness.analysis import systems
    return systems.lorenz(n, dt=DT)[:, 0]


def _status_mb(key: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return float(line.split()[1]) / 1024.0
    raise RuntimeError(f"{key} not in /proc/self/status")


def _child(conn, name, n):
    task = TASKS[name]
    task(lorenz_x(3_000))  # load the numba cache (or compile): not measured
    x = lorenz_x(n)
    base = _status_mb("VmRSS")
    Path("/proc/self/clear_refs").write_text("5")  # peak RSS := current RSS
    t0 = time.perf_counter()
    value = task(x)
    seconds = time.perf_counter() - t0
    conn.send((value, seconds, base, _status_mb("VmHWM") - base))
    conn.close()


def measure(name: str, n: int):
    """(value, seconds, baseline MB, peak MB above the baseline) of TASKS[name]."""
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, name, n))
    proc.start()
    child.close()
    try:
        return parent.recv()
    except EOFError:
        raise RuntimeError(f"benchmark task {name} (N={n}) died") from None
    finally:
        proc.join()


# ---- ours: module-level so that spawned children can import them --------------------------

def ours_mutual(x):
    from harness.analysis import ami
    return ami(x, MI_LAGS, n_bins=MI_BINS).values


def ours_fnn(x, delay=FNN_DELAY):
    """Kennel's first criterion only (atol off), max norm: TISEAN's false_nearest."""
    from harness.analysis import Metric, fnn
    c = fnn(x, max_dim=FNN_MAX_DIM, delay=delay, theiler=THEILER, rtol=FNN_RTOL, atol=1e300,
            metric=Metric.MAX)
    return c.fraction


def ours_fnn_delay(x):
    """The same at the series' own delay (what ``sbg analyze`` runs)."""
    return ours_fnn(x, DELAY)


def ours_lyap_r(x):
    from harness.analysis import LinearRegion, embed, fit_linear_region, lle_rosenstein
    curve = lle_rosenstein(embed(x, DIM, DELAY), theiler=THEILER + 1, horizon=ROS_STEPS)
    return fit_linear_region(curve, LinearRegion(*FIT)).slope


def ours_lyap_k(x):
    from harness.analysis import LinearRegion, embed, fit_linear_region, lle_kantz
    curve = lle_kantz(embed(x, DIM, DELAY), eps=KANTZ_EPS, theiler=THEILER + 1,
                      horizon=KANTZ_STEPS, n_ref=KANTZ_REFS, rng=np.random.default_rng(0))
    return fit_linear_region(curve, LinearRegion(*FIT)).slope


def ours_d2(x):
    from harness.analysis import d2
    spread = float(np.std(x))
    est = d2(x, dims=D2_DIMS, delay=DELAY, theiler=THEILER, r_min=spread / 300, r_max=spread,
             min_pairs=D2_PAIRS, rng=np.random.default_rng(0))
    return est.value, est.r_low, est.r_high, tuple(est.dims[-3:])  # d2's n_top = 3


def ours_rqa(x):
    """Fixed threshold, max norm, theiler 0 = PyRQA's theiler_corrector=1 (the LOI is in RR and
    in vertical lines, never a diagonal line); ENT converted to nats as PyRQA gives it."""
    from harness.analysis import Metric, RecurrenceThreshold, embed, rqa
    r = rqa(embed(x, DIM, DELAY), RecurrenceThreshold(RQA_EPS), theiler=0, lmin=2,
            metric=Metric.MAX)
    return dict(zip(RQA_KEYS, (r.RR, r.DET, r.L, r.Lmax, r.ENT * np.log(2), r.LAM, r.TT,
                               r.Vmax)))


def pyrqa_rqa(x):
    """PyRQA (OpenCL; on this machine pocl's CPU device) with the same settings."""
    from pyrqa.analysis_type import Classic
    from pyrqa.computation import RQAComputation
    from pyrqa.metric import MaximumMetric
    from pyrqa.neighbourhood import FixedRadius
    from pyrqa.settings import Settings
    from pyrqa.time_series import TimeSeries
    settings = Settings(TimeSeries(x, embedding_dimension=DIM, time_delay=DELAY),
                        analysis_type=Classic, neighbourhood=FixedRadius(RQA_EPS),
                        similarity_measure=MaximumMetric, theiler_corrector=1)
    r = RQAComputation.create(settings, verbose=False).run()
    r.min_diagonal_line_length = r.min_vertical_line_length = 2
    return dict(zip(RQA_KEYS, (float(r.recurrence_rate), float(r.determinism),
                               float(r.average_diagonal_line), int(r.longest_diagonal_line),
                               float(r.entropy_diagonal_lines), float(r.laminarity),
                               float(r.trapping_time), int(r.longest_vertical_line))))


TASKS = {f.__name__: f for f in (ours_mutual, ours_fnn, ours_fnn_delay, ours_lyap_r,
                                 ours_lyap_k, ours_d2,
                                 ours_rqa, pyrqa_rqa)}


# ---- TISEAN 3.0.1, when its programs are on the PATH ---------------------------------------

def _tisean_args(name: str, data: Path, out: Path, interval: float) -> list:
    common = ["-V0", "-o", str(out), str(data)]
    if name == "mutual":
        return ["mutual", f"-b{MI_BINS}", f"-D{MI_LAGS}", *common]
    if name == "false_nearest":
        return ["false_nearest", "-m1", f"-M1,{FNN_MAX_DIM}", f"-d{FNN_DELAY}", f"-f{FNN_RTOL}",
                f"-t{THEILER}", *common]
    if name == "lyap_r":
        return ["lyap_r", f"-m{DIM}", f"-d{DELAY}", f"-t{THEILER}", f"-s{ROS_STEPS}", *common]
    if name == "lyap_k":
        return ["lyap_k", f"-m{DIM}", f"-M{DIM}", f"-d{DELAY}", f"-t{THEILER}",
                f"-r{KANTZ_EPS}", f"-R{KANTZ_EPS}", "-#1", f"-n{KANTZ_REFS}",
                f"-s{KANTZ_STEPS}", *common]
    if name == "d2":
        return ["d2", f"-d{DELAY}", f"-M1,{max(D2_DIMS)}", f"-t{THEILER}",
                f"-N{D2_PAIRS}", "-V0", "-o", str(out), str(data)]
    raise KeyError(name)


def peak_of(args: list, cwd=None):
    """(seconds, peak RSS MB, exit status) of a command, measured by GNU time.

    ``wait4`` on a child of this (large) process would count the forked copy
    before ``exec`` in the child's peak; GNU time forks from a small process.
    """
    with tempfile.NamedTemporaryFile("r", suffix=".time") as rec:
        t0 = time.perf_counter()
        status = subprocess.call([TIME, "-f", "%M", "-o", rec.name, *args], cwd=cwd,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        seconds = time.perf_counter() - t0
        kb = float(Path(rec.name).read_text().split()[-1])
    return seconds, kb / 1024.0, status


def run_tisean(name: str, data: Path, interval: float):
    """(output path, seconds, peak MB) of one TISEAN program."""
    out = data.with_suffix(f".{name}")
    seconds, mb, status = peak_of(_tisean_args(name, data, out, interval))
    if status != 0:
        raise RuntimeError(f"TISEAN {name} failed (status {status})")
    return out, seconds, mb


def _slope(path: Path) -> float:
    a = np.loadtxt(path)
    k, y = a[:, 0], a[:, 1]
    sel = (k >= FIT[0]) & (k < FIT[1])
    return float(np.polyfit(k[sel], y[sel], 1)[0])


def tisean_value(name: str, out: Path):
    """TISEAN's number for the comparison (same quantity as ours)."""
    if name == "mutual":
        return np.loadtxt(out, comments="#")[:, 1]
    if name == "false_nearest":
        return np.loadtxt(out)[:, 1]
    if name in ("lyap_r", "lyap_k"):
        text = [ln for ln in out.read_text().splitlines() if ln and not ln.startswith("#")]
        return _slope_from_lines(text)
    if name == "d2":
        return _tisean_slopes(Path(str(out) + ".d2"))
    raise KeyError(name)


def _slope_from_lines(lines) -> float:
    a = np.array([[float(v) for v in ln.split()[:2]] for ln in lines])
    sel = (a[:, 0] >= FIT[0]) & (a[:, 0] < FIT[1])
    return float(np.polyfit(a[sel, 0], a[sel, 1], 1)[0])


def _tisean_slopes(path: Path) -> dict:
    """TISEAN d2's local slopes: {m: (radii, slopes)} from its .d2 file (one block per m)."""
    blocks, m = {}, None
    for ln in path.read_text().splitlines():
        if ln.startswith("#dim="):
            m = int(ln.split("=")[1])
            blocks[m] = []
        elif ln.strip() and not ln.startswith("#") and m is not None:
            blocks[m].append([float(v) for v in ln.split()[:2]])
    return {k: np.array(v).T for k, v in blocks.items() if v}


def _tisean_d2_over(slopes: dict, r_low: float, r_high: float, dims) -> str:
    """Mean ± sd of TISEAN's local slopes over our plateau's radii and dimensions."""
    vals = np.concatenate([s[(r >= r_low) & (r <= r_high)]
                           for m, (r, s) in slopes.items() if m in dims])
    return f"{np.mean(vals):.3f} ± {np.std(vals):.3f} ({vals.size} slopes)"


PAIRS = [("mutual", "ours_mutual"), ("false_nearest", "ours_fnn"), ("lyap_r", "ours_lyap_r"),
         ("lyap_k", "ours_lyap_k"), ("d2", "ours_d2")]


def agreement(name, ours, theirs) -> str:
    if name == "mutual":
        return f"max |dI| {np.max(np.abs(np.asarray(ours) - theirs)):.2e} nats"
    if name == "false_nearest":
        return (f"fractions (delay {FNN_DELAY}) ours {np.round(ours, 6).tolist()} "
                f"TISEAN {np.round(theirs, 6).tolist()}")
    if name == "d2":
        value, r_low, r_high, dims = ours
        return (f"D2 ours {value:.3f} over r {r_low:.3g}-{r_high:.3g}, m {dims[0]}-{dims[-1]}; "
                f"TISEAN's local slopes there {_tisean_d2_over(theirs, r_low, r_high, dims)}")
    return f"slope over steps {FIT[0]}-{FIT[1]}: ours {ours:.5f}, TISEAN {theirs:.5f} per sample"


def have_pyrqa() -> bool:
    """PyRQA importable and an OpenCL platform present (checked in a child process)."""
    probe = "import pyopencl, pyrqa; assert pyopencl.get_platforms()"
    return subprocess.call([sys.executable, "-c", probe], stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL) == 0


def rqa_row(n: int) -> None:
    """Ours against PyRQA at n points (each in a fresh process, warmed up on 3,000 points)."""
    ours, s, base, above = measure("ours_rqa", n)
    line = f"{'RQA N=' + format(n, ','):<14}{s:9.2f}{above:15.1f}{base:9.0f}"
    if not have_pyrqa():
        print(f"{line}    (PyRQA or an OpenCL platform missing) value {ours}")
        return
    theirs, ps, _, pmb = measure("pyrqa_rqa", n)
    print(f"{line}{ps:10.2f}{pmb:11.1f}{ps / s:9.1f}x   (peer: PyRQA, MB above its base)")
    rel = {k: abs(ours[k] - theirs[k]) / max(abs(theirs[k]), 1e-300) for k in RQA_KEYS}
    worst = max(rel, key=rel.get)
    print(f"    max relative difference over {', '.join(RQA_KEYS)}: {rel[worst]:.1e} ({worst}); "
          f"ours RR {ours['RR']:.5f} DET {ours['DET']:.5f} L {ours['L']:.3f}")


ANALYZE_ALONE = ("import argparse, sys; from sbg import analyze as cli; "
                 "p = argparse.ArgumentParser(); cli.add_parser(p.add_subparsers()); "
                 "a = p.parse_args(); sys.exit(a.func(a))")


FIRST_CALL = ("import numpy as np; from harness.analysis import ami; "
              "ami(np.sin(0.1 * np.arange(3000.0)), 10)")  # numba's target context, one cached kernel


def whole_pipeline(n: int, workdir: Path) -> None:
    """Peak RSS of `sbg analyze` on the 1 M-sample file, of the analysis CLI alone, of the bare
    import of harness.analysis and of that import with numba's compiler context loaded (the
    floor every compiled estimator stands on)."""
    data = workdir / "lorenz_x.npy"
    np.save(data, lorenz_x(n))
    python = sys.executable
    for label, args in (("python -c 'import harness.analysis'",
                         [python, "-c", "import harness.analysis"]),
                        ("the same + numba's compiler (one call)", [python, "-c", FIRST_CALL]),
                        ("analyze FILE (sbg.analyze alone)",
                         [python, "-c", ANALYZE_ALONE, "analyze", str(data)]),
                        ("sbg analyze FILE", [python, "-m", "sbg.cli", "analyze", str(data)])):
        seconds, mb, status = peak_of(args, cwd=ROOT)
        print(f"{label:<40} {seconds:8.1f} s  peak RSS {mb:6.0f} MB  (exit {status})")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=int, default=1_000_000, help="samples (default 1,000,000)")
    p.add_argument("--only", help="comma-separated TISEAN program names to run ('rqa' for RQA)")
    p.add_argument("--no-pipeline", action="store_true", help="skip the whole sbg analyze run")
    p.add_argument("--rqa-n", type=int, default=RQA_N,
                   help=f"points for RQA against PyRQA (default {RQA_N:,}; 0 skips)")
    args = p.parse_args(argv)
    if not Path(TIME).exists():
        raise SystemExit(f"{TIME} (GNU time) is needed to measure commands' peak memory")
    have_tisean = all(shutil.which(t) for t, _ in PAIRS)
    print(f"Lorenz x, N = {args.n}, dt = {DT}, m = {DIM}, delay {DELAY}, Theiler {THEILER}; "
          f"TISEAN on PATH: {'yes' if have_tisean else 'no (ours only)'}")
    print(f"{'task':<14}{'ours s':>9}{'MB above base':>15}{'base MB':>9}"
          f"{'TISEAN s':>10}{'TISEAN MB':>11}{'speed-up':>10}")
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "lorenz_x.dat"
        x = lorenz_x(args.n)
        np.savetxt(data, x, fmt="%.10g")
        interval = float(np.ptp(x))
        pairs = [pr for pr in PAIRS if args.only is None or pr[0] in args.only.split(",")]
        for tisean, ours in pairs:
            value, s, base, above = measure(ours, args.n)
            line = f"{tisean:<14}{s:9.2f}{above:15.1f}{base:9.0f}"
            if have_tisean:
                out, ts, tmb = run_tisean(tisean, data, interval)
                print(f"{line}{ts:10.2f}{tmb:11.1f}{ts / s:9.1f}x")
                print(f"    {agreement(tisean, value, tisean_value(tisean, out))}")
            else:
                print(f"{line}    value {value}")
            if ours == "ours_fnn":
                value, s, base, above = measure("ours_fnn_delay", args.n)
                print(f"{'  (delay ' + str(DELAY) + ')':<14}{s:9.2f}{above:15.1f}{base:9.0f}"
                      f"    ours only: fractions {np.round(value, 4).tolist()}")
        if args.rqa_n and (args.only is None or "rqa" in args.only.split(",")):
            rqa_row(args.rqa_n)
        if not args.no_pipeline:
            whole_pipeline(args.n, Path(tmp))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

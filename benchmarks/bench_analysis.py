"""Benchmark harness.analysis against nolds (lyap_r, corr_dim) and pyunicorn (RQA).

Every measurement runs in a fresh child process (spawn), which reports its
wall time and its own peak resident memory, so the numbers include each
tool's allocations (numba and numpy alike) and nothing of the others. Ours and
the peers see the same data. Peers that are not installed are skipped with a
message. Usage:

    python benchmarks/bench_analysis.py            # N = 30,000 for peers, 1.76 M ours
    python benchmarks/bench_analysis.py --quick    # N = 3,000 for peers, 200,000 ours

Peers that build dense N x N matrices are run only if their estimated memory
fits in 40 % of the available memory (the machine is shared); otherwise the
largest N that fits is used and said so.
"""
from __future__ import annotations

import argparse
import importlib.util
import multiprocessing as mp
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

DT = 0.01
DIM, DELAY = 3, 16  # Lorenz x: first AMI minimum 16 samples, FNN (10 %) m = 3
LLE_TSEP, LLE_LEN = 100, 120  # nolds min_tsep / trajectory_len
RQA_EPS = 2.0
PAPER_SAMPLES = 1_762_112
MEMORY_SHARE = 0.4  # the machine is shared: a peer may take at most 40 % of what is free


def lorenz_x(n: int) -> np.ndarray:
    from harness.analysis import systems
    return systems.lorenz(n, dt=DT)[:, 0]


def _child(conn, name, n):
    task = TASKS[name]
    if name.startswith("ours"):
        task(lorenz_x(2_000 + (DIM - 1) * DELAY))  # load the numba cache / compile: not timed
    x = lorenz_x(n + (DIM - 1) * DELAY)
    t0 = time.perf_counter()
    value = task(x)
    conn.send((value, time.perf_counter() - t0,
               resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0))
    conn.close()


def measure(name: str, n: int):
    """(value, seconds, peak MB) of TASKS[name] on n + (m-1) delay samples, fresh process.

    Only the analysis call is timed (not data generation, imports or, for ours,
    numba's one-off compilation / cache load); peak MB is the child's own.
    """
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, name, n))
    proc.start()
    child.close()  # so that a dead child gives EOFError instead of a hang
    try:
        out = parent.recv()
    except EOFError:
        raise RuntimeError(f"benchmark task {name} (N={n}) died") from None
    finally:
        proc.join()
    return out


# ---- tasks: f(x) on the same series (module-level so spawned children can import them) ---

def ours_lyap(x):
    from harness.analysis import LinearRegion, embed, fit_lyapunov, lle_rosenstein
    curve = lle_rosenstein(embed(x, DIM, DELAY), theiler=LLE_TSEP + 1, horizon=LLE_LEN - 1)
    return fit_lyapunov(curve, LinearRegion(0, LLE_LEN)).per_sample


def nolds_lyap(x):
    import nolds
    return nolds.lyap_r(x, emb_dim=DIM, lag=DELAY, min_tsep=LLE_TSEP,
                        trajectory_len=LLE_LEN, fit="poly")


def _radii():
    return 0.5 * 10 ** (np.arange(11) / 10)


def ours_corr(x):
    from harness.analysis import Metric, correlation_sum, embed
    r = _radii()
    pts = embed(x, DIM, DELAY)
    cs = correlation_sum(pts, r_min=r[0], r_max=r[-1], theiler=0, metric=Metric.EUCLIDEAN)
    # nolds counts the n self-pairs too: C_nolds = C + 1/(n - 1)
    return np.polyfit(np.log(r), np.log(cs.values + 1.0 / (pts.shape[0] - 1)), 1)[0]


def nolds_corr(x):
    import nolds
    return nolds.corr_dim(x, emb_dim=DIM, lag=DELAY, rvals=_radii(), fit="poly")


RQA_KEYS = ("RR", "DET", "L", "Lmax", "ENT_nats", "LAM", "TT", "Vmax")


def ours_rqa(x):
    from harness.analysis import Metric, RecurrenceThreshold, embed, rqa
    pts = embed(x, DIM, DELAY)
    r = rqa(pts, RecurrenceThreshold(RQA_EPS), theiler=0, lmin=2, metric=Metric.MAX)
    return dict(zip(RQA_KEYS, (r.RR, r.DET, r.L, r.Lmax, r.ENT * np.log(2), r.LAM, r.TT,
                               r.Vmax)))


def ours_rqa_theiler1(x):
    from harness.analysis import RecurrenceThreshold, embed, rqa
    pts = embed(x, DIM, DELAY)
    return rqa(pts, RecurrenceThreshold(RQA_EPS), theiler=1, lmin=2).DET


def ours_rqa_rate(x):
    from harness.analysis import FixedRecurrenceRate, embed, rqa
    pts = embed(x, DIM, DELAY)
    return rqa(pts, FixedRecurrenceRate(0.05), theiler=1, lmin=2).DET


def pyunicorn_rqa(x):
    from pyunicorn.timeseries import RecurrencePlot
    rp = RecurrencePlot(x, dim=DIM, tau=DELAY, metric="supremum", threshold=RQA_EPS,
                        silence_level=2)
    return dict(zip(RQA_KEYS, (rp.recurrence_rate(), rp.determinism(l_min=2),
                               rp.average_diaglength(l_min=2), rp.max_diaglength(),
                               rp.diag_entropy(l_min=2), rp.laminarity(v_min=2),
                               rp.trapping_time(v_min=2), rp.max_vertlength())))


def ours_paper_scale(x):
    from harness.analysis import AutoRegion, d2, embed, fit_lyapunov, fnn, lle_rosenstein
    rng = np.random.default_rng(0)
    times = {}
    t = time.perf_counter()
    curve = lle_rosenstein(embed(x, DIM, DELAY), theiler=LLE_TSEP, horizon=300)
    lle = fit_lyapunov(curve, AutoRegion(), dt=DT).per_second
    times["lle_rosenstein_all_refs"] = time.perf_counter() - t
    t = time.perf_counter()
    est = d2(x, dims=range(3, 7), delay=DELAY, theiler=LLE_TSEP, r_min=0.05, r_max=5.0,
             n_ref=5000, rng=rng)
    times["d2_m3..6_5000refs"] = time.perf_counter() - t
    t = time.perf_counter()
    fn = fnn(x, max_dim=7, delay=DELAY, theiler=DELAY, n_ref=200_000, rng=rng)
    times["fnn_m1..7_200000refs"] = time.perf_counter() - t
    return {"lle_per_time_unit": lle, "d2": est.value, "d2_unc": est.uncertainty,
            "fnn": np.round(fn.fraction, 4).tolist(), "seconds": times}


TASKS = {f.__name__: f for f in (ours_lyap, nolds_lyap, ours_corr, nolds_corr, ours_rqa,
                                 ours_rqa_theiler1, ours_rqa_rate, pyunicorn_rqa,
                                 ours_paper_scale)}


# ---- driver -------------------------------------------------------------------------------

def available_mb() -> float:
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemAvailable"):
            return float(line.split()[1]) / 1024.0
    return float("inf")


def fitting_n(n: int, bytes_per_entry: float) -> int:
    """Largest N <= n whose dense N x N footprint fits in MEMORY_SHARE of available memory."""
    limit = MEMORY_SHARE * available_mb() * 2 ** 20
    fit = int(np.sqrt(limit / bytes_per_entry))
    return min(n, fit)


def compare(label, peer_mod, ours, peer, n, dense_bytes):
    if importlib.util.find_spec(peer_mod) is None:
        print(f"{label}: {peer_mod} not installed, peer skipped")
        v, s, mb = measure(ours, n)
        print(f"  ours  N={n}: {s:8.2f} s {mb:8.0f} MB  value {v}")
        return
    n_peer = fitting_n(n, dense_bytes)
    if n_peer < n:
        print(f"{label}: {peer_mod} needs ~{dense_bytes * n * n / 2**30:.1f} GB at N={n}; "
              f"running both at N={n_peer}")
    v1, s1, m1 = measure(ours, n_peer)
    v2, s2, m2 = measure(peer, n_peer)
    print(f"{label} (N={n_peer}):")
    print(f"  ours     {s1:8.2f} s {m1:8.0f} MB  {v1}")
    print(f"  {peer_mod:<8} {s2:8.2f} s {m2:8.0f} MB  {v2}")
    print(f"  speed-up {s2 / s1:6.1f}x, memory ratio {m2 / m1:6.1f}x, agreement: "
          f"{agreement(v1, v2)}")


def agreement(a, b) -> str:
    if isinstance(a, dict):
        worst = max(abs(a[k] - b[k]) / max(abs(b[k]), 1e-300) for k in a)
        return f"max relative difference {worst:.2e} over {', '.join(a)}"
    return f"relative difference {abs(a - b) / abs(b):.2e}"


def rqa_timings(args) -> int:
    """Ours-only RQA at N = 30,000 and 100,000 (no peer fits in memory there)."""
    for n in ((30_000,) if args.quick else (30_000, 100_000)):
        v, s, mb = measure("ours_rqa", n)
        print(f"RQA ours only, fixed eps {RQA_EPS}, max norm, theiler 0 (serial), N={n}: "
              f"{s:.2f} s, {mb:.0f} MB "
              f"(RR {v['RR']:.4f}, DET {v['DET']:.4f})")
        v, s, mb = measure("ours_rqa_theiler1", n)
        print(f"RQA ours only, fixed eps {RQA_EPS}, Euclidean, theiler 1 (parallel bands), "
              f"N={n}: {s:.2f} s, {mb:.0f} MB (DET {v:.4f})")
        v, s, mb = measure("ours_rqa_rate", n)
        print(f"RQA ours only, fixed RR 0.05, Euclidean, N={n}: {s:.2f} s, {mb:.0f} MB "
              f"(DET {v:.4f})")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="short run (small N)")
    p.add_argument("--rqa-only", action="store_true", help="only the ours-only RQA timings")
    args = p.parse_args(argv)
    n_peer = 3_000 if args.quick else 30_000
    n_big = 200_000 if args.quick else PAPER_SAMPLES
    print(f"Lorenz x, dt={DT}, m={DIM}, delay={DELAY}; peers: nolds 0.6.2, pyunicorn")
    if args.rqa_only:
        return rqa_timings(args)
    compare("LLE (Rosenstein vs nolds.lyap_r)", "nolds", "ours_lyap", "nolds_lyap", n_peer, 24.0)
    compare("correlation sum slope (vs nolds.corr_dim)", "nolds", "ours_corr", "nolds_corr",
            n_peer, 10.0)
    compare("RQA, fixed eps, max norm (vs pyunicorn)", "pyunicorn", "ours_rqa", "pyunicorn_rqa",
            n_peer, 9.5)
    rqa_timings(args)
    v, s, mb = measure("ours_paper_scale", n_big)
    print(f"ours at N={n_big} (no peer can run here): {s:.1f} s total, peak {mb:.0f} MB")
    print(f"  {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

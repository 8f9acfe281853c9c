"""The ``sbg analyze`` pipeline: automatic embedding, then each estimator on its own.

:func:`analyse` chooses the delay (:func:`~harness.analysis.embedding.choose_delay`,
maps as well as flows) and the dimension
(:func:`~harness.analysis.dimension.choose_dimension`), then runs every
requested estimator (``ESTIMATORS``) independently: one that cannot run on the
series is reported as skipped with its reason, one that runs but finds no
exponent (a periodic orbit) reports that as its result, and the others are
unaffected. Arrays in, a JSON-ready dictionary out; no printing, no files.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .correlation import NoPlateauError, d2
from .dimension import choose_dimension, fnn
from .embedding import KINDS, choose_delay, embed
from .flows import compare_exponents, sampling_scale, section, split_plateaus
from ._memory import release_free_memory
from .lyapunov import MIN_DIVERGENCE_RISE, divergence_rise, diverges, fit_lyapunov, lle_rosenstein
from .options import AutoRegion, FixedRecurrenceRate, Metric, RecurrenceThreshold
from .periodicity import ROUNDOFF_ULPS
from .rqa_measures import rqa
from .surrogates import Statistic, surrogate_test
from .zero_one import MIN_SAMPLES as ZERO_ONE_MIN_SAMPLES
from .zero_one import zero_one_test

ESTIMATORS = ("lle", "d2", "rqa", "zero_one")
MIN_SAMPLES = 200
MAX_FNN_DIM = 10
MIN_FLOW_DIM = 3
MAX_FNN_REFERENCES = 20_000
MAX_LLE_REFERENCES = 200_000
D2_REFERENCES = 5_000
D2_MIN_PAIRS = 1_000_000  # a radius with this many pairs needs no more references
ZERO_ONE_SAMPLES = 5_000
SURROGATE_SAMPLES = 8_192  # the last 2^13 samples (an FFT-friendly length) are tested
NO_DIVERGENCE = "no divergence (periodic or quasi-periodic)"


@dataclass(frozen=True)
class Settings:
    """What ``sbg analyze`` was asked: ``None`` means choose automatically.

    dim, delay [samples], theiler [samples] (default dim * delay); kind
    "auto" | "map" | "flow"; lmin; metric; threshold (a RecurrenceThreshold or
    FixedRecurrenceRate); rqa_points (the last N embedded points); dt [s] and
    samples_per_mesh_period for the units of the exponent; seed for reference
    subsampling; estimators, the names from ESTIMATORS to run; surrogates, the
    number of iAAFT surrogates of the nonlinearity test (0: no test).
    """

    dim: int | None = None
    delay: int | None = None
    theiler: int | None = None
    kind: str = "auto"
    lmin: int = 2
    metric: Metric = Metric.EUCLIDEAN
    threshold: RecurrenceThreshold | FixedRecurrenceRate = FixedRecurrenceRate(0.05)
    rqa_points: int = 30_000
    dt: float | None = None
    samples_per_mesh_period: float | None = None
    seed: int = 0
    estimators: tuple = ESTIMATORS
    surrogates: int = 0

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"`kind` must be one of {', '.join(KINDS)}, got {self.kind!r}.")
        unknown = [e for e in self.estimators if e not in ESTIMATORS]
        if unknown:
            raise ValueError(f"unknown estimator '{unknown[0]}': choose from "
                             f"{', '.join(ESTIMATORS)}.")


@dataclass(frozen=True)
class Embedding:
    """The delay embedding every estimator shares, and why each number was chosen."""

    delay: int
    dim: int
    theiler: int
    kind: str
    delay_reason: str
    dim_reason: str
    points: np.ndarray
    ami: object = None
    fnn: object = None


class Skip(Exception):
    """An estimator cannot run on this series; the message says which quantity is short."""


def is_constant(x: np.ndarray) -> bool:
    """Constant to round-off: peak-to-peak within 1000 machine epsilons of max|x|."""
    return bool(np.ptp(x) <= ROUNDOFF_ULPS * np.finfo(float).eps * np.max(np.abs(x)))


def choose_embedding(x: np.ndarray, s: Settings, rng: np.random.Generator) -> Embedding:
    """Delay, dimension and Theiler window: given ones kept, the others chosen."""
    ami_curve = fnn_curve = None
    if is_constant(x):
        why = (f"the series is constant to round-off (peak-to-peak {np.ptp(x):.3g}): "
               "a fixed point")
        delay, kind, delay_reason = s.delay or 1, None, why
        dim, dim_reason = s.dim or 1, why
    else:
        if s.delay is None:
            choice = choose_delay(x, s.kind)
            delay, kind, delay_reason, ami_curve = (choice.delay, choice.kind, choice.reason,
                                                    choice.ami)
        else:
            delay, kind, delay_reason = s.delay, None if s.kind == "auto" else s.kind, "given"
        if s.dim is None:
            n_ref = x.shape[0] - MAX_FNN_DIM * delay
            if n_ref < 10:
                raise ValueError(f"embedding: FNN up to m = {MAX_FNN_DIM} at delay {delay} needs "
                                 f"more than {MAX_FNN_DIM * delay + 10} samples, got "
                                 f"{x.shape[0]}; give the dimension.")
            fnn_curve = fnn(x, max_dim=MAX_FNN_DIM, delay=delay, theiler=delay,
                            n_ref=min(MAX_FNN_REFERENCES, n_ref), rng=rng)
            dim, dim_reason = choose_dimension(fnn_curve)
            if dim < MIN_FLOW_DIM and (kind == "flow" or (s.samples_per_mesh_period or 0) >= 2):
                dim, dim_reason = MIN_FLOW_DIM, (
                    f"{dim_reason}; raised to {MIN_FLOW_DIM}: a flow is chaotic only in three "
                    "or more dimensions (Poincaré-Bendixson) and its attractor, of dimension "
                    "above 2, has no one-to-one image in two")
        else:
            dim, dim_reason = s.dim, "given"
    if x.shape[0] - (dim - 1) * delay < 3:
        raise ValueError(f"embedding: dim {dim} at delay {delay} needs more than "
                         f"{(dim - 1) * delay + 2} samples, got {x.shape[0]}.")
    theiler = dim * delay if s.theiler is None else s.theiler
    return Embedding(delay, dim, theiler, kind, delay_reason, dim_reason, embed(x, dim, delay),
                     ami_curve, fnn_curve)


def run_lle(x, emb: Embedding, s: Settings, rng):
    """Rosenstein divergence curve, horizon about ten mean periods; its fit or 'no divergence'."""
    n = emb.points.shape[0]
    horizon = int(min(max(20, 40 * emb.delay), n // 10))
    if n < 20 or n - horizon <= emb.theiler + 1:
        raise Skip(f"lle needs at least 20 embedded points and more than horizon + Theiler "
                   f"window + 1 = {horizon + emb.theiler + 1}, got {n}")
    curve = lle_rosenstein(emb.points, theiler=emb.theiler, horizon=horizon, metric=s.metric,
                           n_ref=min(MAX_LLE_REFERENCES, n - horizon), rng=rng)
    rise = divergence_rise(curve)
    base = {"horizon": horizon, "rise": rise}
    if not diverges(curve):
        return {"result": NO_DIVERGENCE, **base,
                "why": f"close pairs separate by a factor {np.exp(rise):.3g} < "
                       f"{np.exp(MIN_DIVERGENCE_RISE):.0f} over {horizon} samples"}, (curve, None)
    est = fit_lyapunov(curve, AutoRegion(), dt=s.dt,
                       samples_per_mesh_period=s.samples_per_mesh_period)
    value, units = (est.per_second, "1/s") if s.dt is not None else (est.per_sample, "1/sample")
    entry = {"value": value, "units": units, "per_sample": est.per_sample,
             "per_mesh_period": None if np.isnan(est.per_mesh_period) else est.per_mesh_period,
             "stderr_per_sample": est.stderr_per_sample,
             "uncertainty_per_sample": est.uncertainty_per_sample,
             "fit_region": [est.fit.region.start, est.fit.region.stop], **base}
    if s.samples_per_mesh_period and round(s.samples_per_mesh_period) >= 2:
        entry["section"] = section_lle(x, est, s, rng)
    return entry, (curve, est)


def section_lle(x, dense, s: Settings, rng) -> dict:
    """The exponent of the stroboscopic section, per period, and its agreement with the trace's."""
    per = int(round(s.samples_per_mesh_period))
    sec = section(x, per)
    if sec.shape[0] < MIN_SAMPLES:
        return {"skipped": f"the section has {sec.shape[0]} samples (one per period of "
                           f"{per} samples), fewer than {MIN_SAMPLES}"}
    sub = Settings(kind="map", metric=s.metric, samples_per_mesh_period=1.0, seed=s.seed,
                   estimators=("lle",))
    try:
        emb = choose_embedding(sec, sub, rng)
        entry, (_, est) = run_lle(sec, emb, sub, rng)
    except (Skip, ValueError) as exc:
        return {"skipped": f"section: {exc}"}
    if est is None:
        return {**entry, "agreement": "the section shows no divergence: no comparison"}
    agreement = compare_exponents(dense.per_mesh_period, dense.uncertainty_per_sample * per,
                                  est.per_sample, est.uncertainty_per_sample)
    return {"per_mesh_period": est.per_sample, "uncertainty": est.uncertainty_per_sample,
            "n_samples": int(sec.shape[0]), "embedding_dimension": emb.dim,
            "fit_region": entry["fit_region"], "agree": agreement.agree,
            "agreement": agreement.why}


def run_d2(x, emb: Embedding, s: Settings, rng):
    """Grassberger-Procaccia D2 over m = dim-2..dim+2, radii std/300..std; or 'no plateau'."""
    if is_constant(x):
        raise Skip("d2 has no scaling region: the series is constant to round-off (a point)")
    dims = range(max(1, emb.dim - 2), emb.dim + 3)
    n_common = x.shape[0] - (max(dims) - 1) * emb.delay
    if n_common <= emb.theiler + 2:
        raise Skip(f"d2 at m up to {max(dims)} needs more than {emb.theiler + 2} points "
                   f"after the Theiler window, got {n_common}")
    spread = float(np.std(x))
    try:
        est = d2(x, dims=dims, delay=emb.delay, theiler=emb.theiler, r_min=spread / 300,
                 r_max=spread, n_ref=D2_REFERENCES, min_pairs=D2_MIN_PAIRS, rng=rng)
    except NoPlateauError as exc:
        return {"result": "no plateau of the local slopes (no scaling region over a decade): "
                          f"{exc}", "dims": list(dims)}, None
    entry = {"value": est.value, "uncertainty": est.uncertainty, "r_low": est.r_low,
             "r_high": est.r_high, "dims": list(est.dims)}
    if emb.kind == "flow" or (s.samples_per_mesh_period or 0) >= 2:
        entry.update(flow_plateaus(x, emb, est, s))
    return entry, est


def flow_plateaus(x, emb: Embedding, est, s: Settings) -> dict:
    """D2 of a dense flow: the plateaus above (the flow's) and below the sampling scale."""
    scale = sampling_scale(embed(x, max(est.dims), emb.delay), Metric.MAX)
    split = split_plateaus(est, scale)
    per = s.samples_per_mesh_period
    below = (f"below the sampling scale: the samples lie on {int(round(per))} stroboscopic "
             "sections, this is one section's dimension (the flow's minus one)" if per and per >= 2
             else "below the sampling scale: a sampling artefact for a forced flow (one "
                  "section's dimension), the flow's own for an autonomous one")
    plateaus = []
    for p, meaning in ((split.flow, "above the sampling scale: the flow's dimension"),
                       (split.sampling, below)):
        if p is not None:
            plateaus.append({"value": p.value, "uncertainty": p.uncertainty, "r_low": p.r_low,
                             "r_high": p.r_high, "meaning": meaning})
    out = {"sampling_scale": scale, "plateaus": plateaus}
    if split.flow is not None:
        out.update(value=split.flow.value, uncertainty=split.flow.uncertainty,
                   r_low=split.flow.r_low, r_high=split.flow.r_high)
    else:
        out["note"] = (f"no half-decade plateau above the sampling scale {scale:.3g}: the value "
                       "is the flattest decade anywhere, which may be a section's dimension")
    return out


def run_rqa(x, emb: Embedding, s: Settings, rng):
    """RQA of the last ``rqa_points`` embedded points at a fixed threshold or rate."""
    pts = emb.points[-s.rqa_points:]
    if isinstance(s.threshold, FixedRecurrenceRate) and is_constant(x):
        raise Skip(f"rqa cannot fix a recurrence rate of {s.threshold.rr}: the series is "
                   "constant to round-off, every pair recurs; give a threshold")
    if pts.shape[0] <= emb.theiler + 1:
        raise Skip(f"rqa needs more than {emb.theiler + 1} embedded points (Theiler window "
                   f"{emb.theiler}), got {pts.shape[0]}")
    res = rqa(pts, s.threshold, theiler=emb.theiler, lmin=s.lmin, metric=s.metric)
    return {"measures": res.measures(), "eps": res.eps, "n_points": res.n_points}, (pts, res)


def run_zero_one(x, emb: Embedding, s: Settings, rng):
    """0-1 test on one sample per mesh period (or per delay), the last 5000."""
    if s.samples_per_mesh_period:
        step, per = int(round(s.samples_per_mesh_period)), "mesh period"
    else:
        step, per = emb.delay, "delay"
    sub = x[::max(step, 1)][-ZERO_ONE_SAMPLES:]
    if sub.shape[0] < ZERO_ONE_MIN_SAMPLES:
        raise Skip(f"zero_one needs at least {ZERO_ONE_MIN_SAMPLES} samples after keeping every "
                   f"{step}th (one per {per}), got {sub.shape[0]}")
    return {"K": zero_one_test(sub).K, "n_samples": int(sub.shape[0]), "step": step}, None


RUNNERS = {"lle": run_lle, "d2": run_d2, "rqa": run_rqa, "zero_one": run_zero_one}


def run_surrogates(x, emb: Embedding, s: Settings, rng) -> dict:
    """Rank tests of the last SURROGATE_SAMPLES samples against ``s.surrogates`` iAAFT surrogates.

    Two statistics, each with its own significance: the nearest-neighbour
    prediction error (one-sided, 1/(n+1)) and the time-reversal asymmetry
    (two-sided, 2/(n+1)); the series is called nonlinear when either rejects,
    at a family-wise significance of at most the sum (Bonferroni).
    """
    seg = x[-SURROGATE_SAMPLES:]
    if is_constant(seg):
        raise Skip("surrogates: the series is constant to round-off")
    tests, alpha, worst = {}, 0.0, 0.0
    for stat in Statistic:
        t = surrogate_test(seg, rng=rng, n_surrogates=s.surrogates, statistic=stat,
                           dim=emb.dim, delay=emb.delay)
        tests[stat.value] = {"value": t.value, "surrogate_range": [float(t.surrogates.min()),
                                                                   float(t.surrogates.max())],
                             "rank": t.rank, "alpha": t.alpha, "rejected": t.rejected}
        alpha, worst = alpha + t.alpha, max(worst, t.spectrum_error)
    rejected = [k for k, v in tests.items() if v["rejected"]]
    verdict = (f"nonlinear: {' and '.join(rejected)} reject the linear Gaussian null"
               if rejected else "consistent with a linear Gaussian process seen through a "
                                "static nonlinearity (no statistic rejects)")
    return {"n_surrogates": s.surrogates, "n_samples": int(seg.shape[0]), "tests": tests,
            "significance": alpha, "spectrum_error": worst, "verdict": verdict}


def analyse(x: np.ndarray, s: Settings) -> tuple[dict, dict]:
    """Run the pipeline on a finite series; returns (JSON-ready report, details for figures).

    ``report[name]`` for each of ESTIMATORS is a dictionary of values, or
    ``{"result": ...}`` (ran, found no exponent or plateau), or
    ``{"skipped": reason}``; ``report["ran"]`` lists those that ran.
    """
    if x.shape[0] < MIN_SAMPLES:
        raise ValueError(f"the series has {x.shape[0]} sample{'s' * (x.shape[0] != 1)}; "
                         f"sbg analyze needs at least {MIN_SAMPLES}.")
    rng = np.random.default_rng(s.seed)
    report = {"n_samples": int(x.shape[0])}
    details = {}
    try:
        emb = choose_embedding(x, s, rng)
        release_free_memory()
    except ValueError as exc:
        report["embedding"] = {"skipped": str(exc)}
        emb = None
    else:
        report.update({"kind": emb.kind, "delay": emb.delay, "delay_choice": emb.delay_reason,
                       "embedding_dimension": emb.dim, "dimension_choice": emb.dim_reason,
                       "theiler": emb.theiler, "metric": s.metric.value})
        details.update(ami=emb.ami, fnn=emb.fnn, delay=emb.delay, metric=s.metric)
    ran = []
    for name in ESTIMATORS:
        if name not in s.estimators:
            report[name] = {"skipped": "not requested"}
            continue
        if emb is None:
            report[name] = {"skipped": f"no embedding ({report['embedding']['skipped']})"}
            continue
        try:
            report[name], details[name] = RUNNERS[name](x, emb, s, rng)
        except (Skip, ValueError) as exc:
            text = str(exc)
            report[name] = {"skipped": text if text.startswith(name) else f"{name}: {text}"}
        else:
            ran.append(name)
        finally:
            release_free_memory()  # what one estimator freed is not kept for the next
    report["ran"] = ran
    if s.surrogates > 0:
        try:
            if emb is None:
                raise Skip(f"surrogates: no embedding ({report['embedding']['skipped']})")
            report["surrogates"] = run_surrogates(x, emb, s, rng)
        except (Skip, ValueError) as exc:
            report["surrogates"] = {"skipped": str(exc)}
    return report, details

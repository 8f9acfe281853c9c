"""Speed sweeps with continuation (Sec. 4: forward and backward simulation).

One backend instance per sweep. At each speed point the speed input is set,
``transient`` mesh periods are integrated in one step and ``record`` periods
one step each; the state (DTE, its rate and the mesh phase) carries over to
the next point. Every point is a whole number of mesh periods, so the mesh
phase at the Poincaré samples is the same at every point of a sweep: the
samples are a stroboscopic section at a fixed phase (0 from a static start).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from sbg_fmi.errors import FmuError

from . import classify as classify_mod
from .backend import open_backend
from .spec import ModelSpec, PeriodSample, mesh_period

DIRECTIONS = ("forward", "backward")
POINCARE_COLUMNS = ("dte_bar", "dte_bar_rate", "mesh_phase", "dmt")
POINCARE_UNITS = ("1", "1", "rad", "N.m")
CLASSIFY_COLUMNS = (0, 1)
"""Poincaré columns given to the classifier: (lambda_bar, lambda_bar')."""
UNBOUNDED_DTE_BAR = 1e3
"""A point whose |lambda/b| exceeds this (5 cm at b = 50 um) is recorded with regime
``"unbounded"``: a linear-spring mesh in double-sided contact can grow without limit
under parametric excitation (average MS, backside contact; e.g. 179.04 N m backward at
omega_m/omega_n = 1.535, x64 per 100 mesh periods at any resolution), which is the
model's behaviour, not a steady state to classify. The point stops there (its samples
are NaN) and the next point restarts from the static equilibrium: nothing continues
from a diverged state."""
TRANSIENT_CHUNK = 100
"""Mesh periods per transient step, so that divergence is caught long before overflow."""


@dataclass(frozen=True)
class SweepSpec:
    """One sweep: model, direction and grid of ``omega_m / omega_n``.

    The grid is ``omega_min + k step`` (k = 0..K, rounded to 12 decimals),
    ascending for ``"forward"`` and descending for ``"backward"``.
    ``transient`` and ``record`` are mesh periods per point (paper: 1000 transient).
    """

    model: ModelSpec
    direction: str = "backward"
    omega_min: float = 0.1
    omega_max: float = 3.5
    step: float = 0.005
    transient: int = 1000
    record: int = 200

    def __post_init__(self):
        if self.direction not in DIRECTIONS:
            raise ValueError(f"`direction` must be one of {DIRECTIONS}, got {self.direction!r}")
        if not (0.0 < self.omega_min <= self.omega_max and math.isfinite(self.omega_max)):
            raise ValueError(f"need 0 < `omega_min` <= `omega_max`, got {self.omega_min!r}, {self.omega_max!r}")
        if not self.step > 0.0:
            raise ValueError(f"`step` must be > 0, got {self.step!r}")
        if self.transient < 0 or self.record < 3:
            raise ValueError("`transient` must be >= 0 and `record` >= 3 mesh periods")

    def ratios(self) -> np.ndarray:
        n = int(math.floor((self.omega_max - self.omega_min) / self.step + 1e-9)) + 1
        grid = np.round(self.omega_min + self.step * np.arange(n), 12)
        return grid if self.direction == "forward" else grid[::-1].copy()

    def as_dict(self) -> dict:
        d = asdict(self)
        d["model"] = self.model.as_dict()
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "SweepSpec":
        d = dict(d)
        return cls(model=ModelSpec(**d.pop("model")), **d)


@dataclass(frozen=True)
class PointResult:
    """Steady-state response at one speed (the columns of ``summary.csv``, plus samples).

    ``poincare`` is ``(record, 4)``: lambda_bar, lambda_bar', mesh phase [rad],
    DMT [N m] once per mesh period. ``state`` is the backend state after the
    point (traces continue from it).
    """

    omega_ratio: float
    rms_dte_bar: float
    min_dte_bar: float
    max_dte_bar: float
    period: int
    regime: str
    separation_fraction: float
    backside_fraction: float
    poincare: np.ndarray = field(repr=False)
    state: bytes = field(repr=False)


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: its spec, points in sweep order, and provenance.

    ``omega_n`` [rad/s] is the normalising frequency of the sweep's
    ``omega_m / omega_n`` axis (the backend's; NaN when not recorded).
    """

    spec: SweepSpec
    points: tuple
    backend: str
    classifier: str
    omega_n: float = math.nan

    def column(self, name: str) -> np.ndarray:
        return np.array([getattr(p, name) for p in self.points])


class SweepInterrupted(RuntimeError):
    """Raised by a ``stop`` callback to abandon a sweep (the checkpoint stays)."""


def _too_large(s) -> bool:
    return not max(-s.min, s.max) <= UNBOUNDED_DTE_BAR  # NaN counts as too large


def _unbounded_point(ratio: float, s, record: int, state: bytes) -> PointResult:
    return PointResult(float(ratio), float(s.rms), float(s.min), float(s.max), 0, "unbounded",
                       float(s.separation), float(s.backside),
                       np.full((record, len(POINCARE_COLUMNS)), np.nan), state)


def run_point(backend, ratio: float, transient: int, record: int, classify_fn=None,
              restart: bytes | None = None) -> PointResult:
    """Set the speed and integrate ``transient`` then ``record`` mesh periods.

    When ``|lambda/b|`` exceeds :data:`UNBOUNDED_DTE_BAR` (or the model refuses a
    step because its state overflowed) the point is ``"unbounded"``, the backend is
    reset to ``restart`` (a state from ``backend.get_state()``, e.g. the sweep's
    start) and that is the point's state.
    """
    backend.set_omega_ratio(ratio)
    h = mesh_period(backend.omega_n, ratio)

    def diverged(s):
        if restart is not None:
            backend.set_state(restart)
        return _unbounded_point(ratio, s, record, restart if restart is not None else backend.get_state())

    samples = np.empty((record, len(POINCARE_COLUMNS)))
    stats = np.empty((record, 5))
    try:
        for done in range(0, transient, TRANSIENT_CHUNK):
            s = backend.advance(min(TRANSIENT_CHUNK, transient - done) * h)
            if _too_large(s):
                return diverged(s)
        for k in range(record):
            s = backend.advance(h)
            if _too_large(s):
                return diverged(s)
            samples[k] = (s.dte_bar, s.dte_bar_rate, s.mesh_phase, s.dmt)
            stats[k] = (s.rms * s.rms, s.min, s.max, s.separation, s.backside)
    except FmuError as exc:
        if not exc.diverged:
            raise
        nan = float("nan")
        return diverged(PeriodSample(nan, nan, nan, nan, nan, nan, nan, nan, nan))
    period, regime = classify_mod.classify(samples[:, CLASSIFY_COLUMNS], classify_fn)
    return PointResult(float(ratio), float(math.sqrt(stats[:, 0].mean())), float(stats[:, 1].min()),
                       float(stats[:, 2].max()), period, regime, float(stats[:, 3].mean()),
                       float(stats[:, 4].mean()), samples, backend.get_state())


def run_sweep(spec: SweepSpec, checkpoint=None, progress=None, stop=None, classify_fn=None) -> SweepResult:
    """Run (or resume) a sweep.

    Parameters
    ----------
    spec : SweepSpec
    checkpoint : harness.checkpoint.Checkpoint, optional
        Where finished points and the state are saved after every point; a
        sweep with a checkpoint on disk resumes after its last finished point.
    progress : callable, optional
        ``progress(done, total, point)`` after each point (e.g. a tqdm update).
    stop : callable, optional
        ``stop(index, point)`` after each point; raising :class:`SweepInterrupted`
        abandons the sweep (used to test resumption).
    classify_fn : callable, optional
        Period classifier (default: :func:`harness.analysis.classify_period`).
    """
    ratios = spec.ratios()
    fn_name = getattr(classify_fn, "__qualname__", "custom") if classify_fn else classify_mod.CLASSIFIER_NAME
    points = list(checkpoint.load(spec)) if checkpoint is not None else []
    backend = open_backend(spec.model, float(ratios[len(points)] if len(points) < len(ratios) else ratios[0]))
    try:
        start = backend.get_state()  # static equilibrium: where a sweep restarts after an unbounded point
        if points:
            backend.set_state(points[-1].state)
        for i in range(len(points), len(ratios)):
            point = run_point(backend, float(ratios[i]), spec.transient, spec.record, classify_fn, restart=start)
            points.append(point)
            if checkpoint is not None:
                checkpoint.save(spec, points)
            if progress is not None:
                progress(i + 1, len(ratios), point)
            if stop is not None:
                stop(i, point)
        name, omega_n = backend.name, float(backend.omega_n)
    finally:
        backend.close()
    return SweepResult(spec, tuple(points), name, fn_name, omega_n)

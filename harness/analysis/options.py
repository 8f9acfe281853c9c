"""Small frozen option types shared by the estimators.

Options are values, not strings or ``**kwargs``: ``RecurrenceThreshold(0.1)``
and ``FixedRecurrenceRate(0.05)`` say which way the recurrence threshold is
chosen; ``Metric.MAX`` picks the norm; ``LinearRegion``/``AutoRegion`` say where
a divergence curve is fitted.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass


class Metric(enum.Enum):
    """Norm used for distances between (embedded) state vectors."""

    EUCLIDEAN = "euclidean"
    MAX = "max"

    @property
    def code(self) -> int:
        """Integer code passed to the numba kernels (0 Euclidean, 1 maximum)."""
        return 0 if self is Metric.EUCLIDEAN else 1


@dataclass(frozen=True)
class RecurrenceThreshold:
    """Fixed recurrence threshold: ``R_ij = 1`` iff ``||x_i - x_j|| <= eps``.

    Parameters
    ----------
    eps : float
        Threshold in the units of the state vectors, > 0.
    """

    eps: float

    def __post_init__(self):
        if not (self.eps > 0 and self.eps < float("inf")):
            raise ValueError(f"`eps` must be a finite number > 0, got {self.eps}.")


@dataclass(frozen=True)
class FixedRecurrenceRate:
    """Threshold chosen so that a fraction ``rr`` of the admissible pairs recur.

    Parameters
    ----------
    rr : float
        Target recurrence rate in (0, 1). The threshold is found exactly, by
        selection of the ``ceil(rr * n_pairs)``-th smallest pair distance
        (see :func:`harness.analysis.recurrence.threshold_for_rate`).
    """

    rr: float

    def __post_init__(self):
        if not 0.0 < self.rr < 1.0:
            raise ValueError(f"`rr` must lie in (0, 1), got {self.rr}.")


@dataclass(frozen=True)
class LinearRegion:
    """Explicit fit region ``start <= k < stop`` in steps (samples) of a curve."""

    start: int
    stop: int

    def __post_init__(self):
        if self.start < 0 or self.stop - self.start < 2:
            raise ValueError(
                f"`LinearRegion` needs 0 <= start and stop - start >= 2, got "
                f"start={self.start}, stop={self.stop}."
            )


@dataclass(frozen=True)
class AutoRegion:
    """Detect the linear region of a divergence curve between two rise levels.

    The region starts where the curve has first risen by ``low`` of its total
    rise (from ``y[0]`` to its maximum) and ends where it first reaches
    ``high`` of it; see :func:`harness.analysis.lyapunov.detect_linear_region`.
    """

    low: float = 0.1
    high: float = 0.6
    min_points: int = 3

    def __post_init__(self):
        if not 0.0 <= self.low < self.high <= 1.0:
            raise ValueError(
                f"`AutoRegion` needs 0 <= low < high <= 1, got low={self.low}, high={self.high}."
            )
        if self.min_points < 2:
            raise ValueError(f"`min_points` must be >= 2, got {self.min_points}.")

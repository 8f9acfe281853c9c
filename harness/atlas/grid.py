"""The atlas grid (speed x second axis) and its run options, as small frozen dataclasses.

A *row* is one value of the second axis (a torque, a half backlash or a
damping ratio): its points are swept by continuation along the speed axis in
both directions, as ``sbg sweep`` does. The speed axis is either
``omega_m / omega_n`` on the paper's normalising frequency of the row's model
(``Model.gear.omega_n`` of the row's configuration, which depends on the torque
once the model defines it so) or the pinion speed in rpm.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass

import numpy as np

from harness.regimes import NOMINAL_TORQUE
from harness.spec import STIFFNESS_MODELS, ModelSpec

X_KINDS = ("omega_ratio", "speed_rpm")
Y_KINDS = ("torque", "half_backlash", "damping_ratio")
UNITS = {"omega_ratio": "1", "speed_rpm": "rpm", "torque": "N.m", "half_backlash": "m", "damping_ratio": "1"}
LONG_NAMES = {"omega_ratio": "omega_m / omega_n",
              "speed_rpm": "pinion speed n_s", "torque": "pinion torque T_m",
              "half_backlash": "half backlash b along the line of action", "damping_ratio": "damping ratio xi"}


@dataclass(frozen=True)
class Axis:
    """``count`` equally spaced values from ``start`` to ``stop`` (inclusive) of quantity ``kind``."""

    kind: str
    start: float
    stop: float
    count: int

    def __post_init__(self):
        if self.kind not in X_KINDS + Y_KINDS:
            raise ValueError(f"axis `kind` must be one of {X_KINDS + Y_KINDS}, got {self.kind!r}")
        if not (isinstance(self.count, (int, np.integer)) and self.count >= 1):
            raise ValueError(f"axis `count` must be an integer >= 1, got {self.count!r}")
        if not (math.isfinite(self.start) and math.isfinite(self.stop) and 0.0 < self.start <= self.stop):
            raise ValueError(f"axis {self.kind}: need 0 < `start` <= `stop`, got {self.start!r}, {self.stop!r}")
        if self.count == 1 and self.stop != self.start:
            raise ValueError(f"axis {self.kind}: a single value needs `start` == `stop`")

    def values(self) -> np.ndarray:
        """The axis values, rounded to 12 decimals (as :meth:`harness.sweep.SweepSpec.ratios`)."""
        if self.count == 1:
            return np.array([float(self.start)])
        return np.round(np.linspace(self.start, self.stop, self.count), 12)


@dataclass(frozen=True)
class AtlasGrid:
    """Speed axis ``x`` (``omega_ratio`` or ``speed_rpm``) times second axis ``y`` (``torque``,
    ``half_backlash`` or ``damping_ratio``), and the gear-pair model (``None``: the data set's value).

    ``torque`` [N m] is the pinion torque of every row unless ``y`` is the torque axis.
    """

    x: Axis
    y: Axis
    data_set: str = "paper_tables_gte"
    stiffness: str = "adaptive"
    torque: float = NOMINAL_TORQUE
    damping_ratio: float | None = None
    half_backlash: float | None = None

    def __post_init__(self):
        if self.x.kind not in X_KINDS:
            raise ValueError(f"`x` must be a speed axis {X_KINDS}, got {self.x.kind!r}")
        if self.y.kind not in Y_KINDS:
            raise ValueError(f"`y` must be one of {Y_KINDS}, got {self.y.kind!r}")
        if self.stiffness not in STIFFNESS_MODELS:
            raise ValueError(f"`stiffness` must be one of {STIFFNESS_MODELS}, got {self.stiffness!r}")
        if not (math.isfinite(self.torque) and self.torque > 0.0):
            raise ValueError(f"`torque` must be finite and > 0 N m, got {self.torque!r}")

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, columns)`` = (y count, x count)."""
        return self.y.count, self.x.count

    def row_spec(self, row: int) -> ModelSpec:
        """The model of row ``row`` (direct backend), as ``sbg sweep --backend direct`` builds it."""
        value = float(self.y.values()[row])
        fields = {"torque": self.torque, "damping_ratio": self.damping_ratio, "half_backlash": self.half_backlash}
        fields[self.y.kind] = value
        return ModelSpec(torque=fields["torque"], stiffness=self.stiffness, damping_ratio=fields["damping_ratio"],
                         half_backlash=fields["half_backlash"], data_set=self.data_set, backend="direct")

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "AtlasGrid":
        d = dict(d)
        return cls(x=Axis(**d.pop("x")), y=Axis(**d.pop("y")), **d)


@dataclass(frozen=True)
class AtlasOptions:
    """How each point is computed.

    Attributes
    ----------
    transient, record : int
        Mesh periods per point before and during recording (as ``sbg sweep``).
    initial_conditions : int
        K extra seeded initial conditions per point (0: continuation only).
    seed : int
        Seed of the initial conditions (``numpy.random.SeedSequence([seed, row, column])``).
    ic_box : tuple of float
        Half widths ``(d_lambda_bar, d_lambda_bar_rate)`` of the uniform box of initial
        conditions around the static equilibrium ``(lambda_bar_s, 0)`` on the section [-].
    lle : bool
        Largest Lyapunov exponent of each continuation point (variational equations).
    lle_periods : int
        Mesh periods averaged for the exponent, after the record.
    keep_poincare : int
        Last Poincaré samples stored per point and direction (bifurcation strips).
    rows_per_chunk : int
        Rows advanced together (lanes of one batch) and sent as one task.
    settle_tol : float
        Error bound [units of b] at which a point's transient ends early because its motion has
        settled on a periodic orbit of period <= 64 (:mod:`sbg_fmu.settle`; the record then
        integrates one period of the orbit and repeats it). 0 turns it off: every point integrates
        the whole transient and record, bit for bit as ``sbg sweep`` (the default: where a
        point's transient is sensitive -- after chaos, or slow to settle -- a perturbation of 1e-11 b
        from an earlier settled point can change the phase of the orbit it reaches, or the chaotic
        trajectory; see docs/atlas.md). 1e-10 is the benchmark's setting.
    settle_jumps : int
        With ``settle_tol``: how many times a point's transient may jump to the extrapolated fixed
        point of the periodic orbit its returns approach (:func:`sbg_fmu.settle.extrapolated_orbit`)
        before it settles (default 4); 0: none.
    fmu : str, optional
        Path of an FMU with SBGMesh's variables (``SBGMeshNative.fmu`` or ``SBGMesh.fmu``): the
        continuation sweeps run through it (:mod:`harness.atlas.fmu_rows`) instead of the batch kernel;
        ``initial_conditions``, ``lle`` and ``settle_tol`` must then be off. None: the batch kernel.
    """

    transient: int = 1000
    record: int = 200
    initial_conditions: int = 0
    seed: int = 0
    ic_box: tuple = (3.0, 6.0)
    lle: bool = False
    lle_periods: int = 200
    keep_poincare: int = 32
    rows_per_chunk: int = 16
    settle_tol: float = 0.0
    settle_jumps: int = 4
    fmu: str | None = None

    def __post_init__(self):
        if not (isinstance(self.settle_tol, (int, float)) and not isinstance(self.settle_tol, bool)
                and math.isfinite(self.settle_tol)
                and 0.0 <= self.settle_tol <= 1e-8):
            raise ValueError(f"`settle_tol` must be a number in [0, 1e-8] (units of b), got {self.settle_tol!r}")
        for name, low in (("transient", 0), ("record", 3), ("initial_conditions", 0), ("lle_periods", 10),
                          ("settle_jumps", 0),
                          ("keep_poincare", 1), ("rows_per_chunk", 1), ("seed", 0)):
            value = getattr(self, name)
            if not (isinstance(value, (int, np.integer)) and value >= low):
                raise ValueError(f"`{name}` must be an integer >= {low}, got {value!r}")
        if self.keep_poincare > self.record:
            raise ValueError(f"`keep_poincare` ({self.keep_poincare}) must not exceed `record` ({self.record})")
        if len(self.ic_box) != 2 or not all(math.isfinite(v) and v > 0.0 for v in self.ic_box):
            raise ValueError(f"`ic_box` must be two finite half widths > 0, got {self.ic_box!r}")
        refused = [name for name, on in (("initial_conditions", self.initial_conditions > 0), ("lle", self.lle),
                                         ("settle_tol", self.settle_tol > 0.0)) if on]
        if self.fmu is not None and refused:
            raise ValueError(f"an atlas through an FMU (`fmu` = {self.fmu!r}) computes the continuation sweeps"
                             f" only; {', '.join(f'`{n}`' for n in refused)} need the model itself: leave them"
                             " at 0/off")

    def as_dict(self) -> dict:
        """The options as a dict; ``fmu`` only when set (so the batch kernel's runs keep their keys)."""
        d = asdict(self)
        d["ic_box"] = list(self.ic_box)
        if d["fmu"] is None:
            del d["fmu"]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "AtlasOptions":
        d = dict(d)
        d["ic_box"] = tuple(d["ic_box"])
        return cls(**d)


def run_key(grid: AtlasGrid, options: AtlasOptions) -> str:
    """Canonical JSON of what a run computes (a resume must match it exactly).

    ``rows_per_chunk`` is left out: it decides how rows are grouped, never a result.
    """
    opts = options.as_dict()
    opts.pop("rows_per_chunk")
    return json.dumps({"grid": grid.as_dict(), "options": opts}, sort_keys=True)

"""What a sweep needs from the gear model: the model it runs (:class:`ModelSpec`), what one mesh
period gives back (:class:`PeriodSample`) and the protocol every backend implements (:class:`Backend`).

A sweep only ever does four things to the model: set the speed, advance by
whole mesh periods, read the Poincaré quantities and the integrated statistics
of the last step, and save/restore the complete state. :class:`Backend` is
that protocol; :class:`harness.backend.DirectBackend` implements it on :class:`sbg_fmu.Model`
and :class:`harness.fmu.FmuBackend` on an FMU of the project through fmpy (the
reference path); :func:`harness.backend.open_backend` picks one.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Protocol

from .regimes import NOMINAL_TORQUE

BACKENDS = ("fmu", "direct")
STIFFNESS_MODELS = ("average", "adaptive")


@dataclass(frozen=True)
class ModelSpec:
    """The gear-pair model a sweep runs (``None`` takes the data set's value).

    Attributes
    ----------
    torque : float
        Pinion torque T_m [N m]; average MS is evaluated at this torque
        (``reference_torque = torque``) and the gear load is ``T_m r_g / r_p``.
    stiffness : {"adaptive", "average"}
        Mesh-stiffness model (Eq. 18 or Eq. 17).
    damping_ratio : float, optional
        xi [-] (Eq. 12).
    half_backlash : float, optional
        b [m] along the line of action.
    inertia_pinion, inertia_gear : float, optional
        Polar inertias [kg m^2].
    data_set : str
        Data-set name or folder (default ``"paper_tables_gte"``).
    backend : {"fmu", "direct"}
        Through ``SBGMesh.fmu`` and fmpy (reference) or :class:`sbg_fmu.Model`.
    fmu_path : str, optional
        Path of ``SBGMesh.fmu`` (required for the FMU backend).
    omega_n : float, optional
        Normalising frequency of the ``omega_m / omega_n`` axis [rad/s]; ``None``
        (the default) takes the paper's ``omega_n(T_m)`` (Eq. 15,
        :func:`sbg_fmu.parameters.normalising_frequency`). An override moves the
        axis only (speed = ratio x omega_n, mesh periods); the model's damping
        ``C = 2 xi m_eq omega_n(T_m)`` and its ``lambda_bar'`` output keep the
        model's own ``omega_n(T_m)``.
    damping_on, gte_mean : str, optional
        :class:`sbg_fmu.ModelConfig` options (damping on lambda_dot or lambda_dot - e_dot;
        GTE mean removed or kept); ``None`` takes the data set's option. Both backends
        (the FMU's string parameters of the same names).
    load_factor : float
        Provenance: hypothesis. Adaptive MS read at this multiple of the load
        (:class:`sbg_fmu.ModelConfig`); 1.0 is the model. Direct backend only (not an
        FMU parameter).
    """

    torque: float = NOMINAL_TORQUE
    stiffness: str = "adaptive"
    damping_ratio: float | None = None
    half_backlash: float | None = None
    inertia_pinion: float | None = None
    inertia_gear: float | None = None
    data_set: str = "paper_tables_gte"
    backend: str = "fmu"
    fmu_path: str | None = None
    omega_n: float | None = None
    damping_on: str | None = None
    gte_mean: str | None = None
    load_factor: float = 1.0

    def __post_init__(self):
        if self.omega_n is not None and not (math.isfinite(self.omega_n) and self.omega_n > 0.0):
            raise ValueError(f"`omega_n` must be finite and > 0 rad/s, got {self.omega_n!r}")
        if not (math.isfinite(self.torque) and self.torque > 0.0):
            raise ValueError(f"`torque` must be finite and > 0 N m, got {self.torque!r}")
        if self.stiffness not in STIFFNESS_MODELS:
            raise ValueError(f"`stiffness` must be one of {STIFFNESS_MODELS}, got {self.stiffness!r}")
        if self.backend not in BACKENDS:
            raise ValueError(f"`backend` must be one of {BACKENDS}, got {self.backend!r}")
        if self.backend == "fmu" and self.load_factor != 1.0:
            raise ValueError(f"`load_factor` = {self.load_factor!r} needs the direct backend (it is not an FMU"
                             " parameter); use backend='direct'")
        if self.backend == "fmu" and not self.fmu_path:
            raise ValueError("`fmu_path` is required for the FMU backend (build it with"
                             " `sbg build --out DIR`)")

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class PeriodSample:
    """One mesh period: the state at its end and the statistics integrated over it.

    ``dte_bar`` lambda/b [-], ``dte_bar_rate`` d(lambda/b)/d tau [-] (Eq. 10),
    ``mesh_phase`` [rad], ``dmt`` [N m] about the pinion axis, ``rms``, ``min``,
    ``max`` of lambda/b over the step [-], ``separation`` and ``backside`` time
    fractions of the step [-].
    """

    dte_bar: float
    dte_bar_rate: float
    mesh_phase: float
    dmt: float
    rms: float
    min: float
    max: float
    separation: float
    backside: float


class Backend(Protocol):
    """The model as a sweep sees it (see the module docstring)."""

    name: str
    omega_n: float
    """Normalising frequency of the backend's ``omega_m / omega_n`` axis [rad/s]."""

    def set_omega_ratio(self, ratio: float) -> None: ...
    def advance(self, duration: float) -> PeriodSample:
        """Integrate ``duration`` [s]; raises :class:`sbg_fmi.errors.FmuError` if the model refuses."""
    def sample(self) -> dict: ...
    def get_state(self) -> bytes: ...
    def set_state(self, state: bytes) -> None: ...
    def close(self) -> None: ...


def mesh_period(omega_n: float, ratio: float) -> float:
    """Mesh period [s] at ``omega_m / omega_n = ratio``: ``2 pi / (ratio omega_n)``."""
    return 2.0 * math.pi / (ratio * omega_n)


def model_omega_n(spec: ModelSpec) -> float:
    """The model's own normalising frequency ``omega_n(T_m)`` [rad/s] of a spec (Eq. 15)."""
    from sbg_fmu.parameters import normalising_frequency
    return normalising_frequency(model_config(spec), spec.torque)


def model_config(spec: ModelSpec):
    """The :class:`sbg_fmu.ModelConfig` of a spec (direct backend, conversions)."""
    from sbg_fmu import ModelConfig
    return ModelConfig(data_set=spec.data_set, stiffness_model=spec.stiffness, mode="prescribed",
                       damping_ratio=spec.damping_ratio, half_backlash=spec.half_backlash,
                       reference_torque=spec.torque, inertia_pinion=spec.inertia_pinion,
                       inertia_gear=spec.inertia_gear, damping_on=spec.damping_on, gte_mean=spec.gte_mean,
                       load_factor=spec.load_factor)

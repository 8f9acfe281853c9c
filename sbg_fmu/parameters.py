"""Model configuration, derived constants (Eqs. 7, 10-12) and their validation."""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from . import datasets, mesh
from .jit import kernel
from .equations import (DTE_RATE, FREE, N_PARAMS, P_A, P_B, P_DAMPING, P_I_G, P_I_P, P_M_EQ, P_MODE, P_N_P,
                        P_R_G, P_R_P, P_RELATIVE, PRESCRIBED, RELATIVE_RATE)

STEPS_RANGE = (4, 100000)
"""Allowed ``steps_per_mesh_period`` and ``steps_per_contact_period`` (inclusive)."""
STIFFNESS_MODELS = ("average", "adaptive")
MODES = ("prescribed", "free")
DAMPING_ON = datasets.OPTIONS["damping_on"]
GTE_MEAN = datasets.OPTIONS["gte_mean"]


@dataclass(frozen=True)
class ModelConfig:
    """Everything that defines a gear-pair model; ``None`` takes the data set's value.

    Attributes
    ----------
    data_set : str
        Data-set name under ``data/`` or a folder path (default ``"paper_tables_gte"``).
    stiffness_model : {"adaptive", "average"}
        Adaptive MS (Eq. 18, stiffness from the current mesh load) or average MS
        (Eq. 17, secant stiffness at ``reference_torque``).
    mode : {"prescribed", "free"}
        Prescribed pinion speed (SDOF, Eq. 13) or free 2-DOF rotation (Eqs. 4-5).
    damping_ratio : float, optional
        Mesh damping ratio xi [-] (Eq. 12), ``C = 2 xi m_eq omega_n``.
    damping_on : {"dte_rate", "relative_rate"}, optional
        Rate the mesh damping acts on: ``lambda_dot`` (Eq. 13) or
        ``lambda_dot - e_dot`` with the drive flank's GTE rate (Eq. 8); see
        ``sbg_fmu.equations``.
        ``None`` takes the data set's option (``"dte_rate"`` unless it says otherwise).
    gte_mean : {"removed", "kept"}, optional
        ``None`` takes the data set's option (``"removed"`` unless it says otherwise).
        ``"removed"``: ``e = gte_sign r_g a (a10 - mean a10)`` per flank,
        so both flanks sit at ``+-b`` about a common zero and ``b`` is the half
        backlash at mean GTE. ``"kept"``: ``e = gte_sign r_g a a10``, each flank
        keeps its mean unloaded rotation, so the flanks' mean positions differ as
        the tables say and ``b`` is the half backlash about the tables' zero of
        unloaded rotation (the mean clearance is then
        ``2 b + mean(e^F) - mean(e^R)``). No effect on analytic data sets (zero-mean GTE).
    half_backlash : float, optional
        Half backlash b along the line of action [m].
    reference_torque : float, optional
        Pinion torque [N m] at which average MS is evaluated (default: the data
        set's nominal torque; the harness sets it to the run's ``T_m``).
    inertia_pinion, inertia_gear : float, optional
        Polar inertias [kg m^2].
    pressure_angle : float, optional
        Normal pressure angle alpha [deg]; ``a = cos(alpha) cos(beta)`` (Eq. 7).
    steps_per_mesh_period : int
        Minimum integration steps per mesh period (default 36).
    steps_per_contact_period : int
        Minimum steps per period of the stiffest contact oscillation (default 32).
    method : {"dop853", "rk4"}
        Runge-Kutta method (default ``"dop853"``, order 8).
    load_factor : float
        Provenance: hypothesis. The adaptive law (Eq. 18) reads its stiffness at
        ``load_factor`` x the mesh load: ``F = K_i(s F) d``, i.e. ``F_s(d) = F_1(s d) / s``
        (:func:`sbg_fmu.mesh.adaptive_table`). Default 1.0 (the true load, today's
        model bit for bit). Two readings of the paper suggest another value: s = 1/a
        (= 1.321 here) if the paper looked the stiffness up at Eq. (19)'s
        ``DMT = r_p F_n``, which lacks the factor ``a``; s = 1/cos(beta) (= 1.221) for
        Eq. (16) with ``r_b = r_p cos(alpha)``. Not an FMU parameter; no effect on
        average MS and analytic meshes. Must be in (0, 10].
    """

    data_set: str = "paper_tables_gte"
    stiffness_model: str = "adaptive"
    mode: str = "prescribed"
    damping_ratio: float | None = None
    damping_on: str | None = None
    gte_mean: str | None = None
    half_backlash: float | None = None
    reference_torque: float | None = None
    inertia_pinion: float | None = None
    inertia_gear: float | None = None
    pressure_angle: float | None = None
    steps_per_mesh_period: int = 36
    steps_per_contact_period: int = 32
    method: str = "dop853"
    load_factor: float = 1.0

    def with_(self, **changes) -> "ModelConfig":
        """A copy with some fields changed."""
        return replace(self, **changes)


@dataclass(frozen=True)
class GearConstants:
    """Derived constants of a configured gear pair (SI units).

    ``omega_n`` [rad/s] is the paper's normalising frequency at the model's
    ``reference_torque`` (:func:`normalising_frequency`, Eq. 15): the harness sets
    the reference torque to the run's T_m, so ``omega_m / omega_n`` is on the
    paper's axis at every torque (19714 rad/s at 179.04 N m, 17987 rad/s at
    89.5 N m). The damping ``C = 2 xi m_eq omega_n`` (Eq. 12) follows it: ``xi``
    is the damping ratio of the normalised model at that torque, so at 89.5 N m
    ``C`` is 0.91 of its nominal-torque value for the same ``xi``.
    ``damping_on`` and ``gte_mean`` are the options in effect (the config's, else
    the data set's).
    """

    teeth_pinion: int
    teeth_gear: int
    r_p: float
    r_g: float
    a: float
    inertia_pinion: float
    inertia_gear: float
    m_eq: float
    half_backlash: float
    damping_ratio: float
    damping: float
    omega_n: float
    reference_torque: float
    damping_on: str
    gte_mean: str

    def omega_ratio_to_rpm(self, ratio: float) -> float:
        """Pinion speed n_s [rpm] giving ``omega_m / omega_n = ratio`` (omega_m = 2 pi N_p n_s / 60)."""
        return ratio * self.omega_n * 60.0 / (2.0 * math.pi * self.teeth_pinion)

    def rpm_to_omega_ratio(self, rpm: float) -> float:
        """``omega_m / omega_n`` of a pinion speed [rpm]."""
        return rpm * 2.0 * math.pi * self.teeth_pinion / 60.0 / self.omega_n


def _positive(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ValueError(f"`{name}` must be a finite number > 0, got {value!r}")
    return float(value)


def validate(config: ModelConfig) -> None:
    """Raise ValueError naming the first bad field of ``config``."""
    if config.stiffness_model not in STIFFNESS_MODELS:
        raise ValueError(f"`stiffness_model` must be one of {STIFFNESS_MODELS}, got {config.stiffness_model!r}")
    if config.mode not in MODES:
        raise ValueError(f"`mode` must be one of {MODES}, got {config.mode!r}")
    if config.damping_on is not None and config.damping_on not in DAMPING_ON:
        raise ValueError(f"`damping_on` must be one of {DAMPING_ON}, got {config.damping_on!r}")
    if config.gte_mean is not None and config.gte_mean not in GTE_MEAN:
        raise ValueError(f"`gte_mean` must be one of {GTE_MEAN}, got {config.gte_mean!r}")
    for name in ("half_backlash", "reference_torque", "inertia_pinion", "inertia_gear"):
        value = getattr(config, name)
        if value is not None:
            _positive(name, value)
    xi = config.damping_ratio
    if xi is not None and not (isinstance(xi, (int, float)) and math.isfinite(xi) and 0.0 <= xi < 1.0):
        raise ValueError(f"`damping_ratio` must satisfy 0 <= xi < 1, got {xi!r}")
    alpha = config.pressure_angle
    if alpha is not None and not (isinstance(alpha, (int, float)) and 0.0 < alpha < 45.0):
        raise ValueError(f"`pressure_angle` must be in (0, 45) deg, got {alpha!r}")
    s = config.load_factor
    if not (isinstance(s, (int, float)) and math.isfinite(s) and 0.0 < s <= 10.0):
        raise ValueError(f"`load_factor` must be a finite number in (0, 10], got {s!r}")
    for name in ("steps_per_mesh_period", "steps_per_contact_period"):
        value = getattr(config, name)
        if not isinstance(value, (int, np.integer)) or not STEPS_RANGE[0] <= value <= STEPS_RANGE[1]:
            raise ValueError(f"`{name}` must be an integer in [{STEPS_RANGE[0]}, {STEPS_RANGE[1]}], got {value!r}")


def _pick(override, data: datasets.DataSet, key: str) -> float:
    return float(data[key]) if override is None else float(override)


def option(config: ModelConfig, data: datasets.DataSet, name: str) -> str:
    """The value of the word-valued option ``name`` (``damping_on``, ``gte_mean``): the
    config's when set, else the data set's (:attr:`sbg_fmu.datasets.DataSet.options`)."""
    value = getattr(config, name)
    return data.options[name] if value is None else value


def _lever(config: ModelConfig, data: datasets.DataSet) -> float:
    """``a = cos(alpha) cos(beta)`` (Eq. 7)."""
    alpha = math.radians(_pick(config.pressure_angle, data, "pressure_angle"))
    return math.cos(alpha) * math.cos(math.radians(data["spiral_angle"]))


def equivalent_mass(config: ModelConfig, data: datasets.DataSet) -> float:
    """``m_eq = ((r_p a)^2 / I_p + (r_g a)^2 / I_g)^-1`` [kg] (Eq. 12)."""
    a = _lever(config, data)
    i_p = _pick(config.inertia_pinion, data, "inertia_pinion")
    i_g = _pick(config.inertia_gear, data, "inertia_gear")
    return derived_constants(data["mean_radius_pinion"], data["mean_radius_gear"], a, i_p, i_g, 0.0, 1.0, 1.0)[0]


@kernel
def derived_constants(r_p, r_g, a, i_p, i_g, xi, k0, omega_n_fixed):
    """``(m_eq, omega_n, C)`` of plain scalars: the one derivation, shared by ``Model`` and the native FMUs.

    ``m_eq = ((r_p a)^2 / I_p + (r_g a)^2 / I_g)^-1`` [kg] (Eq. 12) from the mean radii [m], the
    lever ``a`` (Eq. 7) and the inertias [kg m^2]; ``omega_n = sqrt(k0 / m_eq)`` [rad/s] (Eq. 15,
    ``k0`` [N/m] the mean secant stiffness at the reference torque, or an analytic mesh's stiffness),
    or ``omega_n_fixed`` when it is > 0 (a data set that states it); ``C = 2 xi m_eq omega_n`` [N s/m]
    (Eq. 12).
    """
    m_eq = 1.0 / ((r_p * a) ** 2 / i_p + (r_g * a) ** 2 / i_g)
    omega_n = omega_n_fixed if omega_n_fixed > 0.0 else np.sqrt(k0 / m_eq)
    return m_eq, omega_n, 2.0 * xi * m_eq * omega_n


@kernel
def fill_parameters(p, half_backlash, damping, m_eq, i_p, i_g, r_p, r_g, a, teeth, mode, relative):
    """Write the kernel's parameter vector (``P_*`` of ``sbg_fmu.equations``; the inputs T_m, T_l,
    omega set to zero): ``mode`` ``PRESCRIBED``/``FREE``, ``relative`` ``DTE_RATE``/``RELATIVE_RATE``."""
    for i in range(p.shape[0]):
        p[i] = 0.0
    p[P_B] = half_backlash
    p[P_DAMPING] = damping
    p[P_M_EQ] = m_eq
    p[P_I_P] = i_p
    p[P_I_G] = i_g
    p[P_R_P] = r_p
    p[P_R_G] = r_g
    p[P_A] = a
    p[P_N_P] = teeth
    p[P_MODE] = mode
    p[P_RELATIVE] = relative


def normalising_frequency(config_or_data_set, torque: float) -> float:
    """The paper's normalising frequency ``omega_n(T) = sqrt(K0(T) / m_eq)`` [rad/s] (Eqs. 12, 15).

    ``K0(T)`` is the mean forward average-MS secant stiffness at pinion torque
    ``torque`` [N m] (:func:`sbg_fmu.mesh.mean_secant_stiffness`): Eq. (15)
    normalises the stiffness to a mean of 1 at the operating torque, so
    ``omega_n`` depends on the torque of the run (Eq. 22 uses 17957 rad/s at
    89.5 N m; Sec. 4.1 gives 19714 rad/s at 179.04 N m). A data set that states
    ``omega_n`` (e.g. an analytic mesh) gets that fixed value; an analytic mesh
    without one gets ``sqrt(mesh_stiffness / m_eq)``.

    ``config_or_data_set``: a :class:`ModelConfig` (its inertia and pressure-angle
    overrides apply), a data-set name or folder, or a loaded ``DataSet``.
    """
    if isinstance(config_or_data_set, ModelConfig):
        config, data = config_or_data_set, datasets.load(config_or_data_set.data_set)
    elif isinstance(config_or_data_set, datasets.DataSet):
        config, data = ModelConfig(), config_or_data_set
    else:
        config = ModelConfig(data_set=str(config_or_data_set))
        data = datasets.load(config.data_set)
    return _omega_n(config, data, _positive("torque", torque))


def _omega_n(config: ModelConfig, data: datasets.DataSet, torque: float) -> float:
    return _derived(config, data, torque, 0.0)[1]


def omega_n_source(config: ModelConfig, data: datasets.DataSet, torque: float) -> tuple[float, float]:
    """``(k0, omega_n_fixed)`` of :func:`derived_constants` for ``omega_n`` at pinion torque
    ``torque`` [N m]: a data set's stated ``omega_n`` (k0 unused), an analytic mesh's stiffness, or the
    mean forward secant stiffness of the tables [N/m]."""
    if "omega_n" in data.values:
        return 1.0, float(data["omega_n"])
    if data.mesh_type == "analytic":
        return float(data["mesh_stiffness"]), 0.0
    a = _lever(config, data)
    k0 = _mean_stiffness(data.forward.tobytes(), data.forward.shape, data["mean_radius_gear"] * a,
                         data["mean_radius_pinion"] * a, data["nominal_torque"], torque,
                         data["forward_valid_torque"])
    return k0, 0.0


def _derived(config: ModelConfig, data: datasets.DataSet, torque: float, xi: float) -> tuple:
    k0, fixed = omega_n_source(config, data, torque)
    return derived_constants(data["mean_radius_pinion"], data["mean_radius_gear"], _lever(config, data),
                             _pick(config.inertia_pinion, data, "inertia_pinion"),
                             _pick(config.inertia_gear, data, "inertia_gear"), xi, k0, fixed)


@functools.lru_cache(maxsize=64)
def _mean_stiffness(forward: bytes, shape, lever, lever_pinion, nominal, torque, limit) -> float:
    table = np.frombuffer(forward, dtype=float).reshape(shape)
    return mesh.mean_secant_stiffness(table, lever, lever_pinion, nominal, torque, limit)


def constants(config: ModelConfig, data: datasets.DataSet) -> GearConstants:
    """Derived constants: ``a`` (Eq. 7), ``m_eq`` (Eq. 12), ``omega_n`` at the reference
    torque (:func:`normalising_frequency`, Eq. 15) and ``C = 2 xi m_eq omega_n`` (Eq. 12)."""
    a = _lever(config, data)
    i_p = _pick(config.inertia_pinion, data, "inertia_pinion")
    i_g = _pick(config.inertia_gear, data, "inertia_gear")
    reference = _pick(config.reference_torque, data, "nominal_torque")
    xi = _pick(config.damping_ratio, data, "damping_ratio")
    m_eq, omega_n, damping = _derived(config, data, reference, xi)
    return GearConstants(int(data["teeth_pinion"]), int(data["teeth_gear"]), data["mean_radius_pinion"],
                         data["mean_radius_gear"], a, i_p, i_g, m_eq, _pick(config.half_backlash, data, "half_backlash"),
                         xi, damping, omega_n, reference, option(config, data, "damping_on"),
                         option(config, data, "gte_mean"))


def build_mesh(config: ModelConfig, data: datasets.DataSet, a: float) -> mesh.MeshModel:
    """The mesh model of a configuration (average or adaptive MS, or analytic).

    TCA meshes are memoised per process (building an adaptive table takes
    about 0.4 s): the key is the table contents and every number the mesh
    depends on, so equal inputs give the very same arrays.
    """
    r_p, r_g = data["mean_radius_pinion"], data["mean_radius_gear"]
    if data.mesh_type == "analytic":
        return mesh.analytic_mesh(data["mesh_stiffness"], data["stiffness_variation"],
                                  data["gte_amplitude"], data["reverse_stiffness_ratio"], 1e-3)
    adaptive = config.stiffness_model == "adaptive"
    reference = _pick(config.reference_torque, data, "nominal_torque")
    return _tca_mesh(data.forward.tobytes(), data.reverse.tobytes(), data.forward.shape, r_g * a, r_p * a,
                     data["nominal_torque"], 0.0 if adaptive else reference,
                     (data["forward_valid_torque"], data["reverse_valid_torque"]), adaptive, data["gte_sign"],
                     option(config, data, "gte_mean") == "kept", float(config.load_factor))


@functools.lru_cache(maxsize=16)
def _tca_mesh(forward: bytes, reverse: bytes, shape, lever, lever_pinion, nominal, reference, limits, adaptive,
              gte_sign, keep_mean, load_factor):
    tables = [np.frombuffer(t, dtype=float).reshape(shape) for t in (forward, reverse)]
    # The arrays are shared by every model built from the same inputs; nothing writes to them.
    # (They are not flagged read-only: numba compiles read-only arrays into ~25 % slower code.)
    return mesh.tca_mesh(tables[0], tables[1], lever, lever_pinion, nominal, reference or nominal, limits,
                         adaptive=adaptive, gte_sign=gte_sign, keep_mean=keep_mean, load_factor=load_factor)


def check_clearance(gear: GearConstants, mesh_model: mesh.MeshModel) -> None:
    """Both flanks must not overlap: ``2 b > max(e^R - e^F)`` over the mesh cycle."""
    from . import fourier
    psi = np.linspace(0.0, 2.0 * np.pi, 721)
    overlap = np.max(fourier.evaluate(mesh_model.gte[1], psi) - fourier.evaluate(mesh_model.gte[0], psi))
    if 2.0 * gear.half_backlash <= overlap:
        raise ValueError(f"`half_backlash` = {gear.half_backlash:.3g} m is too small: the GTE of the two"
                         f" flanks overlaps by {overlap:.3g} m, so b must exceed {overlap / 2:.3g} m")


def parameter_vector(gear: GearConstants, config: ModelConfig) -> np.ndarray:
    """The kernel's parameter vector (inputs T_m, T_l, omega set to zero; :func:`fill_parameters`)."""
    p = np.zeros(N_PARAMS)
    fill_parameters(p, gear.half_backlash, gear.damping, gear.m_eq, gear.inertia_pinion, gear.inertia_gear, gear.r_p,
                    gear.r_g, gear.a, float(gear.teeth_pinion), PRESCRIBED if config.mode == "prescribed" else FREE,
                    RELATIVE_RATE if gear.damping_on == "relative_rate" else DTE_RATE)
    return p

"""Choice of the communication step: modes of the drivetrain and stability of the explicit coupling.

The mesh (contact frequency ~2e4-4e4 rad/s) is integrated inside SBGMesh with
its own step, so it does not limit the communication step ``H``. What does is
the coupling through the shafts: over a step every inertia holds its shaft
torques (zero-order hold) while the shafts see the flanges only at the
communication points. The analysis linearises the drivetrain with a rigid
mesh (the pinion-gear pair as one inertia ``I_p + I_g / i^2`` at the pinion,
``i = r_g / r_p``; the output shaft and load reflected by ``1 / i^2``), gives the
modes of the continuous system and the amplification matrix of one Jacobi
step (inertias integrated exactly with the held torque; shafts output
``c (dphi + L dw) + d dw`` from the step-start flange states, ``L = H`` with
extrapolation, 0 without). The coupling is stable while the spectral radius
is <= 1; accuracy needs ``omega_max H`` well below 1.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbg_fmu import Model, ModelConfig

from .system import DrivetrainParameters

ACCURACY = 0.1
"""Target ``omega_max H`` of the chosen step (about 60 steps per period of the fastest shaft mode)."""


@dataclass(frozen=True)
class LinearChain:
    """Three inertias [kg m^2] and two shafts [N m/rad, N m s/rad], all reflected to the pinion."""

    inertia: tuple[float, float, float]
    stiffness: tuple[float, float]
    damping: tuple[float, float]


@dataclass(frozen=True)
class StepChoice:
    """Result of :func:`choose_step`: modes [rad/s], critical and chosen steps [s]."""

    mode_frequencies: np.ndarray
    critical_step: float
    chosen_step: float
    omega_max_h: float


def chain(p: DrivetrainParameters) -> LinearChain:
    """The rigid-mesh linear chain of the drivetrain parameters."""
    g = Model(ModelConfig(mode="free"), speed=1.0).gear
    i2 = (g.r_g / g.r_p) ** 2
    return LinearChain((p.motor_inertia, g.inertia_pinion + g.inertia_gear / i2, p.load_inertia / i2),
                       (p.input_stiffness, p.output_stiffness / i2), (p.input_damping, p.output_damping / i2))


def modes(c: LinearChain) -> np.ndarray:
    """Undamped natural frequencies [rad/s] of the continuous chain (the rigid-body mode 0 included)."""
    m = np.diag(c.inertia)
    k1, k2 = c.stiffness
    k = np.array([[k1, -k1, 0.0], [-k1, k1 + k2, -k2], [0.0, -k2, k2]])
    w2 = np.linalg.eigvals(np.linalg.solve(m, k)).real
    return np.sqrt(np.clip(np.sort(w2), 0.0, None))


def jacobi_matrix(c: LinearChain, h: float, extrapolate: bool = True) -> np.ndarray:
    """Amplification matrix of one Jacobi step on ``z = [phi_1..3, w_1..3, tau_1, tau_2]``."""
    lead = h if extrapolate else 0.0
    m = np.zeros((8, 8))
    # torque on each inertia from the held shaft torques: motor -tau1, gear tau1 - tau2, load tau2
    s = np.array([[-1.0, 0.0], [1.0, -1.0], [0.0, 1.0]])
    for j in range(3):
        m[j, j] = 1.0
        m[j, 3 + j] = h
        m[3 + j, 3 + j] = 1.0
        m[j, 6:] = 0.5 * h * h * s[j] / c.inertia[j]
        m[3 + j, 6:] = h * s[j] / c.inertia[j]
    for n, (a, b) in enumerate(((0, 1), (1, 2))):
        k, d = c.stiffness[n], c.damping[n]
        m[6 + n, a], m[6 + n, b] = k, -k
        m[6 + n, 3 + a], m[6 + n, 3 + b] = k * lead + d, -(k * lead + d)
    return m


def _relative() -> np.ndarray:
    """Map ``z -> [twist_1, twist_2, w_1..3, tau_1, tau_2]`` (drops the common angle, a Jordan block at 1)."""
    p = np.zeros((7, 8))
    p[0, 0], p[0, 1], p[1, 1], p[1, 2] = 1.0, -1.0, 1.0, -1.0
    p[2:, 3:] = np.eye(5)
    return p


def spectral_radius(c: LinearChain, h: float, extrapolate: bool = True) -> float:
    """Spectral radius of the Jacobi step in twist coordinates (the rigid-body speed gives 1 exactly)."""
    p = _relative()
    m = p @ jacobi_matrix(c, h, extrapolate) @ np.linalg.pinv(p)
    return float(np.max(np.abs(np.linalg.eigvals(m))))


def critical_step(c: LinearChain, extrapolate: bool = True, h_max: float = 1e-2) -> float:
    """Smallest step [s] at which the Jacobi coupling turns unstable (spectral radius > 1 + 1e-9)."""
    grid = np.geomspace(1e-7, h_max, 400)
    unstable = [h for h in grid if spectral_radius(c, h, extrapolate) > 1.0 + 1e-9]
    if not unstable:
        return float("inf")
    hi = unstable[0]
    lo = grid[max(0, int(np.searchsorted(grid, hi)) - 1)]
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if spectral_radius(c, mid, extrapolate) > 1.0 + 1e-9 else (mid, hi)
    return hi


def choose_step(p: DrivetrainParameters, mesh_period: float) -> StepChoice:
    """Step ``min(ACCURACY / omega_max, critical / 2, mesh_period / 8)`` rounded down to 1-2-5 x 10^k s."""
    c = chain(p)
    w = modes(c)
    h_crit = critical_step(c)
    bound = min(ACCURACY / w[-1], h_crit / 2.0, mesh_period / 8.0)
    exponent = np.floor(np.log10(bound))
    mantissa = max(m for m in (1.0, 2.0, 5.0) if m * 10**exponent <= bound)
    h = float(mantissa * 10**exponent)
    return StepChoice(w, h_crit, h, float(w[-1] * h))

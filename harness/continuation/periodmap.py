"""The stroboscopic (Poincaré) map of the prescribed-speed model and its derivatives.

The section is the mesh phase ``psi = 0 (mod 2 pi)``; one application of the map
integrates one mesh period ``T = 2 pi / (omega_m)``, ``omega_m = N_p omega_p``,
exactly as :func:`sbg_fmu.simulate.run_at_speed` does (``model.step_count(T)``
steps per period, events located). The map acts on the normalised coordinates
of Eq. (10), ``z = (lambda / b, lambda_bar')`` with
``lambda_bar' = lambda_dot / (b omega_n)``, the coordinates of the sweep's
Poincaré samples; the parameters are ``r = omega_m / omega_n`` and the pinion
torque ``T_m`` [N m].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sbg_fmu import equations, integrator, variational
from sbg_fmu.model import Model, SolverError


@dataclass(frozen=True)
class MapValue:
    """The period-``n`` map at one point.

    Attributes
    ----------
    z : numpy.ndarray, shape (2,)
        Image ``P^n(z0)`` in ``(lambda/b, lambda_bar')`` [-].
    jacobian : numpy.ndarray, shape (2, 2)
        ``dP^n/dz0`` (the monodromy matrix when ``z0`` is an ``nT`` orbit) [-].
    d_ratio : numpy.ndarray, shape (2,)
        ``dP^n/dr``, ``r = omega_m/omega_n`` [-].
    d_torque : numpy.ndarray, shape (2,)
        ``dP^n/dT_m`` [1/(N m)] (mesh tables held fixed).
    """

    z: np.ndarray
    jacobian: np.ndarray
    d_ratio: np.ndarray
    d_torque: np.ndarray


class PeriodMap:
    """Period-``n`` stroboscopic map of a prescribed-speed :class:`sbg_fmu.Model`.

    Parameters
    ----------
    model : sbg_fmu.Model
        A model in prescribed-speed mode. Its kernel arrays are copied; the
        model itself is not advanced.

    Notes
    -----
    The torque derivative holds the force tables fixed: for average MS (and
    the adaptive tables' linear-zone extension) the tables were built at
    ``config.reference_torque``; a continuation in ``T_m`` therefore follows
    the model with fixed tables, as the FMU does when its ``T_m`` input moves.
    """

    def __init__(self, model: Model):
        if model.config.mode != "prescribed":
            raise ValueError("`model` must be in prescribed-speed mode (mode='prescribed')")
        self.model = model
        self.kernel = model.kernel_arrays(copy_parameters=True)
        self.p = self.kernel.p
        self.half_backlash = model.gear.half_backlash
        self.omega_n = model.gear.omega_n
        self.teeth = model.gear.teeth_pinion
        self.n_harm = (self.kernel.tables.gte.shape[1] - 1) // 2
        self._base_work = integrator.workspace(model.method, self.n_harm)
        self._work = integrator.workspace(model.method, self.n_harm, variational.N_COLUMNS)
        self._v_none = np.zeros((4, 0))
        self.ratio = model.gear.rpm_to_omega_ratio(model.inputs["n_s"])
        self.torque = float(model.inputs["T_m"])

    # -- parameters -----------------------------------------------------------
    def set_parameters(self, ratio: float | None = None, torque: float | None = None) -> None:
        """Set ``omega_m/omega_n`` [-] and/or the pinion torque ``T_m`` [N m]."""
        if ratio is not None:
            if not (math.isfinite(ratio) and ratio > 0.0):
                raise ValueError(f"`ratio` must be finite and > 0, got {ratio!r}")
            self.ratio = float(ratio)
        if torque is not None:
            if not math.isfinite(torque):
                raise ValueError(f"`torque` must be finite, got {torque!r}")
            self.torque = float(torque)
        equations.set_inputs(self.p, T_m=self.torque, omega=self.speed())

    def speed(self) -> float:
        """Pinion speed ``omega_p = r omega_n / N_p`` [rad/s]."""
        return self.ratio * self.omega_n / self.teeth

    def period(self) -> float:
        """Mesh period ``T = 2 pi / (r omega_n)`` [s]."""
        return 2.0 * math.pi / (self.ratio * self.omega_n)

    def steps_per_period(self) -> int:
        """Integration steps per mesh period (the model's resolution rule)."""
        return self.model.step_count(self.period(), omega=self.speed())

    # -- coordinates ----------------------------------------------------------
    def to_state(self, z) -> np.ndarray:
        """Kernel state ``[lambda, lambda_dot, 0, omega_p]`` of ``z`` on the section."""
        b = self.half_backlash
        return np.array([z[0] * b, z[1] * b * self.omega_n, 0.0, self.speed()])

    def to_z(self, y) -> np.ndarray:
        """``(lambda/b, lambda_bar')`` of a kernel state."""
        b = self.half_backlash
        return np.array([y[0] / b, y[1] / (b * self.omega_n)])

    # -- the map ----------------------------------------------------------------
    def __call__(self, z0, n: int = 1, ratio: float | None = None, torque: float | None = None) -> MapValue:
        """``P^n(z0)`` with its derivatives (variational equations, one pass).

        Raises ValueError for ``n < 1`` and SolverError if the state turns non-finite.
        """
        if n < 1:
            raise ValueError(f"`n` must be >= 1, got {n!r}")
        self.set_parameters(ratio, torque)
        y = self.to_state(z0)
        v = variational.tangent_matrix()
        period = self.period()
        steps = self.steps_per_period()
        stats = np.zeros(integrator.N_STATS)
        for k in range(n):
            if integrator.advance(y, v, period / steps, steps, self.p, self.kernel.tables, self.kernel.method,
                                  self._work, stats) != 0:
                raise SolverError(f"non-finite state in period {k} of the map at r = {self.ratio:.9g}")
        # COL_PERIOD (T dy/dT) is carried through all n periods: T is common to them (W(0) = 0 once).
        b, wn = self.half_backlash, self.omega_n
        scale = np.array([1.0 / b, 1.0 / (b * wn)])
        jac = scale[:, None] * v[:2, :2] / scale[None, :]
        d_ratio = scale * v[:2, variational.COL_PERIOD] * (-1.0 / self.ratio)  # dT/dr = -T / r
        d_torque = scale * v[:2, variational.COL_TORQUE]
        return MapValue(self.to_z(y), jac, d_ratio, d_torque)

    def iterate(self, z0, count: int, ratio: float | None = None) -> np.ndarray:
        """Orbit ``z_k = P^k(z0)``, ``k = 1..count``, shape ``(count, 2)`` (base integrator)."""
        self.set_parameters(ratio)
        y = self.to_state(z0)
        period = self.period()
        steps = self.steps_per_period()
        stats = np.zeros(integrator.N_STATS)
        out = np.empty((count, 2))
        for k in range(count):
            if integrator.advance(y, self._v_none, period / steps, steps, self.p, self.kernel.tables,
                                  self.kernel.method, self._base_work, stats) != 0:
                raise SolverError(f"non-finite state at iterate {k} (r = {self.ratio:.9g})")
            out[k] = self.to_z(y)
        return out

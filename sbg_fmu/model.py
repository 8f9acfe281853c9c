"""The direct Python API of the gear-pair model: one physics implementation.

``Model(config)`` builds the mesh and the kernel arrays once; ``set_inputs``
sets the torques and the pinion speed; ``advance(H)`` integrates exactly to
``t + H``; ``outputs()`` gives the interface quantities of the FMU contract.
The FMU slave, the harness and the benchmarks all call this class.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import datasets, equations, fourier, integrator, parameters, phase_grid, stepper
from .equations import (FORWARD, P_A, P_B, P_DAMPING, P_N_P, P_OMEGA, P_R_G, P_R_P, P_T_L, P_T_M, MeshTables,
                        damped_rate, elastic_force, force_law)
from .fourier import harmonics, series
from .jit import EntryPoints, kernel

STATE_FIELDS = ("dte", "dte_dot", "pinion_angle", "pinion_speed", "time", "steps_taken",
                "T_m", "T_l", "omega_in", "grid_slots", "grid_origin")
"""Layout of :meth:`Model.get_state` vectors."""
OUTPUT_NAMES = ("DTE", "DTE_bar", "DTE_dot", "DMT", "contact", "mesh_stiffness", "mesh_phase",
                "pinion_speed", "pinion_angle", "gear_speed", "gear_angle")


SECANT_MIN_DEFLECTION = 1e-9
"""Deflection (relative to b) below which the output stiffness is the tangent, not the secant."""



class IntervalRecord(NamedTuple):
    """Per-interval results of :meth:`Model.advance_intervals`, arrays of length ``count``.

    Attributes
    ----------
    y : numpy.ndarray, shape (count, 4)
        State at the end of each interval (``sbg_fmu.equations`` layout).
    mean_square_dte_bar, min_dte_bar, max_dte_bar, separation_fraction, backside_fraction : numpy.ndarray
        Each interval's :class:`StepStatistics` fields [-] (same arithmetic).
    events : numpy.ndarray of int64
        Located contact transitions per interval.
    """

    y: np.ndarray
    mean_square_dte_bar: np.ndarray
    min_dte_bar: np.ndarray
    max_dte_bar: np.ndarray
    separation_fraction: np.ndarray
    backside_fraction: np.ndarray
    events: np.ndarray


class KernelArrays(NamedTuple):
    """What the compiled kernels work on: the public interface to the physics for other steppers.

    Attributes
    ----------
    p : numpy.ndarray, shape (N_PARAMS,)
        Parameter vector (``P_*`` indices of ``sbg_fmu.equations``; write inputs
        with :func:`sbg_fmu.equations.set_inputs`).
    tables : sbg_fmu.equations.MeshTables
        GTE, GTE slope and the two flanks' force laws.
    method : sbg_fmu.integrator.Method
        The Runge-Kutta tableau ``(a, b)``.
    """

    p: np.ndarray
    tables: MeshTables
    method: integrator.Method


class SolverError(RuntimeError):
    """The integration failed (non-finite state); the model state is unchanged."""


class StepStatistics(NamedTuple):
    """Statistics of the last ``advance`` interval (integrated, not sampled).

    Attributes
    ----------
    duration : float
        Interval length [s].
    mean_square_dte_bar : float
        Time mean of ``(lambda / b)^2`` [-].
    min_dte_bar, max_dte_bar : float
        Extremes of ``lambda / b`` [-] (sub-step ends and Gauss points).
    separation_fraction, backside_fraction : float
        Fraction of the interval without contact / in backside contact [-].
    events : int
        Located contact transitions.
    """

    duration: float
    mean_square_dte_bar: float
    min_dte_bar: float
    max_dte_bar: float
    separation_fraction: float
    backside_fraction: float
    events: int


@kernel
def _outputs(y, p, tables, w, out):
    f_el, k_tan, state = elastic_force(y, p, tables, w)
    f_n = p[P_DAMPING] * damped_rate(y, p, tables.gte_rate, w) + f_el
    out[0] = y[0]
    out[1] = y[0] / p[P_B]
    out[2] = y[1]
    out[3] = p[P_R_P] * p[P_A] * f_n
    out[4] = state
    if state == 0:
        out[5] = 0.0
    else:
        g_f = y[0] - series(tables.gte[0], w) - p[P_B]
        g_r = y[0] - series(tables.gte[1], w) + p[P_B]
        d = g_f if state == FORWARD else -g_r
        out[5] = abs(f_el) / d if d > SECANT_MIN_DEFLECTION * p[P_B] else k_tan
    psi = p[P_N_P] * y[2]
    out[6] = psi - 2.0 * np.pi * np.floor(psi / (2.0 * np.pi))
    out[7] = y[3]
    out[8] = y[2]
    out[9] = (p[P_R_P] * y[3] - y[1] / p[P_A]) / p[P_R_G]
    out[10] = (p[P_R_P] * y[2] - y[0] / p[P_A]) / p[P_R_G]


@kernel
def interval_statistics(stats, interval, half_backlash, out):
    """The :class:`StepStatistics` fields after ``duration`` of an interval [s] from its statistics
    vector (``sbg_fmu.integrator`` layout) into ``out``, shape (6,): mean square, min and max of
    ``lambda / b``, separation and backside fractions, events."""
    b = half_backlash
    out[0] = stats[integrator.ST_SUM_SQ] / interval / b ** 2
    out[1] = stats[integrator.ST_MIN] / b
    out[2] = stats[integrator.ST_MAX] / b
    out[3] = stats[integrator.ST_T_SEP] / interval
    out[4] = stats[integrator.ST_T_BACK] / interval
    out[5] = stats[integrator.ST_EVENTS]


@kernel
def dimensionless_rate(y, half_backlash, omega_n):
    """``lambda_bar' = d(lambda/b)/d tau`` with ``tau = omega_n t`` (Eq. 10) of a state ``y``."""
    return y[1] / (half_backlash * omega_n)


STATIC_BISECTIONS = 200
"""Bisection steps of :func:`static_dte` (the bracket shrinks to the deflection's rounding)."""


@kernel
def static_dte(torque, psi, p, tables, w):
    """DTE lambda [m] of static equilibrium under pinion torque ``torque`` [N m] at phase ``psi`` [rad]:
    the deflection whose flank force is ``|T| / (r_p a)`` (bracket doubled from 1 um, then bisection),
    on the forward flank for ``T >= 0``, else the backside; ``w`` scratch for the harmonic weights."""
    force = abs(torque) / (p[P_R_P] * p[P_A])
    forward = torque >= 0
    law = tables.fwd if forward else tables.rev
    harmonics(psi, (tables.gte.shape[1] - 1) // 2, w)
    lo, hi = 0.0, 1e-6
    while force_law(law, hi, w)[0] < force:
        hi *= 2.0
    for _ in range(STATIC_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if force_law(law, mid, w)[0] < force:
            lo = mid
        else:
            hi = mid
    e = series(tables.gte[0 if forward else 1], w)
    b = p[P_B]
    return e + b + lo if forward else e - b - lo


class Model:
    """Spiral-bevel-gear mesh model (Eqs. 4-8, 13-18).

    Parameters
    ----------
    config : ModelConfig, optional
        Model definition (data set, stiffness model, mode, parameters).
    speed : float, optional
        Initial pinion speed [rpm] (prescribed mode: the speed input ``n_s``).
    torque : float, optional
        Pinion torque T_m [N m]; the gear load ``T_l`` starts at
        ``T_m r_g / r_p`` (static balance). Default: the data set's nominal torque.

    The state starts in static equilibrium on the forward flank at phase 0.
    """

    def __init__(self, config: parameters.ModelConfig | None = None, speed: float | None = None,
                 torque: float | None = None):
        self.config = config = config or parameters.ModelConfig()
        parameters.validate(config)
        self.data = data = datasets.load(config.data_set)
        alpha = data["pressure_angle"] if config.pressure_angle is None else config.pressure_angle
        a = math.cos(math.radians(alpha)) * math.cos(math.radians(data["spiral_angle"]))
        self.mesh = parameters.build_mesh(config, data, a)
        self.gear = parameters.constants(config, data)
        parameters.check_clearance(self.gear, self.mesh)
        self.method = integrator.tableau(config.method)
        self._p = parameters.parameter_vector(self.gear, config)
        gte = np.ascontiguousarray(self.mesh.gte)
        self._tables = MeshTables(gte, np.ascontiguousarray(fourier.derivative(gte)),
                                  equations.force_law_arrays(self.mesh.forward),
                                  equations.force_law_arrays(self.mesh.reverse))
        self._method = self.method.arrays
        self._n_harm = (gte.shape[1] - 1) // 2
        self._work = integrator.workspace(self.method, self._n_harm)
        self._call = EntryPoints()
        self._c_stage = phase_grid.stage_fractions(self.method.a)
        self._buffer = stepper.slot_buffer(0, self.method.stages, gte.shape[1])  # grown on demand (run: GROW)
        self.omega_contact = math.sqrt(self.mesh.k_max / self.gear.m_eq)
        self._record = stepper.run_record(config.steps_per_mesh_period,
                                          stepper.contact_step(self.omega_contact, config.steps_per_contact_period))
        self._grid = stepper.GridReference(self._record)
        self._prescribed = config.mode == "prescribed"
        self._out = np.zeros(len(OUTPUT_NAMES))
        self._stat_out = np.zeros(6)
        self._ends = np.zeros((2, 4))  # advance's record of one interval (intervals.advance_intervals)
        self._interval_stats = np.zeros((1, integrator.N_STATS))
        torque = self.gear.reference_torque if torque is None else torque
        speed = self.gear.omega_ratio_to_rpm(1.0) if speed is None else speed
        self.set_inputs(T_m=torque, T_l=torque * self.gear.r_g / self.gear.r_p, n_s=speed)
        self.y = np.array([self.static_dte(torque), 0.0, 0.0, self._p[P_OMEGA]])
        self.last = None

    @property
    def time(self) -> float:
        """Model time [s] (the sum of the intervals advanced)."""
        return float(self._record[stepper.R_TIME])

    @property
    def steps_taken(self) -> int:
        """Internal integration steps taken."""
        return int(self._record[stepper.R_STEPS])

    # -- inputs ---------------------------------------------------------------
    def set_inputs(self, T_m: float | None = None, T_l: float | None = None, n_s: float | None = None):
        """Set pinion torque T_m [N m], gear load T_l [N m] and pinion speed n_s [rpm]."""
        for name, value in (("T_m", T_m), ("T_l", T_l), ("n_s", n_s)):
            if value is not None and not math.isfinite(value):
                raise ValueError(f"input `{name}` must be finite, got {value!r}")
        if n_s is not None:
            if self.config.mode == "prescribed" and n_s <= 0.0:
                raise ValueError(f"input `n_s` must be > 0 rpm in prescribed-speed mode, got {n_s!r}")
        equations.set_inputs(self._p, T_m=T_m, T_l=T_l,
                             omega=None if n_s is None else n_s * 2.0 * math.pi / 60.0)

    @property
    def inputs(self) -> dict:
        return {"T_m": self._p[P_T_M], "T_l": self._p[P_T_L], "n_s": self._p[P_OMEGA] * 60.0 / (2 * math.pi)}

    # -- geometry of the motion -----------------------------------------------
    def static_dte(self, torque: float, psi: float = 0.0) -> float:
        """DTE lambda [m] of static equilibrium under pinion torque ``torque`` at phase ``psi``."""
        w = fourier.weights_array(self._n_harm)
        return self._call(static_dte, float(torque), float(psi), self._p, self._tables, w)

    def mesh_period(self, omega: float | None = None) -> float:
        """Mesh period [s] at pinion speed ``omega`` [rad/s] (default: the current speed,
        the prescribed input or the free state)."""
        if omega is None:
            omega = float(self._p[P_OMEGA] if self._prescribed else abs(self.y[3]))
        return math.inf if omega == 0.0 else 2.0 * math.pi / (self.gear.teeth_pinion * abs(omega))

    def step_count(self, interval: float, omega: float | None = None) -> int:
        """Internal steps for an interval [s] at pinion speed ``omega`` [rad/s] (default:
        the current speed): the resolution settings, rounded up to a whole number
        ``M`` of steps per mesh period, so that an interval of whole mesh periods
        (or of multiples of ``T/M``) steps on a fixed mesh-phase grid."""
        if omega is None:
            omega = float(self._p[P_OMEGA] if self._prescribed else abs(self.y[3]))
        run = self._record
        return stepper.step_count(float(interval), float(omega), float(self.gear.teeth_pinion),
                                  run[stepper.R_MIN_STEPS], run[stepper.R_H_CONTACT])

    # -- integration ----------------------------------------------------------
    def advance(self, interval: float, max_steps: int | None = None) -> StepStatistics:
        """Integrate exactly ``interval`` [s] forward; return the interval's statistics.

        Raises ValueError for a non-positive or non-finite interval or one that needs
        more than ``max_steps`` internal steps (nothing integrated), and SolverError if
        the state turns non-finite (the state is then restored).
        """
        self._run(interval, 1, max_steps, self._ends, self._interval_stats)
        return self.last

    def advance_intervals(self, interval: float, count: int, max_steps: int | None = None) -> IntervalRecord:
        """``count`` consecutive :meth:`advance` calls of ``interval`` [s] in one compiled call.

        The same integration, bit for bit (tested), with each interval's end state and
        statistics recorded; ``last`` is the last interval's statistics. Errors as for
        :meth:`advance`, raised at the interval that fails, with the state at its start and
        the intervals before it integrated.
        """
        if not (isinstance(count, (int, np.integer)) and count >= 1):
            raise ValueError(f"`count` must be an integer >= 1, got {count!r}")
        count = int(count)
        ends = np.empty((count + 1, 4))
        stats = np.empty((count, integrator.N_STATS))
        self._run(interval, count, max_steps, ends, stats)
        b = self.gear.half_backlash
        return IntervalRecord(ends[1:], stats[:, integrator.ST_SUM_SQ] / interval / b**2,
                              stats[:, integrator.ST_MIN] / b, stats[:, integrator.ST_MAX] / b,
                              stats[:, integrator.ST_T_SEP] / interval, stats[:, integrator.ST_T_BACK] / interval,
                              stats[:, integrator.ST_EVENTS].astype(np.int64))

    def _run(self, interval: float, count: int, max_steps: int | None, ends: np.ndarray, stats: np.ndarray) -> None:
        """Intervals ``0 .. count - 1`` of :meth:`advance_intervals` into ``ends`` and ``stats``."""
        if not (math.isfinite(interval) and interval > 0.0):
            raise ValueError(f"`interval` must be finite and > 0, got {interval!r}")
        limit = -1 if max_steps is None else int(max_steps)
        done = 0
        while True:
            status, done, n = self._call(stepper.run_intervals, self.y, float(interval), done, count, limit, self._p,
                                         self._tables, self._method, self._c_stage, self._buffer, self._work, ends,
                                         stats, self._record)
            if done > 0:
                self.last = self._statistics(interval, stats[done - 1])
            if status != stepper.GROW:
                break
            self._buffer = stepper.slot_buffer(n, self.method.stages, self._tables.gte.shape[1])
        if status == stepper.TOO_MANY_STEPS:
            raise ValueError(f"the interval {interval!r} s needs {n} internal steps, more than the limit"
                             f" {max_steps} (pinion speed {self.inputs['n_s']!r} rpm): split it into shorter"
                             f" intervals")
        if status == stepper.DIVERGED:
            raise SolverError(f"integration produced a non-finite state within t = {self.time:.9g} s"
                              f" + {interval:.3g} s (inputs {self.inputs})")

    def _statistics(self, interval: float, stats: np.ndarray) -> StepStatistics:
        st = self._stat_out
        self._call(interval_statistics, stats, float(interval), self.gear.half_backlash, st)
        values = st.tolist()
        return StepStatistics(interval, *values[:5], int(values[5]))

    # -- outputs and state ----------------------------------------------------
    def outputs(self) -> dict:
        """Interface quantities at the current state (names of the FMU contract).

        DTE [m], DTE_bar [-], DTE_dot [m/s], DMT [N m] (about the pinion axis),
        contact (+1/0/-1), mesh_stiffness [N/m] (secant, 0 when separated),
        mesh_phase [rad] in [0, 2 pi), pinion/gear speed [rad/s] and angle [rad].
        """
        self._call(_outputs, self.y, self._p, self._tables, self._work.w, self._out)
        values = dict(zip(OUTPUT_NAMES, self._out.tolist()))
        values["contact"] = int(values["contact"])
        return values

    def get_state(self) -> np.ndarray:
        """Complete state as a float vector (restores identically with :meth:`set_state`);
        the last two entries are the mesh-phase grid reference (``sbg_fmu.phase_grid``)."""
        p = self._p
        return np.array((*self.y.tolist(), self.time, float(self.steps_taken), p[P_T_M], p[P_T_L], p[P_OMEGA],
                         *self._grid.reference))

    def set_state(self, state) -> None:
        """Restore a vector from :meth:`get_state`."""
        state = np.asarray(state, dtype=float)
        if state.shape != (len(STATE_FIELDS),) or not np.all(np.isfinite(state)):
            raise ValueError(f"state must be a finite vector of length {len(STATE_FIELDS)} ({STATE_FIELDS})")
        self._grid.reference = state[9:11]
        self.y[:] = state[:4]
        self._record[stepper.R_TIME], self._record[stepper.R_STEPS] = float(state[4]), int(state[5])
        self._p[[P_T_M, P_T_L, P_OMEGA]] = state[6:9]

    def kernel_arrays(self, copy_parameters: bool = False) -> KernelArrays:
        """The kernels' arrays, shared with the model (inputs set later are seen), or with a
        private copy of the parameter vector (``copy_parameters``) for a stepper of its own."""
        return KernelArrays(self._p.copy() if copy_parameters else self._p, self._tables, self._method)

    def dimensionless_rate(self) -> float:
        """``lambda_bar' = d(lambda/b)/d tau`` with ``tau = omega_n t`` (Eq. 10)."""
        return self._call(dimensionless_rate, self.y, self.gear.half_backlash, self.gear.omega_n)


def compile_kernels() -> None:
    """Compile (or load from numba's cache) every kernel a run uses, in this process.

    Call it before starting worker processes that share the cache: numba's cache
    is not safe against several processes compiling and writing the same entry at
    once, while reading it concurrently is.
    """
    model = Model(parameters.ModelConfig())
    period = model.mesh_period()
    model.advance(period)  # the phase-grid stepper
    model.advance(0.37 * period)  # an interval off the grid: the general stepper
    model.outputs()
    model.dimensionless_rate()  # the FMU's DTE_bar_rate output


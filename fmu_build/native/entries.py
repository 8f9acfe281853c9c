"""The native FMUs' compiled entry points: thin functions on C pointers that call ``sbg_fmu``'s kernels.

Each entry is compiled with ``numba.njit(signature, no_cpython_wrapper=True, no_cfunc_wrapper=True,
_nrt=False)``: no Python object, no reference counting, numba's native calling convention
(``int32 status = entry(&ret, &excinfo, args...)``; ``ret`` the int64 code of :data:`layout.CODES`).
The array views over the C blocks are made with the intrinsic behind ``numba.carray`` (the public
``carray`` wants NRT for a view) and a pointer offset; then the entries call the very kernels
``sbg_fmu.Model`` calls: :func:`sbg_fmu.parameters.derived_constants` and
:func:`~sbg_fmu.parameters.fill_parameters` (the parameter vector), :func:`sbg_fmu.model.static_dte`
(the start state), :func:`sbg_fmu.stepper.run_intervals` (the step), :func:`sbg_fmu.model._outputs`,
:func:`~sbg_fmu.model.interval_statistics` and :func:`~sbg_fmu.model.dimensionless_rate` (the
outputs). What is here besides is the FMU's own bookkeeping: the checks of a value against its limits,
the save and restore of the state around a refused step, the state snapshot.

:data:`ENTRIES` lists them with their signatures for :mod:`fmu_build.native.emit`.
"""
from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.core.extending import intrinsic
from numba.np.arrayobj import get_cfarray_intrinsic

from sbg_fmu import parameters, validity
from sbg_fmu.equations import (FREE, N_PARAMS, P_B, P_MODE, P_OMEGA, P_R_G, P_R_P, P_T_L, P_T_M, PRESCRIBED,
                               ForceLaw, MeshTables)
from sbg_fmu.integrator import N_STATS, Method, Workspace
from sbg_fmu.model import _outputs, dimensionless_rate, interval_statistics, static_dte
from sbg_fmu.parameters import derived_constants, fill_parameters
from sbg_fmu.phase_grid import MAX_SLOTS_PER_PERIOD, GridArrays
from sbg_fmi.slave import MAX_STEPS_PER_DO_STEP
from sbg_fmu.stepper import (DIVERGED, N_RUN, R_H_CONTACT, R_MIN_STEPS, R_ORIGIN, R_SLOTS, R_STEPS, R_TIME, TOO_MANY_STEPS,
                             contact_step, run_intervals)

from . import layout as L

F8 = types.float64
I8 = types.int64
F8P = types.CPointer(F8)
I8P = types.CPointer(I8)
FLAGS = dict(no_cpython_wrapper=True, no_cfunc_wrapper=True, _nrt=False, error_model="numpy", cache=True)
"""numba options of every entry and helper here (cached like the kernels: a rebuild loads them)."""
_view = get_cfarray_intrinsic("C", None)
_TWO_PI = 2.0 * np.pi
HARD_LOAD_FACTOR = validity.HARD_LOAD_FACTOR
STEP_BUDGET = MAX_STEPS_PER_DO_STEP
STEPS_RANGE = (float(parameters.STEPS_RANGE[0]), float(parameters.STEPS_RANGE[1]))
(F_OUT, F_NEXT, F_DETAIL) = (0, L.N_OUT, 2 * L.N_OUT)
F_WHICH = F_DETAIL + 3
F_SAVED = F_WHICH + 1
F_Y = F_SAVED + L.N_SNAPSHOT
F_P = F_Y + 4
F_RUN = F_P + N_PARAMS
F_ENDS = F_RUN + N_RUN
F_STATS = F_ENDS + 8
F_ST6 = F_STATS + N_STATS
F_OMEGA_N = F_ST6 + 6
F_WORK = F_OMEGA_N + 1
"""Offsets of the instance block: interface values, the next ones (published when a step succeeds),
three details of the last code and the ``Q_*`` index of the value it concerns (-1: none), the saved snapshot, the state ``y``, the parameter vector, the run
record, one interval's ends and statistics, the statistics fields, omega_n, then the workspace and
the slot buffer (sizes from the mesh data)."""


@intrinsic
def _at(typingctx, pointer, offset):
    """``pointer + offset`` (elements)."""
    def codegen(context, builder, signature, args):
        return builder.gep(args[0], [args[1]])
    return pointer(pointer, types.intp), codegen


@njit(**FLAGS)
def _sizes(d):
    n_coef, n_st, cap = int(d[L.D_N_COEF]), int(d[L.D_N_STAGES]), int(d[L.D_CAPACITY])
    work = n_st * 4 + 5 * 4 + 2 * n_coef + 4
    grid = cap * n_st * (n_coef + 3 + 10) + n_st * n_st + n_st
    return F_WORK + work + grid, cap * n_st * 2


@njit(**FLAGS)
def _tables(d):
    """The mesh tables, the method and its stage fractions over the mesh data."""
    n_coef, n_st = int(d[L.D_N_COEF]), int(d[L.D_N_STAGES])
    fwd_rows, rev_rows = int(d[L.D_FWD_ROWS]), int(d[L.D_REV_ROWS])
    o = L.D_HEADER
    gte = _view(_at(d, o), (2, n_coef))
    o += 2 * n_coef
    rate = _view(_at(d, o), (2, n_coef))
    o += 2 * n_coef
    fwd = _view(_at(d, o), (fwd_rows, n_coef, 4))
    o += fwd_rows * n_coef * 4
    rev = _view(_at(d, o), (rev_rows, n_coef, 4))
    o += rev_rows * n_coef * 4
    a = _view(_at(d, o), (n_st, n_st))
    o += n_st * n_st
    b = _view(_at(d, o), (n_st,))
    o += n_st
    c_stage = _view(_at(d, o), (n_st,))
    tables = MeshTables(gte, rate, ForceLaw(fwd, d[L.D_FWD_WIDTH]), ForceLaw(rev, d[L.D_REV_WIDTH]))
    return tables, Method(a, b), c_stage


@njit(**FLAGS)
def _work(d, f, c):
    """The workspace (no sensitivity columns) and the slot buffer over the instance and cell blocks."""
    n_coef, n_st, cap = int(d[L.D_N_COEF]), int(d[L.D_N_STAGES]), int(d[L.D_CAPACITY])
    o = F_WORK
    k = _view(_at(f, o), (n_st, 4))
    o += n_st * 4
    y_stage = _view(_at(f, o), (4,))
    y_try = _view(_at(f, o + 4), (4,))
    y_end = _view(_at(f, o + 8), (4,))
    y_cross = _view(_at(f, o + 12), (4,))
    y_keep = _view(_at(f, o + 16), (4,))
    o += 20
    w = _view(_at(f, o), (n_coef,))
    dw = _view(_at(f, o + n_coef), (n_coef,))
    o += 2 * n_coef
    grad = _view(_at(f, o), (4,))
    o += 4
    none3 = _view(_at(f, o), (n_st, 4, 0))
    none2 = _view(_at(f, o), (4, 0))
    work = Workspace(k, y_stage, y_try, y_end, y_cross, y_keep, w, dw, none3, none2, none2, grad, none2)
    gw = _view(_at(f, o), (cap, n_st, n_coef))
    o += cap * n_st * n_coef
    ge = _view(_at(f, o), (cap, n_st, 3))
    o += cap * n_st * 3
    cubic = _view(_at(f, o), (cap, n_st, 2, 5))
    o += cap * n_st * 10
    ha = _view(_at(f, o), (n_st, n_st))
    hb = _view(_at(f, o + n_st * n_st), (n_st,))
    cell = _view(c, (cap, n_st, 2))
    return work, GridArrays(gw, ge, cell, cubic, ha, hb)


@njit(**FLAGS)
def _speed_limit(d, f):
    """Largest pinion speed [rpm] whose second fits one doStep's budget (``sbg_fmu.validity.speed_limit``)."""
    run = _view(_at(f, F_RUN), (N_RUN,))
    return STEP_BUDGET * 60.0 / (d[L.D_TEETH] * run[R_MIN_STEPS])


@njit(**FLAGS)
def _detail(f, a, b, c):
    f[F_WHICH] = -1.0
    f[F_DETAIL] = a
    f[F_DETAIL + 1] = b
    f[F_DETAIL + 2] = c


@njit(I8(I8, F8, F8P), **FLAGS)
def sbg_check_parameter(q, value, detail):
    """Code of a value for parameter or input ``q`` (``layout.Q_*``) on its own: the ranges of
    ``sbg_fmu.parameters.validate`` and finiteness; ``detail`` gets the value and the limits."""
    detail[0] = value
    detail[1] = 0.0
    detail[2] = 0.0
    if not np.isfinite(value):
        return L.NOT_FINITE
    if q == L.Q_XI and not 0.0 <= value < 1.0:
        return L.DAMPING_RATIO
    if (q == L.Q_B or q == L.Q_I_P or q == L.Q_I_G) and not value > 0.0:
        return L.POSITIVE
    if q == L.Q_MIN_STEPS or q == L.Q_CONTACT_STEPS:
        if not (STEPS_RANGE[0] <= value <= STEPS_RANGE[1] and value == np.floor(value)):
            detail[0], detail[1], detail[2] = STEPS_RANGE[0], STEPS_RANGE[1], value
            return L.STEPS
    return L.OK


@njit(I8(F8P, F8P), **FLAGS)
def sbg_sizes(d, sizes):
    """The instance block's and the cell block's lengths (elements) for the mesh data ``d``."""
    n_f, n_c = _sizes(d)
    sizes[0] = n_f
    sizes[1] = n_c
    return L.OK


@njit(**FLAGS)
def _input_code(d, f, q, value):
    """Code of input ``q`` at ``value`` for the built model: n_s > 0 in prescribed mode and within the
    speed limit, loads within ``HARD_LOAD_FACTOR`` times the tables' valid torque (a warning past it)."""
    p = _view(_at(f, F_P), (N_PARAMS,))
    if not np.isfinite(value):
        _detail(f, value, 0.0, 0.0)
        return L.NOT_FINITE
    if q == L.Q_N_S:
        if p[P_MODE] == PRESCRIBED:
            if not value > 0.0:
                _detail(f, value, 0.0, 0.0)
                return L.SPEED_SIGN
            limit = _speed_limit(d, f)
            if not abs(value) <= limit:
                run = _view(_at(f, F_RUN), (N_RUN,))
                _detail(f, value, limit, run[R_MIN_STEPS])
                return L.SPEED
        return L.OK
    if d[L.D_FWD_VALID] <= 0.0:
        return L.OK
    load = value * (p[P_R_G] / p[P_R_P]) if q == L.Q_T_M else value
    limit = d[L.D_FWD_VALID] if load >= 0.0 else d[L.D_REV_VALID]
    if abs(load) > HARD_LOAD_FACTOR * limit:
        _detail(f, load, HARD_LOAD_FACTOR, HARD_LOAD_FACTOR * limit)
        return L.LOAD
    if abs(load) > limit:
        _detail(f, load, limit, 0.0)
        return L.LOAD_WARNING
    return L.OK


@njit(I8(F8P, F8P, I8P, I8, F8), **FLAGS)
def sbg_check_input(d, f, c, q, value):
    """Code of input ``q`` (``Q_T_M``, ``Q_T_L``, ``Q_N_S``) at ``value`` for the initialized instance."""
    return _input_code(d, f, q, value)


@njit(**FLAGS)
def _publish(d, f, c, interval, stats_row, initial):
    """Outputs of the current state into the next interface values; True when all are finite."""
    tables, _, _ = _tables(d)
    work, _ = _work(d, f, c)
    y = _view(_at(f, F_Y), (4,))
    p = _view(_at(f, F_P), (N_PARAMS,))
    nxt = _view(_at(f, F_NEXT), (L.N_OUT,))
    st = _view(_at(f, F_ST6), (6,))
    _outputs(y, p, tables, work.w, nxt[:11])
    omega_n = f[F_OMEGA_N]
    nxt[11] = dimensionless_rate(y, p[P_B], omega_n)
    if initial:
        b = nxt[1]
        st[0] = b * b
        st[1] = b
        st[2] = b
        st[3] = 1.0 if nxt[4] == 0.0 else 0.0
        st[4] = 1.0 if nxt[4] == -1.0 else 0.0
    else:
        interval_statistics(stats_row, interval, p[P_B], st)
    nxt[12] = np.sqrt(st[0])
    for j in range(1, 5):
        nxt[12 + j] = st[j]
    nxt[17] = omega_n
    total = 0.0
    for j in range(11):
        total += nxt[j]
    return np.isfinite(total)


@njit(**FLAGS)
def _commit(f):
    for j in range(L.N_OUT):
        f[F_OUT + j] = f[F_NEXT + j]


@njit(I8(F8P, F8P, I8P, F8P), **FLAGS)
def sbg_init(d, f, c, q):
    """Build the model of the parameters ``q`` into the instance block (``Model.__init__`` with the
    slave's inputs): parameter vector, resolution, static-equilibrium start at phase 0, outputs."""
    tables, _, _ = _tables(d)
    work, _ = _work(d, f, c)
    overlap = d[L.D_OVERLAP]
    if 2.0 * q[L.Q_B] <= overlap:
        _detail(f, q[L.Q_B], overlap, overlap / 2.0)
        return L.CLEARANCE
    m_eq, omega_n, damping = derived_constants(d[L.D_R_P], d[L.D_R_G], d[L.D_A], q[L.Q_I_P], q[L.Q_I_G],
                                               q[L.Q_XI], d[L.D_K0], d[L.D_OMEGA_N_FIXED])
    p = _view(_at(f, F_P), (N_PARAMS,))
    fill_parameters(p, q[L.Q_B], damping, m_eq, q[L.Q_I_P], q[L.Q_I_G], d[L.D_R_P], d[L.D_R_G], d[L.D_A],
                    d[L.D_TEETH], FREE if q[L.Q_MODE] == 1.0 else PRESCRIBED, q[L.Q_RELATIVE])
    f[F_OMEGA_N] = omega_n
    run = _view(_at(f, F_RUN), (N_RUN,))
    for j in range(N_RUN):
        run[j] = 0.0
    run[R_MIN_STEPS] = q[L.Q_MIN_STEPS]
    run[R_H_CONTACT] = contact_step(np.sqrt(d[L.D_K_MAX] / m_eq), q[L.Q_CONTACT_STEPS])
    run[R_TIME] = q[L.Q_START_TIME]
    p[P_T_M] = q[L.Q_T_M]
    p[P_T_L] = q[L.Q_T_L]
    p[P_OMEGA] = q[L.Q_N_S] * 2.0 * np.pi / 60.0
    for qi in (L.Q_T_M, L.Q_T_L, L.Q_N_S):
        code = _input_code(d, f, qi, q[qi])
        if code != L.OK and code != L.LOAD_WARNING:
            f[F_WHICH] = qi
            return code
    y = _view(_at(f, F_Y), (4,))
    y[0] = static_dte(q[L.Q_T_M], 0.0, p, tables, work.w)
    y[1] = 0.0
    y[2] = 0.0
    y[3] = p[P_OMEGA]
    stats = _view(_at(f, F_STATS), (N_STATS,))
    _publish(d, f, c, 0.0, stats, True)
    _commit(f)
    return L.OK


@njit(**FLAGS)
def _snapshot(f, dst):
    """Model state (``Model.get_state`` layout) and interface values into ``dst``."""
    y = _view(_at(f, F_Y), (4,))
    p = _view(_at(f, F_P), (N_PARAMS,))
    run = _view(_at(f, F_RUN), (N_RUN,))
    for j in range(4):
        dst[j] = y[j]
    dst[4] = run[R_TIME]
    dst[5] = run[R_STEPS]
    dst[6] = p[P_T_M]
    dst[7] = p[P_T_L]
    dst[8] = p[P_OMEGA]
    dst[9] = run[R_SLOTS]
    dst[10] = run[R_ORIGIN]
    for j in range(L.N_OUT):
        dst[L.N_STATE + j] = f[F_OUT + j]


@njit(**FLAGS)
def _restore(f, src):
    """Inverse of :func:`_snapshot` (``Model.set_state``); False (nothing changed) for a bad snapshot."""
    for j in range(L.N_STATE):
        if not np.isfinite(src[j]):
            return False
    if not (0.0 <= src[9] <= MAX_SLOTS_PER_PERIOD and src[9] == np.floor(src[9])):
        return False
    y = _view(_at(f, F_Y), (4,))
    p = _view(_at(f, F_P), (N_PARAMS,))
    run = _view(_at(f, F_RUN), (N_RUN,))
    run[R_SLOTS] = src[9]
    run[R_ORIGIN] = src[10]
    for j in range(4):
        y[j] = src[j]
    run[R_TIME] = src[4]
    run[R_STEPS] = np.floor(src[5])
    p[P_T_M] = src[6]
    p[P_T_L] = src[7]
    p[P_OMEGA] = src[8]
    for j in range(L.N_OUT):
        f[F_OUT + j] = src[L.N_STATE + j]
    return True


@njit(I8(F8P, F8P, I8P, F8P), **FLAGS)
def sbg_get_state(d, f, c, dst):
    """The snapshot (``layout.N_SNAPSHOT`` values) of the instance into ``dst``."""
    _snapshot(f, dst)
    return L.OK


@njit(I8(F8P, F8P, I8P, F8P), **FLAGS)
def sbg_set_state(d, f, c, src):
    """Restore a snapshot of :func:`sbg_get_state`; ``STATE`` (nothing changed) if it is not one."""
    return L.OK if _restore(f, src) else L.STATE


@njit(I8(F8P, F8P, I8P, F8, F8, F8, F8), **FLAGS)
def sbg_step(d, f, c, t_m, t_l, n_s, interval):
    """One communication step of ``interval`` [s] at the inputs (``SBGMesh.step``): ``BUDGET``,
    ``DIVERGED`` or ``RUNAWAY`` leave the state and the interface values as they were."""
    tables, method, c_stage = _tables(d)
    work, buffer = _work(d, f, c)
    saved = _view(_at(f, F_SAVED), (L.N_SNAPSHOT,))
    _snapshot(f, saved)
    y = _view(_at(f, F_Y), (4,))
    p = _view(_at(f, F_P), (N_PARAMS,))
    run = _view(_at(f, F_RUN), (N_RUN,))
    ends = _view(_at(f, F_ENDS), (2, 4))
    stats = _view(_at(f, F_STATS), (1, N_STATS))
    p[P_T_M] = t_m
    p[P_T_L] = t_l
    p[P_OMEGA] = n_s * 2.0 * np.pi / 60.0
    status, _, n = run_intervals(y, interval, 0, 1, STEP_BUDGET, p, tables, method, c_stage, buffer, work, ends,
                                 stats, run)
    code = L.OK
    if status == TOO_MANY_STEPS:
        _detail(f, n, STEP_BUDGET, 0.0)
        code = L.BUDGET
    elif status == DIVERGED:
        _detail(f, run[R_TIME], interval, 0.0)
        code = L.DIVERGED
    elif status != 0:
        _detail(f, n, 0.0, 0.0)
        code = L.DIVERGED
    elif not _publish(d, f, c, interval, stats[0], False):
        _detail(f, run[R_TIME], interval, 0.0)
        code = L.DIVERGED
    elif p[P_MODE] == FREE:
        rpm = f[F_NEXT + 7] * 60.0 / _TWO_PI
        limit = _speed_limit(d, f)
        if not abs(rpm) <= limit:
            _detail(f, rpm, limit, 0.0)
            code = L.RUNAWAY
    if code != L.OK:
        _restore(f, saved)
        return code
    _commit(f)
    return L.OK


ENTRIES = (sbg_sizes, sbg_check_parameter, sbg_check_input, sbg_init, sbg_step, sbg_get_state, sbg_set_state)
"""The entry points the C layer calls (one compiled signature each)."""


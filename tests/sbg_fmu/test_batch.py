"""The batch kernel (sbg_fmu.batch) against the single-point stepper (Model.advance)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sbg_fmu import Model, ModelConfig, batch, lane_sweep
from sbg_fmu.equations import P_OMEGA

LANES = ((89.5, 2.0), (179.04, 2.34), (89.5, 2.25))
"""(T_m [N m], omega_m/omega_n) per lane: chaotic with separation (many split steps), contact, 2T."""
DATA_SET = "paper_study_gte"


def _model(torque):
    return Model(ModelConfig(data_set=DATA_SET, reference_torque=torque), torque=torque)


@pytest.fixture(scope="module")
def setup():
    models = [_model(t) for t, _ in LANES]
    for m, (_, r) in zip(models, LANES):
        m.set_inputs(n_s=m.gear.omega_ratio_to_rpm(r))
    arrays = models[0].kernel_arrays()
    tables = (arrays.tables, arrays.method)  # the MeshTables and Method every lane shares
    period = [m.mesh_period() for m in models]
    slots = {batch.grid_slots(m.gear.teeth_pinion, m.kernel_arrays().p[P_OMEGA], p / m.step_count(p))
             for m, p in zip(models, period)}
    assert len(slots) == 1  # the lanes share one grid: that is what the batch kernel is for
    g = slots.pop()
    return models, tables, period, g


def _lane_arrays(models, tables, g):
    """``(y, lanes)``: the models' states and a :class:`batch.Lanes` of them on the grid of ``g`` slots."""
    n = len(models)
    y = np.array([m.y.copy() for m in models])
    p = np.ascontiguousarray([m.kernel_arrays().p.copy() for m in models])
    mesh, method = tables
    lw = batch.lane_work(n, g, models[0].method, (mesh.gte.shape[1] - 1) // 2)
    table = batch.slot_table(mesh.gte, mesh.gte_rate, method.a, g)
    return y, batch.Lanes(y, p, np.zeros(n, dtype=np.int64), table, mesh, method, lw, 1e3)


def test_batch_lanes_equal_model_advance_bit_for_bit(setup):
    """Transient interval then recorded periods: every lane's state and Poincaré samples equal the
    single-point stepper's exactly, across torques and speeds on one shared slot table."""
    models, tables, period, g = setup
    y, group = _lane_arrays(models, tables, g)
    status = group.status
    n = len(models)
    interval = [100 * t for t in period]
    steps = np.array([m.step_count(i) for m, i in zip(models, interval)], dtype=np.int64)
    h = np.array([i / s for i, s in zip(interval, steps)])
    lanes = np.arange(n, dtype=np.int64)
    batch.advance_lanes(lanes, group, h, steps)
    assert status.tolist() == [batch.OK] * n
    for m, i in zip(models, interval):
        m.advance(i)
    np.testing.assert_array_equal(y, np.array([m.y for m in models]))
    record = 12
    steps = np.array([m.step_count(t) for m, t in zip(models, period)], dtype=np.int64)
    h = np.array([t / s for t, s in zip(period, steps)])
    poincare = np.zeros((n, record, 2))
    acc = np.zeros((n, batch.N_ACC))
    omega_n = np.array([m.gear.omega_n for m in models])
    batch.record_lanes(lanes, group, h, steps, record, batch.Record(omega_n, poincare, acc))
    assert status.tolist() == [batch.OK] * n
    for lane, (m, t) in enumerate(zip(models, period)):
        ref = np.empty((record, 2))
        for k in range(record):
            m.advance(t)
            ref[k] = m.y[0] / m.gear.half_backlash, m.dimensionless_rate()
        np.testing.assert_array_equal(poincare[lane], ref)
    np.testing.assert_array_equal(y, np.array([m.y for m in models]))


def test_sweep_step_lanes_equals_the_model_advance_calls_of_a_sweep_point(setup):
    """One compiled call per sweep point (transient intervals, then recorded periods) reproduces the
    Model.advance calls it stands for bit for bit: states, Poincaré samples, and the statistics of
    record_lanes."""
    models, tables, period, g = setup
    y, group = _lane_arrays(models, tables, g)
    status = group.status
    n = len(models)
    sizes = (100, 37)
    chunk_steps = np.array([[m.step_count(c * t) for c in sizes] for m, t in zip(models, period)], dtype=np.int64)
    chunk_h = np.array([[c * t / k for c, k in zip(sizes, ks)] for t, ks in zip(period, chunk_steps)])
    steps = np.array([m.step_count(t) for m, t in zip(models, period)], dtype=np.int64)
    h = np.array([t / k for t, k in zip(period, steps)])
    record = 9
    poincare = np.zeros((n, record, 2))
    acc = np.zeros((n, batch.N_ACC))
    omega_n = np.array([m.gear.omega_n for m in models])
    lanes = np.arange(n, dtype=np.int64)
    lane_sweep.sweep_step_lanes(lanes, group, lane_sweep.Schedule(chunk_steps, chunk_h, steps, h, record),
                                batch.Record(omega_n, poincare, acc), lane_sweep.Settling(0.0, 0),
                                lane_sweep.settle_work(n))
    assert status.tolist() == [batch.OK] * n
    # the same lanes through the per-interval calls
    y2, group2 = _lane_arrays([_model(t) for t, _ in LANES], tables, g)
    y2[:] = np.array([m.y for m in models])
    group2 = group2._replace(p=group.p)
    for c in range(len(sizes)):
        batch.advance_lanes(lanes, group2, chunk_h[:, c].copy(), chunk_steps[:, c].copy())
    poincare2, acc2 = np.zeros_like(poincare), np.zeros_like(acc)
    batch.record_lanes(lanes, group2, h, steps, record, batch.Record(omega_n, poincare2, acc2))
    np.testing.assert_array_equal(y, y2)
    np.testing.assert_array_equal(poincare, poincare2)
    np.testing.assert_array_equal(acc, acc2)
    for lane, (m, t) in enumerate(zip(models, period)):
        for c in sizes:
            m.advance(c * t)
        ref = np.empty((record, 2))
        for k in range(record):
            m.advance(t)
            ref[k] = m.y[0] / m.gear.half_backlash, m.dimensionless_rate()
        np.testing.assert_array_equal(poincare[lane], ref)
    np.testing.assert_array_equal(y, np.array([m.y for m in models]))


def test_batch_step_end_statistics_equal_a_step_by_step_run(setup):
    """Mean and standard deviation of lambda over the step ends equal those of the same run made
    one Model.advance per step (rounding-level agreement: the phase of each call is re-planned)."""
    _, tables, _, g = setup
    torque, ratio = LANES[0]
    lane_model, ref_model = _model(torque), _model(torque)
    for m in (lane_model, ref_model):
        m.set_inputs(n_s=m.gear.omega_ratio_to_rpm(ratio))
        m.advance(50 * m.mesh_period())
    y, group = _lane_arrays([lane_model], tables, g)
    t = lane_model.mesh_period()
    steps = np.array([lane_model.step_count(t)], dtype=np.int64)
    h = np.array([t / steps[0]])
    record = 5
    acc = np.zeros((1, batch.N_ACC))
    batch.record_lanes(np.zeros(1, dtype=np.int64), group, h, steps, record,
                       batch.Record(np.array([lane_model.gear.omega_n]), np.zeros((1, record, 2)), acc))
    samples = []
    for _ in range(record * steps[0]):
        ref_model.advance(t / steps[0])
        samples.append(ref_model.y[0])
    samples = np.array(samples)
    n = acc[0, batch.AC_N_END]
    assert n == samples.size
    mean = acc[0, batch.AC_REF] + acc[0, batch.AC_SUM_END] / n
    std = math.sqrt(acc[0, batch.AC_SUM_SQ_END] / n - (acc[0, batch.AC_SUM_END] / n) ** 2)
    b = lane_model.gear.half_backlash
    assert abs(mean - samples.mean()) < 1e-9 * b
    assert abs(std - samples.std()) < 1e-9 * b
    assert std > 0.1 * b  # a real oscillation, not a fixed point


def test_lane_off_the_phase_grid_is_reported_not_integrated(setup):
    """A lane whose start phase lies a third of a slot off the grid gets OFF_GRID and is left as it was."""
    models, tables, period, g = setup
    y, group = _lane_arrays(models[:1], tables, g)
    status = group.status
    y[0, 2] = (2 * math.pi / g / 3) / models[0].gear.teeth_pinion
    before = y.copy()
    steps = np.array([models[0].step_count(period[0])], dtype=np.int64)
    batch.advance_lanes(np.zeros(1, dtype=np.int64), group, np.array([period[0] / steps[0]]), steps)
    assert status[0] == batch.OFF_GRID
    np.testing.assert_array_equal(y[:, :3], before[:, :3])


def test_grid_slots_rejects_a_step_that_does_not_divide_the_mesh_period(setup):
    models, _, period, g = setup
    m = models[0]
    omega = m.kernel_arrays().p[P_OMEGA]
    assert batch.grid_slots(m.gear.teeth_pinion, omega, period[0] / g) == g
    assert batch.grid_slots(m.gear.teeth_pinion, omega, period[0] / (g + 0.5)) == 0

"""The atlas against independent references: sbg sweep, continuation, the LLE sign, coexistence.

Test grids (documented in docs/atlas.md): data set ``paper_study_gte`` at 89.5 N m over
omega_m/omega_n 1.9-2.5 on the paper's per-torque omega_n (adaptive MS, the data set's options: GTE
mean kept): first doubling near 2.46, 4T near 2.25, chaos at about 2.22, a 3T window with backside
contact over about 2.04-2.20 and chaos again below it; and ``paper`` at 179.04 N m
over 1.0-1.15 (the softening jump near 1.1, where forward and backward sweeps disagree).
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from harness.atlas import AtlasGrid, AtlasOptions, Axis, run_atlas
from harness.spec import ModelSpec
from harness.continuation import ContinuationOptions, PeriodMap, continue_branch, shoot
from harness.sweep import SweepSpec, run_sweep
from sbg_fmu import Model, ModelConfig
from sbg_fmu.simulate import run_at_speed

LOW = dict(data_set="paper_study_gte", torque=89.5)


@pytest.fixture(scope="module")
def low_torque_row():
    """One row at 89.5 N m, 1.9-2.5 in steps of 0.025, with the LLE."""
    grid = AtlasGrid(Axis("omega_ratio", 1.9, 2.5, 25), Axis("torque", 89.5, 89.5, 1), data_set=LOW["data_set"])
    options = AtlasOptions(transient=600, record=200, lle=True, lle_periods=400, keep_poincare=200)
    return grid, options, run_atlas(grid, options)


@pytest.mark.parametrize("direction", ["forward", "backward"])
def test_atlas_row_equals_sbg_sweep_at_that_torque(low_torque_row, direction):
    """Same regime and period at every point; Poincaré points within 1e-8 b where the periods agree."""
    grid, options, ds = low_torque_row
    xs = grid.x.values()
    spec = SweepSpec(ModelSpec(torque=89.5, data_set=LOW["data_set"], backend="direct"), direction,
                     float(xs[0]), float(xs[-1]), 0.025, options.transient, options.record)
    sweep = run_sweep(spec)
    row = ds.isel(torque=0).sel(direction=direction)
    regimes = {int(k): v for k, v in json.loads(ds.attrs["regime_codes"]).items()}
    compared = 0
    for point in sweep.points:
        at = row.sel(omega_ratio=point.omega_ratio)
        assert regimes[int(at.regime)] == point.regime, point.omega_ratio
        assert int(at.period) == point.period, point.omega_ratio
        if point.period > 0:
            ours = np.column_stack([at.poincare_dte_bar.values, at.poincare_dte_bar_rate.values])
            assert np.max(np.abs(ours - point.poincare[:, :2])) <= 1e-8
            compared += 1
    assert compared >= 3


def test_lle_sign_agrees_with_the_regime_on_95_percent_of_points(low_torque_row):
    """LLE > 0 where chaotic, <= 0 within its uncertainty where periodic (both directions)."""
    _, _, ds = low_torque_row
    regime, lle, err = ds.regime.values.ravel(), ds.lle_per_period.values.ravel(), ds.lle_error.values.ravel()
    periodic, chaotic = regime == 0, regime == 2
    assert periodic.sum() >= 5 and chaotic.sum() >= 5  # the window has both
    agree = (periodic & (lle <= err)) | (chaotic & (lle > 0.0))
    assert agree.sum() >= 0.95 * (periodic | chaotic).sum()


def test_period_doubling_from_continuation_within_one_grid_step_of_the_atlas(low_torque_row):
    """The first doubling of the period-1 branch, located by pseudo-arclength continuation, lies within one
    grid step of where the atlas's backward row turns from 1T to 2T."""
    grid, _, ds = low_torque_row
    row = ds.isel(torque=0).sel(direction="backward")
    xs, period = row.omega_ratio.values, row.period.values
    ones = [i for i in range(xs.size - 1) if period[i + 1] == 1 and period[i] == 2]
    assert ones, "no 1T -> 2T change in the backward row"
    change = 0.5 * (xs[ones[-1]] + xs[ones[-1] + 1])
    model = Model(ModelConfig(data_set=LOW["data_set"], reference_torque=89.5), torque=89.5)
    pmap = PeriodMap(model)
    start = float(xs[-1])
    orbit = shoot(pmap, run_at_speed(model, start, transient=2000, record=2).poincare[-1], 1, ratio=start)
    branch = continue_branch(pmap, orbit, (start, float(xs[0])), ContinuationOptions(), direction=-1.0)
    pds = [b for b in branch.bifurcations if b.kind == "period_doubling"]
    assert pds
    step = xs[1] - xs[0]
    assert abs(pds[0].ratio - change) <= step


def test_bistable_point_coexistence_fractions_are_both_nonzero():
    """179.04 N m, data set paper, softening jump near 1.1: where the forward and backward rows disagree the
    seeded initial conditions reach both attractors."""
    grid = AtlasGrid(Axis("omega_ratio", 1.0, 1.15, 4), Axis("torque", 179.04, 179.04, 1))
    ds = run_atlas(grid, AtlasOptions(initial_conditions=8, seed=1, keep_poincare=8))
    cont = ds.continuation_attractor.isel(torque=0).values
    bistable = np.nonzero(cont[0] != cont[1])[0]
    assert bistable.size >= 1
    for i in bistable:
        frac = ds.attractor_fraction.isel(torque=0).values[i]
        assert int(ds.n_attractors.isel(torque=0).values[i]) == 2
        assert frac[0] > 0.0 and frac[1] > 0.0
        assert abs(frac[0] + frac[1] - 1.0) < 1e-12


@pytest.mark.parametrize("jumps", [0, 4])
@pytest.mark.parametrize("direction", ["forward", "backward"])
def test_settled_atlas_row_has_the_sweeps_regimes_and_orbits(low_torque_row, direction, jumps):
    """With ``settle_tol`` (transients ended on settled orbits) the row keeps the sweep's regime and
    period at every point except those reached through an aperiodic point after a settled one (the
    settled point's state differs from the sweep's by up to the bound, and a chaotic trajectory does
    not keep such a difference small: measured with jumps, the forward point at 2.0 comes out 44T
    and backward 2.25 4T where the sweep's are chaotic), and where
    the periods agree each orbit (its Poincaré samples up
    to a shift by whole mesh periods, the orbit's phase) lies within 1e-8 b of the sweep's. The
    orbits are compared where the sweep's own record has converged (its period-P returns agree to
    1e-9 b): the forward 16T point at 1.95 has not in 600 periods (returns 3e-6 b apart, 1.5e-5 b
    from the orbit of a 3000-period transient, which the jumping run matches to 3e-11 b)."""
    grid, options, full = low_torque_row
    settled = run_atlas(grid, AtlasOptions(transient=options.transient, record=options.record,
                                           keep_poincare=options.keep_poincare, settle_tol=1e-10,
                                           settle_jumps=jumps))
    a, b = (ds.isel(torque=0).sel(direction=direction) for ds in (full, settled))
    assert np.sum(b.transient_periods.values < options.transient) >= 10
    order = range(a.omega_ratio.size) if direction == "forward" else range(a.omega_ratio.size - 1, -1, -1)
    perturbed, through_chaos, compared = False, False, 0
    for i in order:
        period = int(a.period.values[i])
        through_chaos = through_chaos or (perturbed and period == 0)
        perturbed = perturbed or int(b.transient_periods.values[i]) < options.transient
        if not through_chaos:
            assert int(b.regime.values[i]) == int(a.regime.values[i]) and int(b.period.values[i]) == period
        if period == 0 or int(b.period.values[i]) != period:
            continue
        pa, pb = (np.column_stack([d.poincare_dte_bar.values[i], d.poincare_dte_bar_rate.values[i]]) for d in (a, b))
        if np.max(np.abs(pa[period:] - pa[:-period])) > 1e-9:
            continue
        shift = min(np.max(np.abs(pa[:-period] - pb[s:pb.shape[0] - period + s])) for s in range(period))
        assert shift <= 1e-8, float(a.omega_ratio.values[i])
        compared += 1
    assert compared >= 9

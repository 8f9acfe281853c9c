"""Figures of continuation results (matplotlib, Agg): branches over sweep bifurcation diagrams.

Plotting only: the functions take results and arrays and draw; nothing here computes.
"""
from __future__ import annotations

import numpy as np

MARKERS = {"period_doubling": ("o", "tab:red"), "fold": ("s", "tab:blue"), "branch_point": ("^", "tab:green")}


def _segments(stable: np.ndarray):
    """Index ranges ``(i0, i1, stable)`` of constant stability, overlapping by one point."""
    edges = np.nonzero(np.diff(stable.astype(int)))[0] + 1
    bounds = np.concatenate([[0], edges, [stable.size]])
    for i0, i1 in zip(bounds[:-1], bounds[1:]):
        yield i0, min(i1 + 1, stable.size), bool(stable[i0])


def draw_branches(ax, branches, component: int = 0, sweep_ratios=None, sweep_points=None):
    """Draw branches (stable solid, unstable dashed) and their bifurcations on ``ax``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    branches : sequence of Branch
        Continuation results (:func:`harness.continuation.continue_branch`).
    component : int
        0 for ``lambda/b``, 1 for ``lambda_bar'`` [-] (Eq. 10).
    sweep_ratios : numpy.ndarray, shape (m,), optional
        Sweep speeds ``omega_m/omega_n`` [-].
    sweep_points : numpy.ndarray, shape (m, k, 2), optional
        Poincaré samples of the sweep at each speed (:func:`sbg_fmu.simulate.run_at_speed`).
    """
    if sweep_ratios is not None and sweep_points is not None:
        pts = np.asarray(sweep_points)
        x = np.repeat(np.asarray(sweep_ratios), pts.shape[1])
        ax.plot(x, pts[:, :, component].ravel(), ".", ms=1.5, color="0.45", label="sweep (Poincaré)")
    colors = ["k", "tab:purple", "tab:orange", "tab:cyan", "tab:olive"]
    for branch in branches:
        color = colors[int(np.log2(branch.period_n)) % len(colors)] if branch.period_n > 0 else "k"
        x = branch.values
        for i0, i1, stable in _segments(branch.stable):
            ax.plot(x[i0:i1], branch.z[i0:i1, component], "-" if stable else "--", color=color, lw=1.2)
        for b in branch.bifurcations:
            marker, mcolor = MARKERS[b.kind]
            value = b.ratio if branch.parameter == "ratio" else b.torque
            ax.plot([value], [b.z[component]], marker, color=mcolor, ms=5, mfc="none")
    ax.set_xlabel(r"$\omega_m/\omega_n$" if not branches or branches[0].parameter == "ratio" else r"$T_m$ [N m]")
    ax.set_ylabel(r"$\bar\lambda$" if component == 0 else r"$\bar\lambda'$")


def branch_figure(branches, sweep_ratios=None, sweep_points=None, title: str = ""):
    """Two-panel figure (``lambda/b`` and ``lambda_bar'``) of branches over an optional sweep."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 7.0), sharex=True)
    for component, ax in enumerate(axes):
        draw_branches(ax, branches, component, sweep_ratios, sweep_points)
    axes[0].set_xlabel("")
    axes[0].set_title(title + "  (solid stable, dashed unstable; o PD, □ fold)", fontsize=9)
    fig.tight_layout()
    return fig

"""Figures of an atlas dataset: regime map, LLE map, coexistence map, bifurcation strips.

Plotting only: every function takes the :class:`xarray.Dataset` of
:func:`harness.atlas.run_atlas` and draws it; nothing is computed here beyond
picking classes for the colours.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402

from .engine import REGIMES  # noqa: E402

CLASSES = ("1T", "2T", "3T", "4T", "8T", "other nT", "quasi-periodic", "chaotic", "aperiodic", "unbounded")
COLOURS = ("#d9d9d9", "#9ecae1", "#c7e9c0", "#3182bd", "#08519c", "#74c476", "#fdae6b", "#d62728", "#9467bd",
           "#000000")


def regime_class(regime: np.ndarray, period: np.ndarray) -> np.ndarray:
    """Index into :data:`CLASSES` of each point."""
    cls = np.full(regime.shape, CLASSES.index("other nT"))
    periodic = regime == REGIMES.index("periodic")
    for n, name in ((1, "1T"), (2, "2T"), (3, "3T"), (4, "4T"), (8, "8T")):
        cls[periodic & (period == n)] = CLASSES.index(name)
    for name in ("quasi-periodic", "chaotic", "aperiodic", "unbounded"):
        cls[regime == REGIMES.index(name)] = CLASSES.index(name)
    return cls


def _axes(ds):
    xd, yd = ds.regime.dims[2], ds.regime.dims[0]
    return xd, yd, ds[xd].values, ds[yd].values


def _label(ds, name):
    v = ds[name]
    return f"{v.attrs.get('long_name', name)} [{v.attrs.get('units', '')}]"


def _mesh(ax, x, y, values, **kw):
    if len(y) == 1:
        y = np.array([y[0] * 0.99, y[0] * 1.01]) if y[0] else np.array([-0.5, 0.5])
        values = np.repeat(values, 2, axis=0)
    return ax.pcolormesh(x, y, values, shading="nearest", **kw)


def _contact_overlay(ax, ds, d, x, y):
    if len(y) < 2 or len(x) < 2:
        return
    for name, style in (("separation_fraction", "-"), ("backside_fraction", "--")):
        field = np.nan_to_num(ds[name].isel(direction=d).values, nan=0.0)
        if field.max() > 0.0:
            ax.contour(x, y, (field > 0.0).astype(float), levels=[0.5], colors="k", linewidths=0.7,
                       linestyles=style)


def regime_map(ds, title: str = ""):
    """Forward and backward continuation side by side; contours: separation (solid), backside (dashed)."""
    xd, yd, x, y = _axes(ds)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True, constrained_layout=True)
    cmap, norm = ListedColormap(COLOURS), BoundaryNorm(np.arange(len(CLASSES) + 1) - 0.5, len(CLASSES))
    for d, ax in enumerate(axes):
        cls = regime_class(ds.regime.isel(direction=d).values, ds.period.isel(direction=d).values)
        m = _mesh(ax, x, y, cls, cmap=cmap, norm=norm)
        _contact_overlay(ax, ds, d, x, y)
        ax.set_title(f"{ds.direction.values[d]} continuation")
        ax.set_xlabel(_label(ds, xd))
    axes[0].set_ylabel(_label(ds, yd))
    bar = fig.colorbar(m, ax=axes, ticks=range(len(CLASSES)))
    bar.ax.set_yticklabels(CLASSES)
    fig.suptitle(title or "regime map")
    return fig


def contact_map(ds, direction: str = "backward", title: str = ""):
    """Separation fraction of one continuation direction; dashed contour: backside contact."""
    xd, yd, x, y = _axes(ds)
    sep = ds.separation_fraction.sel(direction=direction).values
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    m = _mesh(ax, x, y, sep, cmap="magma_r", vmin=0.0, vmax=max(float(np.nanmax(sep)), 1e-3))
    fig.colorbar(m, ax=ax, label="fraction of time without contact [-]")
    back = np.nan_to_num(ds.backside_fraction.sel(direction=direction).values, nan=0.0)
    if len(x) > 1 and len(y) > 1 and back.max() > 0.0:
        ax.contour(x, y, (back > 0.0).astype(float), levels=[0.5], colors="tab:cyan", linestyles="--")
    ax.set_xlabel(_label(ds, xd))
    ax.set_ylabel(_label(ds, yd))
    ax.set_title(title or f"contact loss ({direction} continuation); dashed: backside contact")
    return fig


def lle_map(ds, direction: str = "backward", title: str = ""):
    """Largest Lyapunov exponent per mesh period of one continuation direction."""
    xd, yd, x, y = _axes(ds)
    lle = ds.lle_per_period.sel(direction=direction).values
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    lim = max(float(np.nanmax(np.abs(lle))) if np.isfinite(lle).any() else 1.0, 1e-3)
    m = _mesh(ax, x, y, lle, cmap="RdBu_r", vmin=-lim, vmax=lim)
    fig.colorbar(m, ax=ax, label="LLE per mesh period [-]")
    ax.set_xlabel(_label(ds, xd))
    ax.set_ylabel(_label(ds, yd))
    ax.set_title(title or f"largest Lyapunov exponent ({direction} continuation)")
    return fig


def coexistence_map(ds, title: str = ""):
    """Distinct attractors per point; dots where forward and backward continuation disagree."""
    xd, yd, x, y = _axes(ds)
    n = ds.n_attractors.values
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    top = max(int(n.max()), 2)
    m = _mesh(ax, x, y, n, cmap=plt.get_cmap("viridis", top), vmin=0.5, vmax=top + 0.5)
    fig.colorbar(m, ax=ax, label="distinct attractors", ticks=range(1, top + 1))
    hyst = ds.continuation_attractor.isel(direction=0).values != ds.continuation_attractor.isel(direction=1).values
    yy, xx = np.nonzero(hyst)
    ax.plot(x[xx], y[yy], "w.", ms=3, label="forward != backward")
    if hyst.any():
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel(_label(ds, xd))
    ax.set_ylabel(_label(ds, yd))
    ax.set_title(title or "coexisting attractors")
    return fig


def bifurcation_strip(ds, value: float, title: str = ""):
    """Poincaré samples of lambda/b along the speed axis for the row nearest ``value``."""
    xd, yd, x, _ = _axes(ds)
    row = ds.sel({yd: value}, method="nearest")
    fig, ax = plt.subplots(figsize=(8, 3.6), constrained_layout=True)
    for d, (colour, mark) in enumerate((("tab:blue", "."), ("tab:red", "x"))):
        pts = row.poincare_dte_bar.isel(direction=d).values
        xs = np.repeat(x[:, None], pts.shape[1], axis=1)
        ax.plot(xs.ravel(), pts.ravel(), mark, color=colour, ms=1.5, label=str(ds.direction.values[d]))
    ax.set_xlabel(_label(ds, xd))
    ax.set_ylabel("lambda/b on the section [-]")
    ax.legend(markerscale=6, fontsize=8)
    ax.set_title(title or f"bifurcation strip at {yd} = {float(row[yd]):.6g} {ds[yd].attrs.get('units', '')}")
    return fig


def write_figures(ds, folder, strips=(), maps: bool = True, prefix: str = "atlas") -> list[Path]:
    """Write the maps (``maps``) and the strips of the rows nearest ``strips`` as PNG files."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    figures = []
    if maps:
        figures += [(f"{prefix}_regimes.png", regime_map(ds)), (f"{prefix}_coexistence.png", coexistence_map(ds)),
                    (f"{prefix}_contact.png", contact_map(ds))]
        if np.isfinite(ds.lle_per_period.values).any():
            figures.append((f"{prefix}_lle.png", lle_map(ds)))
    for v in strips:
        figures.append((f"{prefix}_strip_{v:g}.png", bifurcation_strip(ds, v)))
    written = []
    for name, fig in figures:
        fig.savefig(folder / name, dpi=110)
        plt.close(fig)
        written.append(folder / name)
    return written

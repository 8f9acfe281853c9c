"""Figures from analysis results (matplotlib, Agg; no pyplot state).

Every function takes results computed elsewhere and returns a
:class:`matplotlib.figure.Figure`; :func:`save` writes one to disk. Nothing
here computes an estimate.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .correlation import D2Estimate
from .dimension import FNNCurve
from .embedding import DelayCurve
from .lyapunov import DivergenceCurve, LyapunovEstimate


def _figure(width: float = 5.0, height: float = 4.0):
    fig = Figure(figsize=(width, height), dpi=120, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot(1, 1, 1)


def recurrence_plot_figure(image: np.ndarray, n_points: int, title: str = "Recurrence plot"):
    """Draw a block-density RP image (:func:`harness.analysis.recurrence.recurrence_image`).

    The grey scale saturates at the 99th percentile of the block densities so
    that sparse recurrence structure stays visible next to the dense band
    around the line of identity.
    """
    fig, ax = _figure(5.0, 5.0)
    top = float(np.quantile(image, 0.99)) if image.size else 1.0
    ax.imshow(image, cmap="Greys", origin="lower", extent=(0, n_points, 0, n_points),
              vmin=0.0, vmax=max(top, 1e-12), interpolation="nearest")
    ax.set_xlabel("i [samples]")
    ax.set_ylabel("j [samples]")
    ax.set_title(title)
    return fig


def ami_figure(curve: DelayCurve, delay: int | None = None):
    """AMI (or autocorrelation) against delay, with the chosen delay marked."""
    fig, ax = _figure()
    ax.plot(curve.lags, curve.values, "-k")
    if delay is not None:
        ax.axvline(delay, color="tab:red", ls="--", label=f"delay = {delay}")
        ax.legend()
    ax.set_xlabel("delay [samples]")
    ax.set_ylabel(f"I(tau) [{curve.unit}]")
    return fig


def fnn_figure(curve: FNNCurve, threshold: float = 0.10):
    """False-neighbour fraction against m, with the threshold line."""
    fig, ax = _figure()
    ax.plot(curve.dims, 100 * curve.fraction, "o-k")
    ax.axhline(100 * threshold, color="tab:red", ls="--", label=f"{100 * threshold:.0f} %")
    ax.set_xlabel("embedding dimension m")
    ax.set_ylabel("false nearest neighbours [%]")
    ax.legend()
    return fig


def divergence_figure(curve: DivergenceCurve, estimate: LyapunovEstimate | None = None):
    """Divergence curve, with the fitted line over its region."""
    fig, ax = _figure()
    ax.plot(curve.steps, curve.log_divergence, "-k", label=curve.method)
    if estimate is not None:
        reg = estimate.fit.region
        k = curve.steps[reg.start:reg.stop]
        ax.plot(k, estimate.fit.slope * k + estimate.fit.intercept, "-", color="tab:red", lw=2,
                label=f"slope {estimate.per_sample:.4g} /sample")
        ax.legend()
    ax.set_xlabel("k [samples]")
    ax.set_ylabel("<ln divergence>")
    return fig


def slopes_figure(estimate: D2Estimate):
    """Local slopes d ln C / d ln r for every m, with the plateau band."""
    fig, ax = _figure()
    radii = estimate.sums[0].radii
    for m, s in zip(estimate.dims, estimate.slopes):
        ax.semilogx(radii, s, "-", label=f"m = {m}")
    ax.axvspan(estimate.r_low, estimate.r_high, color="tab:red", alpha=0.15)
    ax.axhline(estimate.value, color="tab:red", ls="--",
               label=f"D2 = {estimate.value:.3f} ± {estimate.uncertainty:.3f}")
    ax.set_xlabel("r")
    ax.set_ylabel("local slope")
    ax.legend(fontsize=7)
    return fig


def save(fig, path) -> Path:
    """Write ``fig`` as PNG to ``path`` (parents created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path

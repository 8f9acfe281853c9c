"""Figures of sweeps and traces (matplotlib, Agg; PNG and PDF). Drawing only.

Every function takes computed results (:class:`~harness.sweep.SweepResult`,
trace dicts, :class:`harness.analysis.Spectrum`) and returns a
:class:`matplotlib.figure.Figure`; :func:`save` writes it as PNG and PDF.
Tooth separation is marked as the paper does (Fig. 20): the band
``-1 < lambda_bar < 1`` in yellow. (The exact no-contact band is
``|lambda_bar - e_bar| < 1``; the GTE ``e_bar`` is a few percent of b here,
so the fixed band is what the paper draws and what we draw.)
"""
from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

REGIME_COLOURS = {"periodic": "tab:blue", "quasi-periodic": "tab:green", "chaotic": "tab:red",
                  "aperiodic": "tab:orange", "unbounded": "black"}
MULTI_PERIOD_COLOUR = "tab:purple"
"""Regime map: periodic points with n > 1 (nT)."""
BAND = dict(color="gold", alpha=0.3, lw=0)
LABEL_RATIO = r"$\omega_m/\omega_n$"
MIN_SPAN = 0.01
"""Smallest axis span of lambda_bar and lambda_bar' [-] (1 % of b): a period-1 point whose samples differ by
rounding (1e-11) is drawn as a point, not as a cloud."""


def ratio_label(results) -> str:
    """x label naming the omega_n [rad/s] of each sweep's axis (the paper's omega_n(T_m), Eq. 15)."""
    values = sorted({round(float(getattr(r, "omega_n", float("nan"))), 1) for r in results})
    values = [v for v in values if v == v]
    return LABEL_RATIO + ("  ($\\omega_n$ = " + ", ".join(f"{v:.0f}" for v in values) + " rad/s)" if values else "")


def min_span(ax, axis: str, values, span: float = MIN_SPAN) -> None:
    """Widen ``ax``'s ``axis`` ("x"/"y") to at least ``span`` about the data's middle."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0 or np.ptp(v) >= span:
        return
    mid = 0.5 * (v.min() + v.max())
    (ax.set_xlim if axis == "x" else ax.set_ylim)(mid - span / 2, mid + span / 2)


def save(fig, folder, name: str, dpi: int = 110) -> list[Path]:
    """Write ``name.png`` and ``name.pdf`` into ``folder`` (atomically); close the figure."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "pdf"):
        path = folder / f"{name}.{ext}"
        tmp = folder / f".{name}.{os.getpid()}.tmp.{ext}"
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
        paths.append(path)
    plt.close(fig)
    return paths


def _label(result) -> str:
    m = result.spec.model
    n_out = sum(p.regime == "unbounded" for p in result.points)
    extra = f" ({n_out} unbounded points not drawn)" if n_out else ""
    return f"{m.stiffness} MS, {result.spec.direction}, T_m = {m.torque:g} N m{extra}"


def _bounded(result):
    """Points of a sweep that are drawn (regime ``"unbounded"`` left out, see harness.sweep)."""
    return [p for p in result.points if p.regime != "unbounded"]


def _band(ax, horizontal: bool = True):
    (ax.axhspan if horizontal else ax.axvspan)(-1.0, 1.0, **BAND, label=r"separation band $|\bar\lambda|<1$")


def amplitude_frequency(results, labels=None, title: str = "") -> plt.Figure:
    """Amplitude-frequency diagrams (Figs. 16a, 17a-b), one series per sweep: RMS of lambda_bar (the
    paper's amplitude) and its peak-to-peak over the record (the fluctuation the scorecard detects)."""
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for k, r in enumerate(results):
        pts = _bounded(r)
        x = [p.omega_ratio for p in pts]
        kw = dict(ms=2.5, label=labels[k] if labels else _label(r))
        ax.plot(x, [p.rms_dte_bar for p in pts], ".", **kw)
        ax2.plot(x, [p.max_dte_bar - p.min_dte_bar for p in pts], ".", **kw)
    ax.set(ylabel=r"RMS of $\bar\lambda = \lambda/b$ [-]", title=title)
    ax2.set(xlabel=ratio_label(results), ylabel=r"peak-to-peak of $\bar\lambda$ [-]")
    ax.legend(fontsize=7, markerscale=3)
    fig.tight_layout()
    return fig


def bifurcation(results, column: int = 0, labels=None, title: str = "", colour_by_regime: bool = False):
    """Poincaré samples of one column over omega_m/omega_n (Figs. 16b-c, 17c-d, 19, 23)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    _band(ax)
    for k, r in enumerate(results):
        pts = _bounded(r) or r.points[:1]
        x = np.repeat([p.omega_ratio for p in pts], r.spec.record)
        y = np.concatenate([p.poincare[:, column] for p in pts])
        if colour_by_regime:
            c = np.repeat([REGIME_COLOURS.get(p.regime, "k") for p in pts], r.spec.record)
            ax.scatter(x, y, s=3, c=c, lw=0)
        else:
            ax.plot(x, y, ".", ms=2, alpha=0.6, label=labels[k] if labels else _label(r))
    names = (r"$\bar\lambda$", r"$\bar\lambda'$", "mesh phase [rad]", "DMT [N m]")
    ax.set(xlabel=ratio_label(results), ylabel=f"Poincaré {names[column]}", title=title)
    if column < 2:
        min_span(ax, "y", np.concatenate([p.poincare[:, column] for r in results for p in _bounded(r)] or [[]]))
    if not colour_by_regime:
        ax.legend(fontsize=7, markerscale=4, loc="upper right")
    else:
        for name, c in REGIME_COLOURS.items():
            ax.plot([], [], "o", color=c, label=name)
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return fig


def bifurcation_3d(result, title: str = "") -> plt.Figure:
    """(omega_m/omega_n, lambda_bar, lambda_bar') of every Poincaré sample (Fig. 18), by regime."""
    fig = plt.figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d")
    n, pts = result.spec.record, _bounded(result) or result.points[:1]
    x = np.repeat([p.omega_ratio for p in pts], n)
    pc = np.concatenate([p.poincare for p in pts])
    c = np.repeat([REGIME_COLOURS.get(p.regime, "k") for p in pts], n)
    ax.scatter(x, pc[:, 0], pc[:, 1], s=2, c=c, lw=0)
    ax.set(xlabel=ratio_label([result]), ylabel=r"$\bar\lambda$", zlabel=r"$\bar\lambda'$",
           title=title or _label(result))
    return fig


def poincare_maps(samples: np.ndarray, title: str = "") -> plt.Figure:
    """2-D (lambda_bar, lambda_bar') and 3-D (lambda_bar, lambda_bar', DMT) Poincaré maps (Figs. 20a-b, 24)."""
    fig = plt.figure(figsize=(10, 4.2))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax3.scatter(samples[:, 0], samples[:, 1], samples[:, 3], s=1.5, c="k", lw=0)
    ax3.set(xlabel=r"$\bar\lambda$", ylabel=r"$\bar\lambda'$", zlabel="DMT [N m]")
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.axvspan(-1.0, 1.0, **BAND)
    ax2.plot(samples[:, 0], samples[:, 1], ".", ms=2, c="k")
    ax2.set(xlabel=r"$\bar\lambda$", ylabel=r"$\bar\lambda'$")
    min_span(ax2, "x", samples[:, 0])
    min_span(ax2, "y", samples[:, 1])
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def phase_portrait(trace: dict, title: str = "") -> plt.Figure:
    """(lambda_bar, lambda_bar') of a trace (Figs. 20c-d), separation band marked."""
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.axvspan(-1.0, 1.0, **BAND)
    ax.plot(trace["dte_bar"], trace["dte_bar_rate"], lw=0.3, c="k")
    ax.set(xlabel=r"$\bar\lambda$", ylabel=r"$\bar\lambda'$", title=title)
    fig.tight_layout()
    return fig


def time_history(trace: dict, mesh_period: float, periods: int = 60, title: str = "") -> plt.Figure:
    """lambda_bar and DMT over the last ``periods`` mesh periods (Figs. 20e, 24, 25a)."""
    n = min(trace["dte_bar"].size, int(round(periods * trace["attrs"]["samples_per_mesh_period"])))
    t = trace["t"][-n:] / mesh_period
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    _band(a1)
    a1.plot(t, trace["dte_bar"][-n:], lw=0.7, c="k")
    a1.set(ylabel=r"$\bar\lambda$", title=title)
    a2.plot(t, trace["dmt"][-n:], lw=0.7, c="tab:blue")
    a2.axhline(0.0, c="grey", lw=0.5)
    a2.set(xlabel="time [mesh periods]", ylabel="DMT [N m]")
    fig.tight_layout()
    return fig


def fft_spectrum(spec, max_order: float = 3.0, title: str = "") -> plt.Figure:
    """Amplitude spectrum over f / f_m (Figs. 20f, 24, 25b), log scale."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    keep = (spec.order > 0) & (spec.order <= max_order)
    ax.semilogy(spec.order[keep], np.maximum(spec.amplitude[keep], 1e-12), lw=0.6, c="k")
    ax.set(xlabel=r"frequency / mesh frequency $f/f_m$", ylabel=r"amplitude of $\bar\lambda$", title=title)
    fig.tight_layout()
    return fig


def regime_map(results, title: str = "") -> plt.Figure:
    """Regime over (omega_m/omega_n, T_m), one row per sweep; nT with n > 1 in its own colour."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for r in results:
        x = r.column("omega_ratio")
        c = [MULTI_PERIOD_COLOUR if p.period > 1 else REGIME_COLOURS.get(p.regime, "k") for p in r.points]
        ax.scatter(x, np.full(x.size, r.spec.model.torque), c=c, marker="s", s=40, lw=0)
    labels = {"periodic": "periodic 1T", **{k: k for k in REGIME_COLOURS if k != "periodic"}}
    for name, col in REGIME_COLOURS.items():
        ax.plot([], [], "s", color=col, label=labels[name])
    ax.plot([], [], "s", color=MULTI_PERIOD_COLOUR, label="periodic nT, n > 1")
    ax.set(xlabel=LABEL_RATIO + r" ($\omega_n = \omega_n(T_m)$, Eq. 15)", ylabel=r"$T_m$ [N m]",
           title=title or "regime map")
    ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
    fig.tight_layout()
    return fig


def grid_bifurcations(results: dict, column: int = 0, title: str = "", rms: bool = False) -> plt.Figure:
    """Small multiples over a calibration grid ``{(b, xi): SweepResult}``: rows b, columns xi.

    Bifurcation of the Poincaré samples (``rms=False``) or RMS of lambda_bar,
    coloured by regime.
    """
    bs = sorted({k[0] for k in results})
    xis = sorted({k[1] for k in results})
    fig, axes = plt.subplots(len(bs), len(xis), figsize=(3.2 * len(xis), 2.2 * len(bs)), sharex=True,
                             squeeze=False)
    for i, b in enumerate(bs):
        for j, xi in enumerate(xis):
            ax, r = axes[i, j], results.get((b, xi))
            if r is None:
                ax.set_axis_off()
                continue
            pts = _bounded(r) or r.points[:1]
            if rms:
                c = [REGIME_COLOURS.get(p.regime, "k") for p in pts]
                ax.scatter([p.omega_ratio for p in pts], [p.rms_dte_bar for p in pts], c=c, s=2, lw=0)
            else:
                x = np.repeat([p.omega_ratio for p in pts], r.spec.record)
                y = np.concatenate([p.poincare[:, column] for p in pts])
                c = np.repeat([REGIME_COLOURS.get(p.regime, "k") for p in pts], r.spec.record)
                ax.axhspan(-1.0, 1.0, **BAND)
                ax.scatter(x, y, c=c, s=1.5, lw=0)
            ax.set_title(f"b = {b * 1e6:.0f} um, xi = {xi:g}", fontsize=8)
            ax.tick_params(labelsize=7)
            if i == len(bs) - 1:
                ax.set_xlabel(LABEL_RATIO, fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def d2_scaling(curves: dict, region: tuple, value: float | None, title: str = "") -> plt.Figure:
    """Local slopes d log C / d log r of the correlation sums over r/b, the fixed scaling region shaded."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for dim, slopes in zip(curves["dims"], curves["slopes"]):
        ax.semilogx(curves["radii"], slopes, lw=0.9, label=f"m = {dim}")
    ax.axvspan(*region, color="tab:green", alpha=0.15, label=f"scaling region {region[0]}-{region[1]} b")
    if value is not None:
        ax.axhline(value, color="tab:green", lw=0.8, ls="--", label=f"D2 = {value:.2f}")
    ax.axhline(2.8, color="tab:red", lw=0.8, ls=":", label="paper D2 = 2.8")
    ax.set(xlabel=r"radius $r$ in $\bar\lambda$ units ($r/b$)", ylabel=r"local slope $d\ln C/d\ln r$", title=title,
           ylim=(0, 6))
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig

"""The paper's numerical study (Sec. 4): sweeps, traces, figures and the scorecard.

``run_study`` runs, for T_m = 179.04 and 89.5 N m, average and adaptive MS,
forward and backward sweeps over omega_m/omega_n in [0.1, 3.5], plus the
[1.8, 2.8] zoom at 89.5 N m (Figs. 17c-d, 18, 19, 23), extra zoom sweeps at
other torques for the regime map, and traces continued from the backward adaptive
zoom sweep at the paper's cases where their regime exists: Case I at the chaotic
point nearest 2.34, Case II at the periodic point with backside contact nearest
2.09 (:func:`harness.regimes.case_points`), and the periodic case at 2.60. All
sweeps are independent and run through :func:`harness.parallel.run_sweeps`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sbg_fmu import datasets
from sbg_fmu.parameters import option

from . import figures as F
from . import scorecard
from .spec import ModelSpec, model_config
from .cases import D2_REGION, analyse_trace, variational_spectrum
from .parallel import run_sweeps
from .regimes import LOW_TORQUE as LOW
from .regimes import NOMINAL_TORQUE as NOMINAL
from .regimes import ChaosTest, case_points
from .sweep import SweepSpec
from .trace import TraceSpec, trace_from_sweep

CASES = {"case_I": 2.34, "case_II": 2.09, "periodic": 2.60}
"""The paper's speeds of its cases; Cases I and II are traced at their regime-matched points."""
TRACE_SOURCE = "zoom_adaptive_backward_T89.5"
READINGS = ("paper_tables_gte", "paper_study_gte")
"""The two readings of the GTE sign the study runs (data sets): tables-consistent, and the paper's."""
READING_NOTES = {
    "paper_tables_gte": "GTE sign fixed by the tables (static DTE = the tables' loaded TE); the physical default",
    "paper_study_gte": "the opposite GTE sign, the paper's reading (its route to chaos)"}


@dataclass(frozen=True)
class StudyPlan:
    """Resolution of the study; :meth:`quick` is what ``make demo`` runs.

    ``full_step``/``zoom_step``: grid steps of the wide and zoom sweeps;
    ``transient``/``record``: mesh periods per point; ``trace_periods`` and
    ``trace_samples``: length and samples per mesh period of the case traces;
    ``map_torques``: T_m [N m] of the regime map's zoom sweeps.
    """

    full_step: float = 0.005
    zoom_step: float = 0.0025
    transient: int = 1000
    record: int = 200
    trace_periods: int = 4000
    trace_samples: int = 32
    spectrum_periods: int = 1500
    map_torques: tuple = (44.75, 67.1, 89.5, 111.9, 134.3, 156.7, 179.04)
    backend: str = "fmu"
    fmu_path: str | None = None
    overrides: dict = field(default_factory=dict)

    @classmethod
    def quick(cls, **kw) -> "StudyPlan":
        return cls(full_step=0.1, zoom_step=0.02, transient=300, record=200, trace_periods=300,
                   trace_samples=32, spectrum_periods=150, map_torques=(89.5, 179.04), **kw)

    def reading(self, data_set: str) -> "StudyPlan":
        """The same plan on another data set (reading)."""
        from dataclasses import replace
        return replace(self, overrides={**self.overrides, "data_set": data_set})

    def model(self, torque: float, stiffness: str) -> ModelSpec:
        """The model of one sweep; ``load_factor`` (the adaptive law's, :class:`sbg_fmu.ModelConfig`)
        reaches the adaptive sweeps only, so average MS keeps the spec (and the cached sweep) of s = 1."""
        kw = dict(self.overrides)
        if stiffness != "adaptive":
            kw.pop("load_factor", None)
        return ModelSpec(torque=torque, stiffness=stiffness, backend=self.backend, fmu_path=self.fmu_path, **kw)


def plan_jobs(plan: StudyPlan, out) -> dict:
    """``{name: (SweepSpec, folder)}`` of every sweep of the study."""
    out = Path(out) / "sweeps"
    jobs = {}
    for torque in (NOMINAL, LOW):
        for stiffness in ("average", "adaptive"):
            for direction in ("forward", "backward"):
                name = f"full_{stiffness}_{direction}_T{torque:g}"
                jobs[name] = SweepSpec(plan.model(torque, stiffness), direction, 0.1, 3.5, plan.full_step,
                                       plan.transient, plan.record)
    for stiffness in ("average", "adaptive"):
        for direction in ("forward", "backward"):
            jobs[f"zoom_{stiffness}_{direction}_T{LOW:g}"] = SweepSpec(
                plan.model(LOW, stiffness), direction, 1.8, 2.8, plan.zoom_step, plan.transient, plan.record)
    for torque in plan.map_torques:
        name = f"zoom_adaptive_backward_T{torque:g}"
        jobs.setdefault(name, SweepSpec(plan.model(torque, "adaptive"), "backward", 1.8, 2.8, plan.zoom_step,
                                        plan.transient, plan.record))
    return {k: (s, out / k) for k, s in jobs.items()}


@dataclass(frozen=True)
class Study:
    """Results of :func:`run_study`: sweeps and traces by name, and the plan."""

    plan: StudyPlan
    sweeps: dict
    traces: dict
    cases: dict = field(default_factory=dict)
    matches: dict = field(default_factory=dict)
    chaos_test: ChaosTest | None = None


def run_study(plan: StudyPlan, out, workers=None, scheduler=None, resume=True, on_sweep=None,
              on_trace=None, chaos_test: ChaosTest | None = None) -> Study:
    """Run every sweep (in parallel) and the case traces; nothing is drawn here.

    ``chaos_test`` (:data:`harness.regimes.ChaosTest`, default: the classifier's verdict) picks Case I's
    chaotic point and, kept in the study, decides every chaos item of :func:`reading_scorecard`."""
    jobs = plan_jobs(plan, out)
    names = list(jobs)
    results = run_sweeps([jobs[n] for n in names], workers=workers, scheduler=scheduler, resume=resume,
                         on_done=(lambda i, r: on_sweep(names[i], r)) if on_sweep else None)
    sweeps = dict(zip(names, results))
    matches = case_points(sweeps[TRACE_SOURCE], chaos_test)
    speeds = {"case_I": matches["case_I"]["ratio"], "case_II": matches["case_II"]["ratio"],
              "periodic": CASES["periodic"]}
    traces = {}
    for case, ratio in speeds.items():
        if ratio is None:
            continue
        samples = 241 if case == "periodic" else plan.trace_samples
        periods = 60 if case == "periodic" else plan.trace_periods
        traces[case] = trace_from_sweep(jobs[TRACE_SOURCE][1], TraceSpec(ratio, periods, samples, plan.transient),
                                        Path(out) / "traces" / f"{case}_{ratio:.2f}.h5")
        if on_trace:
            on_trace(case)
    return Study(plan, sweeps, traces, analyse_cases(plan, traces), matches, chaos_test)


def analyse_cases(plan: StudyPlan, traces: dict) -> dict:
    """Tables 1 and 3 on the traced Cases I and II (:func:`harness.cases.analyse_trace`, variational
    spectra); a case without a trace (no regime-matched point) is None."""
    spec = plan.model(LOW, "adaptive")
    return {case: analyse_trace(traces[case], variational_spectrum(spec, traces[case], plan.spectrum_periods))
            if case in traces else None for case in ("case_I", "case_II")}


def reading_scorecard(study: Study) -> dict:
    """``{"omega_n", "parameters", "items", "remarks"}`` of one reading (the scorecard.json entry), with the
    study's chaos test."""
    spec = study.plan.model(LOW, "adaptive")
    data = datasets.load(spec.data_set)
    gear_low = model_config(spec)
    omega_n = {f"{t:g}": study.sweeps[f"full_adaptive_backward_T{t:g}"].omega_n for t in (LOW, NOMINAL)}
    xi = spec.damping_ratio if spec.damping_ratio is not None else data["damping_ratio"]
    params = {"data_set": spec.data_set, "note": READING_NOTES.get(spec.data_set, ""),
              "half_backlash": spec.half_backlash if spec.half_backlash is not None else data["half_backlash"],
              "damping_ratio": xi, "gte_sign": data.values.get("gte_sign"),
              "damping_on": option(gear_low, data, "damping_on"), "gte_mean": option(gear_low, data, "gte_mean"),
              "load_factor": spec.load_factor,
              "chaos_test": (getattr(study.chaos_test, "name", "custom") if study.chaos_test
                             else "every aperiodic point"),
              "units": {"half_backlash": "m", "damping_ratio": "1", "omega_n": "rad/s"}}
    cases = ({"analyses": study.cases, "matches": study.matches, "two_xi_omega_n": 2.0 * xi * omega_n[f"{LOW:g}"]}
             if study.matches else None)
    card = scorecard.score(study.sweeps, cases, study.chaos_test)
    return {"omega_n": omega_n, "parameters": params, "items": card.items, "remarks": card.remarks}


def _poincare_of_trace(trace: dict) -> np.ndarray:
    n = int(trace["attrs"]["samples_per_mesh_period"])
    idx = np.arange(n - 1, trace["dte_bar"].size, n)
    return np.column_stack([trace["dte_bar"][idx], trace["dte_bar_rate"][idx], trace["mesh_phase"][idx],
                            trace["dmt"][idx]])


def case_spectrum(trace: dict):
    """Amplitude spectrum of lambda_bar of a trace (``harness.analysis.spectrum``)."""
    from harness.analysis import spectrum
    a = trace["attrs"]
    return spectrum(trace["dte_bar"], dt=a["dt"], mesh_frequency=1.0 / a["mesh_period"])


def write_figures(study: Study, folder) -> list[Path]:
    """Draw every figure of the study into ``folder`` (PNG + PDF each); return the paths."""
    s, folder, paths = study.sweeps, Path(folder), []

    def put(fig, name):
        paths.extend(F.save(fig, folder, name))

    for torque in (NOMINAL, LOW):
        t = f"T{torque:g}"
        order = [f"full_average_forward_{t}", f"full_average_backward_{t}", f"full_adaptive_backward_{t}",
                 f"full_adaptive_forward_{t}"]
        fa, fb, fc = (("fig16a", "fig16b", "fig16c") if torque == NOMINAL else
                      ("fig17a", "full_bifurcation", "full_bifurcation"))
        put(F.amplitude_frequency([s[n] for n in order], title=f"amplitude-frequency, T_m = {torque:g} N m"),
            f"{fa}_amplitude_frequency_{t}")
        put(F.bifurcation([s[n] for n in order[:2]], title=f"average MS, T_m = {torque:g} N m"),
            f"{fb}_average_{t}")
        put(F.bifurcation([s[n] for n in order[2:]], title=f"adaptive MS, T_m = {torque:g} N m"),
            f"{fc}_adaptive_{t}")
    put(F.amplitude_frequency([s[f"full_average_backward_T{LOW:g}"], s[f"full_average_forward_T{LOW:g}"]],
                              title="average MS, T_m = 89.5 N m"), "fig17b_amplitude_frequency_average_T89.5")
    z = {k: s[f"zoom_{k}_T{LOW:g}"] for k in ("average_backward", "average_forward", "adaptive_backward",
                                               "adaptive_forward")}
    put(F.bifurcation([z["average_backward"], z["average_forward"]], title="average MS, 89.5 N m, zoom"),
        "fig17c_bifurcation_average_zoom_T89.5")
    put(F.bifurcation([z["adaptive_backward"], z["adaptive_forward"]], title="adaptive MS, 89.5 N m, zoom"),
        "fig17d_bifurcation_adaptive_zoom_T89.5")
    put(F.bifurcation_3d(z["adaptive_backward"]), "fig18a_bifurcation3d_adaptive_backward_T89.5")
    put(F.bifurcation_3d(z["adaptive_forward"]), "fig18b_bifurcation3d_adaptive_forward_T89.5")
    put(F.bifurcation([z["adaptive_backward"]], colour_by_regime=True,
                      title="adaptive MS, backward, 89.5 N m: regimes"), "fig19_bifurcation_regimes_backward_T89.5")
    fig = F.bifurcation([z["adaptive_backward"]], colour_by_regime=True, title="periodic-window zoom (Fig. 23)")
    fig.axes[0].set_xlim(1.95, 2.25)
    put(fig, "fig23_periodic_window_zoom_T89.5")
    for case, tr in study.traces.items():
        ratio = tr["attrs"]["omega_ratio"]
        label = f"{case.replace('_', ' ')}, omega_m/omega_n = {ratio:.2f}"
        if case != "periodic":
            put(F.poincare_maps(_poincare_of_trace(tr), title=label), f"{case}_poincare_maps")
            put(F.phase_portrait(tr, title=label), f"{case}_phase_portrait")
            put(F.fft_spectrum(case_spectrum(tr), title=label), f"{case}_spectrum")
        put(F.time_history(tr, tr["attrs"]["mesh_period"], periods=40, title=label), f"{case}_time_history")
    for case, res in study.cases.items():
        if res and res.get("d2_curves"):
            put(F.d2_scaling(res["d2_curves"], D2_REGION, res["d2"], title=f"{case.replace('_', ' ')}: correlation"
                             f" dimension, delay {res['delay']}, m = {res['embedding']}"), f"{case}_d2_scaling")
    maps = [s[f"zoom_adaptive_backward_T{t:g}"] for t in study.plan.map_torques]
    put(F.regime_map(maps, title="adaptive MS, backward sweeps: regime over speed and torque"), "regime_map")
    return paths


SWEEP_FIGURES = 14
"""Figures :func:`write_figures` draws from the sweeps (Figs. 16-19, 23 and the regime map)."""
TRACE_FIGURES = {"case_I": 4, "case_II": 4, "periodic": 1}


def figure_count(study: Study) -> int:
    """Figures :func:`write_figures` draws for ``study`` (each as PNG and PDF): the sweeps', each traced
    case's, and one D2 figure per analysed case with correlation sums."""
    return (SWEEP_FIGURES + sum(TRACE_FIGURES[c] for c in study.traces)
            + sum(bool(c and c.get("d2_curves")) for c in study.cases.values()))

__all__ = ["CASES", "figure_count", "READINGS", "Study", "StudyPlan", "analyse_cases", "case_spectrum", "plan_jobs",
           "reading_scorecard", "run_study", "write_figures"]

"""Chaos and recurrence analysis of time series (arrays in, results out).

Knows nothing of FMUs or of ``sbg_fmu``: every function takes numpy arrays and
returns frozen dataclasses with units. See ``docs/analysis.md``.

Typical use on a scalar trace ``x`` sampled every ``dt`` seconds::

    from harness import analysis as A
    tau = A.delay_from_ami(A.ami(x, max_lag=200))
    m = A.dimension_from_fnn(A.fnn(x, max_dim=10, delay=tau, theiler=tau))
    pts = A.embed(x, m, tau)
    curve = A.lle_rosenstein(pts, theiler=10 * tau, horizon=40 * tau)
    lle = A.fit_lyapunov(curve, A.AutoRegion(), dt=dt)       # .per_second
    res = A.rqa(pts, A.FixedRecurrenceRate(0.05), theiler=1, lmin=2)
    test = A.surrogate_test(x[-8192:], rng=np.random.default_rng(0), n_surrogates=19,
                            dim=m, delay=tau)                # .rejected at .alpha = 0.05
"""
from .correlation import (CorrelationSum, D2Estimate, NoPlateauError, correlation_sum, d2,
                          local_slopes, plateau)
from .dimension import (CaoCurve, FNNCurve, cao, choose_dimension, dimension_from_cao,
                        dimension_from_fnn, fnn)
from .flows import (Agreement, Plateau, ScalePlateaus, compare_exponents, sampling_scale, section,
                    split_plateaus)
from .embedding import (DelayChoice, DelayCurve, ami, autocorrelation, choose_delay,
                        delay_from_acf, delay_from_ami, embed, series_kind)
from .lyapunov import (DivergenceCurve, LineFit, LyapunovEstimate, detect_linear_region,
                       divergence_rise, diverges, fit_linear_region, fit_lyapunov, lle_kantz,
                       lle_rosenstein, lyapunov_rates)
from .options import (AutoRegion, FixedRecurrenceRate, LinearRegion, Metric,
                      RecurrenceThreshold)
from .periodicity import FeigenbaumEstimate, PeriodResult, classify_period, feigenbaum
from .recurrence import RecurrenceCounts, counts_from_matrix, recurrence_counts, threshold_for_rate
from .rqa_measures import (RQAResult, average_diagonal_line, determinism, divergence, entropy,
                           laminarity, max_diagonal_line, max_vertical_line, recurrence_rate,
                           rqa, rqa_from_counts, trapping_time, trend)
from .surrogates import (Statistic, SurrogateTest, iaaft, prediction_error, spectrum_error,
                         surrogate_test, time_reversal_asymmetry)
from .spectrum import Peaks, Sidebands, Spectrum, Window, find_peaks, line_spacing, sidebands
from .spectrum import spectrum
from .zero_one import ZeroOneResult, golden_frequencies, random_frequencies, zero_one_test

__all__ = [
    "Agreement", "Plateau", "ScalePlateaus", "Statistic", "SurrogateTest", "compare_exponents",
    "iaaft", "prediction_error", "sampling_scale", "section", "spectrum_error", "split_plateaus",
    "surrogate_test", "time_reversal_asymmetry",
    "AutoRegion", "CaoCurve", "CorrelationSum", "D2Estimate", "DelayChoice", "DelayCurve", "DivergenceCurve",
    "FNNCurve", "FeigenbaumEstimate", "FixedRecurrenceRate", "LineFit", "LinearRegion",
    "LyapunovEstimate", "Metric", "NoPlateauError", "Peaks", "PeriodResult", "RQAResult", "RecurrenceCounts",
    "RecurrenceThreshold", "Sidebands", "Spectrum", "Window", "ZeroOneResult", "ami",
    "autocorrelation", "average_diagonal_line", "cao", "choose_delay", "choose_dimension",
    "classify_period", "correlation_sum",
    "counts_from_matrix", "d2", "delay_from_acf", "delay_from_ami", "detect_linear_region",
    "determinism", "dimension_from_cao", "dimension_from_fnn", "divergence",
    "divergence_rise", "diverges", "embed", "entropy",
    "feigenbaum", "find_peaks", "fit_linear_region", "fit_lyapunov", "fnn", "golden_frequencies",
    "laminarity", "line_spacing", "lle_kantz", "lle_rosenstein", "local_slopes",
    "lyapunov_rates", "max_diagonal_line", "max_vertical_line", "plateau", "random_frequencies",
    "recurrence_counts", "recurrence_rate", "rqa", "rqa_from_counts", "series_kind", "sidebands",
    "spectrum",
    "threshold_for_rate", "trapping_time", "trend", "zero_one_test",
]

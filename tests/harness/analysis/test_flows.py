"""Dense flow traces: D2 either side of the sampling scale, LLE of trace and section."""
import numpy as np
import pytest

from harness.analysis import Metric, d2, embed, systems
from harness.analysis.flows import compare_exponents, sampling_scale, section, split_plateaus
from harness.analysis.pipeline import Settings, analyse

# Grassberger & Procaccia, Physica D 9 (1983) 189, doi:10.1016/0167-2789(83)90298-1:
# Lorenz (10, 28, 8/3) D2 = 2.05 +- 0.01.
LORENZ_D2 = 2.05
DUFFING_PER_PERIOD = 16


@pytest.fixture(scope="module")
def duffing_trace():
    """Forced Duffing (0.3, 0.5, 1.2), 8000 periods at 16 samples, and its exponent per period."""
    states, lle = systems.duffing(8000 * DUFFING_PER_PERIOD, DUFFING_PER_PERIOD)
    return states[:, 0], lle * 2 * np.pi / systems.DUFFING[2]


@pytest.mark.parametrize("step", [1, 2, 4])  # dt = 0.01, 0.02, 0.04
def test_lorenz_has_one_dimension_2_05_on_both_sides_of_the_sampling_scale_at_every_rate(
        lorenz_states, step):
    # An autonomous flow's samples are drawn from its own measure: no sampling artefact.
    x = lorenz_states[::step, 0]
    delay, theiler = 16 // step, 100 // step  # 0.16 and 1 time unit
    est = d2(x, dims=range(4, 8), delay=delay, theiler=theiler, r_min=0.1, r_max=6.0,
             n_ref=2000, rng=np.random.default_rng(step))
    scale = sampling_scale(embed(x, 7, delay))
    split = split_plateaus(est, scale)
    found = [p for p in (split.flow, split.sampling) if p is not None]
    assert found
    for p in found:
        assert p.value == pytest.approx(LORENZ_D2, abs=0.15)
    assert split.flow is None or split.flow.r_low >= scale
    assert split.sampling is None or split.sampling.r_high <= scale


def test_sampling_scale_of_a_sampled_circle_is_its_chord():
    t = np.arange(1000) * 2 * np.pi / 50
    pts = np.column_stack([np.cos(t), np.sin(t)])
    chord = 2 * np.sin(np.pi / 50)
    assert sampling_scale(pts, Metric.EUCLIDEAN) == pytest.approx(chord, rel=1e-12)
    # max norm: chord x max(|cos a|, |sin a|), direction a uniform: median cos(pi / 8)
    assert sampling_scale(pts) == pytest.approx(chord * np.cos(np.pi / 8), rel=0.01)


def test_duffing_trace_shows_its_section_below_the_sampling_scale_and_one_more_above(
        duffing_trace):
    x, _ = duffing_trace
    sd = float(np.std(x))
    common = dict(r_min=sd / 300, r_max=sd, min_pairs=200_000, n_ref=20_000)
    sec = d2(section(x, DUFFING_PER_PERIOD), dims=range(2, 6), delay=1, theiler=1,
             rng=np.random.default_rng(1), **common)
    dense = d2(x, dims=range(3, 7), delay=4, theiler=4 * DUFFING_PER_PERIOD,
               rng=np.random.default_rng(2), **common)
    split = split_plateaus(dense, sampling_scale(embed(x, 6, 4)))
    assert split.sampling.value == pytest.approx(sec.value, abs=0.15)
    assert split.flow.value == pytest.approx(sec.value + 1.0, abs=0.25)


def test_duffing_exponent_from_trace_and_section_agree_with_the_variational_one(duffing_trace):
    x, truth = duffing_trace
    report, _ = analyse(x, Settings(dim=3, delay=4, samples_per_mesh_period=DUFFING_PER_PERIOD,
                                    estimators=("lle",)))
    lle, sec = report["lle"], report["lle"]["section"]
    u_dense = lle["uncertainty_per_sample"] * DUFFING_PER_PERIOD
    assert abs(lle["per_mesh_period"] - truth) <= 2 * u_dense
    assert abs(sec["per_mesh_period"] - truth) <= 2 * sec["uncertainty"]
    assert sec["agree"] and "combined sigmas" in sec["agreement"]


def test_exponents_further_apart_than_two_combined_sigmas_disagree_and_say_so():
    verdict = compare_exponents(0.50, 0.01, 0.56, 0.02)
    assert not verdict.agree and verdict.sigmas == pytest.approx(0.06 / np.hypot(0.01, 0.02))
    assert "look at both curves" in verdict.why
    assert compare_exponents(0.50, 0.03, 0.56, 0.02).agree

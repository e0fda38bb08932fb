"""Thresholds: Weibull MLE and closed forms, alarm counting, extremal index, POT rate calibration."""

import numpy as np
import pytest
from scipy import stats

from drilldiag.detection import thresholds as th
from drilldiag.errors import CalibrationError


def test_weibull_mle_matches_scipy_on_positive_samples():
    x = stats.weibull_min.rvs(1.7, scale=3.0, size=2000, random_state=np.random.default_rng(0))
    fit = th.fit_weibull(x)
    shape, _, scale = stats.weibull_min.fit(x, floc=0)
    # scipy's numerical optimiser stops ~1e-5 short of the optimum (our root has the higher likelihood).
    assert fit.shape == pytest.approx(shape, rel=1e-4)
    assert fit.scale == pytest.approx(scale, rel=1e-4)
    loglik = stats.weibull_min.logpdf(x, fit.shape, scale=fit.scale).sum()
    assert loglik >= stats.weibull_min.logpdf(x, shape, scale=scale).sum()
    assert (fit.n_used, fit.n_dropped, fit.n_total) == (2000, 0, 2000)


@pytest.mark.parametrize("shape, scale", [(0.8, 1.0), (2.0, 5.0), (4.0, 0.01)])
def test_weibull_mle_recovers_the_truth(shape, scale):
    # n = 20000: asymptotic SE of β̂ is 0.78·β/√n (0.55 % of β), of α̂ is 1.05·α/(β√n); we allow 4 SE.
    n = 20000
    x = stats.weibull_min.rvs(shape, scale=scale, size=n, random_state=np.random.default_rng(1))
    fit = th.fit_weibull(x)
    assert abs(fit.shape / shape - 1) < 4 * 0.78 / np.sqrt(n)
    assert abs(fit.scale / scale - 1) < 4 * 1.05 / (shape * np.sqrt(n))


def test_weibull_fit_drops_non_positive_and_ignores_nan():
    rng = np.random.default_rng(2)
    x = stats.weibull_min.rvs(2.0, scale=1.0, size=500, random_state=rng)
    g = np.concatenate((x, [0.0, -3.0, -0.1], [np.nan, np.nan]))
    fit = th.fit_weibull(g)
    assert (fit.n_used, fit.n_dropped, fit.n_total) == (500, 3, 505)
    assert fit.shape == pytest.approx(th.fit_weibull(x).shape, rel=1e-12)
    with pytest.raises(CalibrationError, match="positive values"):
        th.fit_weibull(np.array([-1.0, 0.0, np.nan, 2.0]))


def test_threshold_sf_cdf_closed_forms_against_scipy():
    fit = th.WeibullFit(scale=2.5, shape=1.8, n_used=1, n_dropped=0, n_total=1)
    for p_fa in (1e-2, 1e-4, 1e-6):
        h = fit.threshold(p_fa)
        assert h == pytest.approx(stats.weibull_min.isf(p_fa, 1.8, scale=2.5), rel=1e-12)
        assert fit.sf(h) == pytest.approx(p_fa, rel=1e-10)
    hs = np.array([0.1, 1.0, 4.0, 9.0])
    np.testing.assert_allclose(fit.sf(hs), stats.weibull_min.sf(hs, 1.8, scale=2.5), rtol=1e-12)
    np.testing.assert_allclose(fit.cdf(hs), stats.weibull_min.cdf(hs, 1.8, scale=2.5), rtol=1e-12)
    assert th.detection_probability(4.0, fit) == pytest.approx(np.exp(-((4.0 / 2.5) ** 1.8)))
    with pytest.raises(CalibrationError, match="P_FA"):
        fit.threshold(0.0)


def test_probability_plot_slope_is_the_shape():
    # Exact Weibull data: the sample quantiles at Fᵢ = (i−0.5)/n, so the points lie exactly on the line.
    n = 400
    f = (np.arange(1, n + 1) - 0.5) / n
    x = stats.weibull_min.ppf(f, 2.3, scale=4.0)
    plot = th.probability_plot(x[::-1])
    ls_slope, ls_intercept = np.polyfit(plot.x, plot.y, 1)
    assert ls_slope == pytest.approx(2.3, rel=1e-9)
    assert ls_intercept == pytest.approx(-2.3 * np.log(4.0), rel=1e-9)
    fit = th.fit_weibull(x)
    assert plot.slope == fit.shape
    assert plot.intercept == pytest.approx(-fit.shape * np.log(fit.scale))
    assert fit.shape == pytest.approx(2.3, rel=0.02)  # the ML fit of these quantiles is close to the truth


def test_false_alarm_formulas_against_hand_values():
    paper = th.false_alarms_per_hour(1e-6, 10.0, 150)
    assert paper.per_window == pytest.approx(0.00024)  # the paper's figure
    assert paper.clustered is None
    assert th.false_alarms_per_hour(1e-4, 10.0, 400).per_window == pytest.approx(0.009)
    clustered = th.false_alarms_per_hour(1e-6, 10.0, 150, extremal_index=0.2)
    assert clustered.clustered == pytest.approx(0.2 * 1e-6 * 36000)  # 0.0072 per hour


def test_alarm_episodes_and_measured_rate():
    exceed = np.zeros(30, bool)
    exceed[[2, 3, 5, 10, 11, 12, 20]] = True
    np.testing.assert_array_equal(th.alarm_episodes(exceed, 1), [[2, 4], [5, 6], [10, 13], [20, 21]])
    np.testing.assert_array_equal(th.alarm_episodes(exceed, 2), [[2, 6], [10, 13], [20, 21]])
    np.testing.assert_array_equal(th.alarm_episodes(exceed, 8), [[2, 21]])
    np.testing.assert_array_equal(th.alarm_episodes(exceed, 7), [[2, 13], [20, 21]])
    assert th.alarm_episodes(np.zeros(5, bool), 3).shape == (0, 2)
    g = np.where(exceed, 5.0, 0.0)
    g[25:] = np.nan  # 25 finite samples at 1 Hz
    assert th.measured_false_alarms_per_hour(g, 1.0, 1.0, min_gap_s=2) == pytest.approx(3 / (25 / 3600))
    assert th.empirical_exceedance(g, 1.0) == pytest.approx(7 / 25)


def test_extremal_index_of_a_moving_maximum_process():
    # Xₖ = max(Zₖ, Zₖ₋₁, …, Zₖ₋ₘ₊₁) of i.i.d. Z: each large Z makes a cluster of m exceedances, so
    # θ = 1/m. With 1e6 samples and a threshold exceeded ~1000 times, the estimate is within a few %.
    m = 4
    z = np.random.default_rng(5).exponential(size=1_000_000)
    x = np.lib.stride_tricks.sliding_window_view(z, m).max(axis=1)
    h = np.quantile(x, 1 - 1e-3)
    assert th.extremal_index(x, h, run_length=m) == pytest.approx(1 / m, rel=0.05)
    assert th.extremal_index(z, np.quantile(z, 1 - 1e-3), run_length=1) == pytest.approx(1.0, rel=0.01)
    assert np.isnan(th.extremal_index(z, np.inf, 3))


def _clustered_h0(hours, fs, rate_per_hour, u0, sigma, seed):
    """Background U(0,1), plus clusters of 5 samples shaped peak·[.6 .8 1 .8 .6], peak = u0 + Exp(σ)."""
    rng = np.random.default_rng(seed)
    n = int(hours * 3600 * fs)
    g = rng.uniform(size=n)
    starts = np.sort(rng.choice(n // 50, size=int(rate_per_hour * hours), replace=False)) * 50
    peaks = u0 + rng.exponential(sigma, size=len(starts))
    g[starts[:, None] + np.arange(5)] = peaks[:, None] * np.array([0.6, 0.8, 1.0, 0.8, 0.6])
    return g


def test_rate_threshold_hits_the_target_on_known_clusters():
    # 100 h at 10 Hz with 30 clusters per hour: exceedances are clustered 5 samples wide, the truth is
    # rate(h) = 30·exp(−(h − u0)/σ). 0.998 puts u among the cluster samples (0.4 % of all samples);
    # ~2300 cluster maxima remain above it. The error of the fitted h grows with the extrapolation
    # ln(λ_u/target) and is dominated by the free GPD shape ξ (SE ≈ 0.02): over 20 seeds the sd of
    # ln(true rate / target) was 0.08, 0.24 and 0.53 for targets 1, 0.1, 0.01 per hour. Tolerances are
    # 3 of those sd: factors 1.3, 2 and 5.
    u0, sigma, lam = 2.0, 1.5, 30.0
    g = _clustered_h0(100, 10.0, lam, u0, sigma, seed=6)
    for target, factor in ((1.0, 1.3), (0.1, 2.0), (0.01, 5.0)):
        cal = th.fit_rate_threshold(g, 10.0, target, base_quantile=0.998, min_gap_s=1.0)
        true_rate = lam * np.exp(-(cal.h - u0) / sigma)
        assert target / factor < true_rate < factor * target
        assert cal.rate(cal.h) == pytest.approx(target, rel=1e-9)
        assert cal.n_clusters > 2000
        assert abs(cal.gpd_shape) < 0.1  # exponential tail: ξ = 0
    measured = th.measured_false_alarms_per_hour(_clustered_h0(100, 10.0, lam, u0, sigma, seed=7),
                                                 th.fit_rate_threshold(g, 10.0, 1.0, base_quantile=0.998,
                                                                       min_gap_s=1.0).h,
                                                 10.0, min_gap_s=1.0)  # fmt: skip
    assert 0.6 < measured < 1.6  # ~100 episodes expected on fresh data: Poisson sd 10 %, fit sd 8 %


def test_rate_threshold_refuses_too_few_clusters_or_too_high_a_target():
    g = np.random.default_rng(8).exponential(size=2000)
    with pytest.raises(CalibrationError, match=r"exceedance clusters above the 0\.99 quantile"):
        th.fit_rate_threshold(g, 10.0, 0.1, base_quantile=0.99, min_gap_s=0.1, min_clusters=30)
    with pytest.raises(CalibrationError, match="not below the cluster rate"):
        th.fit_rate_threshold(g, 10.0, 1e6, base_quantile=0.9, min_gap_s=0.1)

"""Per-channel AR(3) white-filtering: whiteness on held-out H0 data, statsmodels agreement, streaming."""

import numpy as np
import pytest
from statsmodels.stats.diagnostic import acorr_ljungbox
from statsmodels.tsa.ar_model import AutoReg
from statsmodels.tsa.stattools import acf

from drilldiag.errors import CalibrationError
from drilldiag.estimation.whitening import WhiteningFilter

# Stationary AR(3) processes, Σa = 0.8, 0.5 and -0.3 (a persistent step shrinks to 0.2, 0.5, 1.3 δ).
AR = np.array([[1.2, -0.5, 0.1], [0.6, 0.2, -0.3], [-0.2, -0.1, 0.0]])
MEANS = np.array([5.0, -2.0, 0.3])


def _coloured(n, seed, burn=500):
    rng = np.random.default_rng(seed)
    innovations = rng.standard_t(5, size=(n + burn, 3))
    x = np.zeros((n + burn, 3))
    for k in range(3, n + burn):
        x[k] = np.einsum("ci,ic->c", AR, x[k - 3 : k][::-1]) + innovations[k]
    return x[burn:] + MEANS


@pytest.fixture(scope="module")
def fitted():
    return WhiteningFilter.fit(_coloured(6000, seed=1), order=3)


def test_coefficients_agree_with_statsmodels_autoreg(fitted):
    x = _coloured(6000, seed=1)
    for c in range(3):
        params = AutoReg(x[:, c], lags=3, trend="c").fit().params
        np.testing.assert_allclose(fitted.intercept[c], params[0], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(fitted.coefficients[c], params[1:], rtol=1e-9, atol=1e-12)
    # SE of an AR mean: innovation sd / |1 − Σa| / √n, with t5 innovations of variance 5/3.
    se = np.sqrt(5 / 3) / np.abs(1 - AR.sum(axis=1)) / np.sqrt(6000)
    assert np.all(np.abs(fitted.mean - MEANS) < 4 * se)


def test_whitened_held_out_h0_is_white(fitted):
    # With n = 6000 the standard error of a sample autocorrelation of white noise is 1/√n ≈ 0.013,
    # so ±0.1 is a loose check that whitening worked (the raw channels have lag-1 autocorrelations
    # of about 0.85, 0.6 and −0.2). Ljung-Box at lag 10 must not reject at the 1 % level.
    e = fitted.apply(_coloured(6000, seed=2))
    assert np.isfinite(e).all()
    for c in range(3):
        assert np.all(np.abs(acf(e[:, c], nlags=10)[1:]) < 0.1)
        assert acorr_ljungbox(e[:, c], lags=[10])["lb_pvalue"].iloc[0] > 0.01


def test_residuals_match_autoreg_and_warm_start_has_no_transient(fitted):
    x = _coloured(500, seed=3)
    e = fitted.apply(x)
    for c in range(3):
        resid = x[3:, c] - fitted.intercept[c] - sum(fitted.coefficients[c, i] * x[2 - i : -1 - i, c]
                                                     for i in range(3))  # fmt: skip
        np.testing.assert_allclose(e[3:, c], resid, rtol=1e-12, atol=1e-12)
    # A process sitting at its mean from the start produces zero output: no start-up transient.
    flat = np.tile(fitted.mean, (20, 1))
    np.testing.assert_allclose(fitted.apply(flat), 0.0, atol=1e-12)


def test_batch_equals_stream_exactly(fitted):
    x = _coloured(400, seed=4)
    x[50:53, 1] = np.nan
    x[200, :] = np.nan
    stream = fitted.stream()
    streamed = np.array([stream.push(row) for row in x])
    np.testing.assert_array_equal(streamed, fitted.apply(x))


def test_segments_restart_the_filter(fitted):
    x = _coloured(300, seed=5)
    segments = ((0, 120), (120, 300))
    e = fitted.apply(x, segments=segments)
    np.testing.assert_array_equal(e[:120], fitted.apply(x[:120]))
    np.testing.assert_array_equal(e[120:], fitted.apply(x[120:]))
    stream = fitted.stream()
    streamed = []
    for s, stop in segments:
        stream.reset()
        streamed.extend(stream.push(row) for row in x[s:stop])
    np.testing.assert_array_equal(np.array(streamed), e)


def test_nan_runs_give_nan_and_restart_with_warm_start(fitted):
    x = _coloured(200, seed=6)
    x[60:65, 0] = np.nan
    e = fitted.apply(x)
    assert np.isnan(e[60:65, 0]).all()
    assert np.isfinite(e[:, 1:]).all() and np.isfinite(e[65:, 0]).all()
    np.testing.assert_array_equal(e[65:, 0], fitted.apply(x[65:])[:, 0])  # restart after the run
    np.testing.assert_array_equal(e[:60, 0], fitted.apply(x[:60])[:, 0])


def test_mean_step_gain_against_a_simulated_step(fitted):
    np.testing.assert_allclose(fitted.mean_step_gain, 1 - fitted.coefficients.sum(axis=1))
    delta = np.array([2.0, -1.0, 0.5])
    x = np.tile(fitted.mean, (40, 1))
    x[10:] += delta
    e = fitted.apply(x)
    np.testing.assert_allclose(e[:10], 0.0, atol=1e-12)
    np.testing.assert_allclose(e[10], delta, atol=1e-12)  # the onset passes at full size
    np.testing.assert_allclose(e[13:], np.tile(delta * fitted.mean_step_gain, (27, 1)), atol=1e-12)
    # On noisy data too: the mean of the whitened output after the onset is δ·(1 − Σa).
    noisy = _coloured(20000, seed=7)
    noisy[100:] += delta
    np.testing.assert_allclose(fitted.apply(noisy)[103:].mean(axis=0), delta * fitted.mean_step_gain,
                               atol=0.05)  # fmt: skip  # ≈ 5 SE of a mean of 20000 t5 innovations (sd √(5/3))


def test_fit_skips_nan_rows_and_refuses_too_little_data():
    x = _coloured(3000, seed=8)
    x[1000:1010] = np.nan
    f = WhiteningFilter.fit(x)
    assert np.isfinite(f.coefficients).all()
    with pytest.raises(CalibrationError, match="channel 0"):
        WhiteningFilter.fit(x[:8])
    with pytest.raises(CalibrationError, match="constant"):
        WhiteningFilter.fit(np.ones((100, 2)))
    with pytest.raises(CalibrationError, match="3 channels"):
        f.apply(np.zeros((10, 2)))


def test_fit_never_regresses_across_a_segment_boundary():
    x = _coloured(4000, seed=9)
    by_segments = WhiteningFilter.fit(x, segments=((0, 1500), (1500, 4000)))
    with_gap = WhiteningFilter.fit(np.vstack((x[:1500], np.full((1, 3), np.nan), x[1500:])))
    np.testing.assert_allclose(by_segments.coefficients, with_gap.coefficients, rtol=1e-12)
    np.testing.assert_allclose(by_segments.intercept, with_gap.intercept, rtol=1e-12)
    assert not np.allclose(by_segments.coefficients, WhiteningFilter.fit(x).coefficients, rtol=1e-9)

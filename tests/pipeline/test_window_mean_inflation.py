"""The localization covariance's inflation (method.md, "Localization by the window mean"): the observed
variance of non-overlapping H0 window means over the AR(3) long-run prediction, median over channels,
at least 1."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag.estimation.tdist import MultivariateT, fit_multivariate_t
from drilldiag.estimation.whitening import WhiteningFilter
from drilldiag.pipeline.calibration import window_mean_inflation

WINDOW = 400


def _law(variance: float, nu: float, p: int) -> MultivariateT:
    return MultivariateT(np.zeros(p), variance * np.eye(p), nu, 0, True, 0.0)


def test_the_ratio_by_hand():
    """Block means alternating ±1 (variance n/(n−1) over n blocks) against innovations S·ν/(ν−2) = 1.25
    with gain 1 − Σa = 0.5: predicted 1.25 / 0.25 / N, ratio = (n/(n−1)) · N / 5."""
    n_blocks = 10
    x = np.repeat(np.tile([1.0, -1.0], n_blocks // 2), WINDOW)[:, None]
    white = WhiteningFilter(intercept=np.zeros(1), coefficients=np.array([[0.5, 0.0, 0.0]]))
    expected = n_blocks / (n_blocks - 1) * WINDOW / 5.0
    assert window_mean_inflation(x, white, _law(1.0, 10.0, 1), WINDOW) == pytest.approx(expected, rel=1e-12)


def test_never_below_one_and_one_without_three_blocks():
    x = np.zeros((5 * WINDOW, 2))  # window means do not spread at all
    white = WhiteningFilter(np.zeros(2), np.zeros((2, 3)))
    assert window_mean_inflation(x, white, _law(1.0, 10.0, 2), WINDOW) == 1.0
    spread = np.repeat([[5.0], [-5.0]], WINDOW, axis=0)  # two blocks only
    assert (
        window_mean_inflation(
            spread, WhiteningFilter(np.zeros(1), np.zeros((1, 3))), _law(1e-6, 10, 1), WINDOW
        )
        == 1.0
    )


def _ar1(rng, n: int, phi: float, p: int) -> np.ndarray:
    e = rng.standard_normal((n, p))
    x = np.empty_like(e)
    x[0] = e[0]
    for k in range(1, n):
        x[k] = phi * x[k - 1] + e[k]
    return x


def _inflation(x: np.ndarray) -> float:
    white = WhiteningFilter.fit(x)
    return window_mean_inflation(x, white, fit_multivariate_t(white.apply(x)[3:]), WINDOW)


def test_an_ar_process_the_filter_describes_is_not_inflated():
    """AR(1), φ = 0.8: the AR(3) long-run variance is right, so the ratio is 1 up to its sampling error
    (100 blocks: a standard deviation of about √(2/99) ≈ 0.14 per channel)."""
    x = _ar1(np.random.default_rng(3), 100 * WINDOW, 0.8, 2)
    assert 1.0 <= _inflation(x) < 1.0 + 4 * np.sqrt(2 / 99)


def test_a_slow_component_the_filter_cannot_see_inflates_it():
    """The same process plus a slow AR(1) (φ = 0.9995, a 2000-sample memory) with a tenth of its variance:
    the fast part's window means have variance 25/400 (long-run variance 1/(1−φ)² = 25), the slow part's
    nearly its whole 0.28, so means wander about five times more than an AR(3) of the fast part predicts;
    the fit absorbs a little of the slow part, so the test asks for more than 2."""
    rng = np.random.default_rng(4)
    fast = _ar1(rng, 100 * WINDOW, 0.8, 2)
    slow = _ar1(rng, 100 * WINDOW, 0.9995, 2) * np.sqrt(0.1 * fast.var() / (1 / (1 - 0.9995**2)))
    assert _inflation(fast + slow) > 2.0

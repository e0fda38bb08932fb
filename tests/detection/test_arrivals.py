"""The mud-pulse arrival test (drilldiag.detection.arrivals): the H0 relation's fit against its closed
form, the test's false-exclusion rate against its level by brute force, and which type a rise excludes."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag.detection.arrivals import (
    MIN_ARRIVALS,
    PREDICTED_SIZE_SD,
    ArrivalModel,
    arrival_residuals,
    excluded_types,
    fit_arrival_model,
)


def _relation(rng, n, theta=0.6, g_a=0.4, sd=0.04, f=None):
    """n arrivals of p_a1 = p_c + G_a + θ f (+ noise) at flows whose f spans 0.8-1.6 (or at ``f``)."""
    f = rng.uniform(0.8, 1.6, n) if f is None else np.full(n, f)
    p_c = rng.uniform(10.0, 20.0, n)
    return p_c + g_a + theta * f + rng.normal(0.0, sd, n), p_c, f


def test_the_fit_is_least_squares_through_the_hydrostatic():
    rng = np.random.default_rng(1)
    p_a1, p_c, f = _relation(rng, 40)
    h0 = np.ones(40, dtype=bool)
    h0[::4] = False  # rows outside steady circulation are not fitted on
    p_a1[1] = np.nan  # no value arrived there
    model = fit_arrival_model("p_a1_bar", p_a1, p_c, f, h0, 0.4, 1e-4)
    at = h0 & np.isfinite(p_a1)
    y, x = p_a1[at] - p_c[at] - 0.4, f[at]
    theta = np.linalg.lstsq(x[:, None], y, rcond=None)[0][0]
    assert model.theta_bar == pytest.approx(theta, rel=1e-12)
    assert model.sd_bar == pytest.approx(np.std(y - theta * x, ddof=1), rel=1e-12)
    assert model.n_arrivals == at.sum()
    r = arrival_residuals(model, p_a1, p_c, f)
    assert np.isnan(r[1])
    assert r[2] == model.residual(p_a1[2], p_c[2], f[2])


def test_too_few_arrivals_give_no_model():
    rng = np.random.default_rng(2)
    p_a1, p_c, f = _relation(rng, MIN_ARRIVALS)
    h0 = np.ones(MIN_ARRIVALS, dtype=bool)
    assert fit_arrival_model("p_a1_bar", p_a1, p_c, f, h0, 0.4, 1e-4) is not None
    h0[0] = False
    assert fit_arrival_model("p_a1_bar", p_a1, p_c, f, h0, 0.4, 1e-4) is None


def test_a_plugging_is_excluded_under_h0_at_the_level_asked():
    """σ and θ fitted on n_cal arrivals at one steady flow, a fresh mean of 3 at that flow: the one-sided
    Student-t test excludes the plugging (p_a1 unchanged) at the rate α. 20 000 trials at α = 0.05:
    binomial sd 0.0015, 4 sd allowed."""
    rng = np.random.default_rng(3)
    # n_cal = 8: θ's own error (the 1/n_cal term) weighs most in so short a calibration.
    alpha, trials, n, n_cal = 0.05, 20_000, 3, 8
    hits = 0
    for _ in range(trials):
        p_a1, p_c, f = _relation(rng, n_cal, f=1.2)
        model = fit_arrival_model("p_a1_bar", p_a1, p_c, f, np.ones(n_cal, dtype=bool), 0.4, alpha)
        q, pc, fq = _relation(rng, n, f=1.2)
        r = arrival_residuals(model, q, pc, fq)
        # A huge pack-off prediction keeps "pack_off" excluded; only the plugging's verdict is counted.
        hits += "bit_plugging" in excluded_types(model, float(r.sum()), n, 100.0)
    assert hits / trials == pytest.approx(alpha, abs=4 * np.sqrt(alpha * (1 - alpha) / trials))


MODEL = ArrivalModel("p_a1_bar", 0.4, 0.6, sd_bar=0.04, n_arrivals=24, critical=4.5)


def test_a_rise_as_large_as_the_pack_off_excludes_the_plugging():
    assert excluded_types(MODEL, 4 * 0.5, 4, 0.5) == {"bit_plugging"}


def test_no_rise_where_the_pack_off_predicts_one_excludes_the_pack_off():
    assert excluded_types(MODEL, 4 * 0.01, 4, 0.7) == {"pack_off"}


def test_a_small_pack_off_needs_more_arrivals():
    """0.1 bar at σ = 0.04 (θ from 24 arrivals): one arrival is 2.4 s, four are 4.6 s (c = 4.5)."""
    assert excluded_types(MODEL, 0.1, 1, 0.1) == frozenset()
    assert excluded_types(MODEL, 4 * 0.1, 4, 0.1) == {"bit_plugging"}


def test_the_pack_off_prediction_carries_its_own_uncertainty():
    """Many arrivals shrink σ/√n; θ's error and the predicted size's PREDICTED_SIZE_SD remain."""
    size = 1.0
    s = np.hypot(MODEL.sd_bar * np.sqrt(1 / 1000 + 1 / MODEL.n_arrivals), PREDICTED_SIZE_SD * size)
    below = size - MODEL.critical * s
    assert "pack_off" not in excluded_types(MODEL, 1000 * (below + 0.01), 1000, size)
    assert "pack_off" in excluded_types(MODEL, 1000 * (below - 0.01), 1000, size)


def test_without_arrivals_nothing_is_excluded():
    assert excluded_types(MODEL, 0.0, 0, 0.5) == frozenset()
    assert excluded_types(MODEL, 1.0, 2, np.nan) == frozenset()

"""GLRT kernels against plain double-loop references of eq. 14-15, streaming forms and limits."""

import numpy as np
import pytest

from drilldiag.detection import glrt
from drilldiag.errors import DrilldiagError

# ------------------------------------------------------------------ obviously-correct references


def _window_starts(k, window, min_window, ok):
    """Candidate j for sample k: max(0, k−N+1) ≤ j ≤ k−Ñ, and no invalid sample in x[j..k]."""
    if not ok[k]:
        return []
    lo = max(0, k - window + 1)
    while not ok[lo : k + 1].all():
        lo += 1
    return list(range(lo, k - min_window + 1))


def _reference(x, window, min_window, valid, statistic):
    n = len(x)
    ok = np.isfinite(x).all(axis=1) & (np.ones(n, bool) if valid is None else valid)
    g = np.full(n, np.nan)
    start = np.full(n, -1)
    for k in range(n):
        for j in _window_starts(k, window, min_window, ok):
            value = statistic(x[j : k + 1])
            if np.isnan(g[k]) or value > g[k]:
                g[k], start[k] = value, j
    return g, start


def reference_t(x, mu0, S, nu, window, min_window=0, valid=None):
    S_inv = np.linalg.inv(S)
    p = x.shape[1]

    def statistic(w):
        mu1 = w.mean(axis=0)
        total = 0.0
        for xi in w:
            d1 = (xi - mu1) @ S_inv @ (xi - mu1)
            d0 = (xi - mu0) @ S_inv @ (xi - mu0)
            total += -np.log(1 + d1 / nu) + np.log(1 + d0 / nu)
        return (p + nu) / 2 * total

    return _reference(x, window, min_window, valid, statistic)


def reference_gaussian(x, mu0, cov, window, min_window=0, valid=None):
    cov_inv = np.linalg.inv(cov)

    def statistic(w):
        diff = w.mean(axis=0) - mu0
        return len(w) / 2 * diff @ cov_inv @ diff

    return _reference(x, window, min_window, valid, statistic)


# ------------------------------------------------------------------ data


def _case(p, n=70, seed=0, nu=4.0):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(p, p))
    S = a @ a.T / p + 0.5 * np.eye(p)
    mu0 = rng.normal(size=p)
    x = mu0 + rng.standard_t(nu, size=(n, p)) @ np.linalg.cholesky(S).T
    x[n // 2 :] += 1.5 * rng.normal(size=p)  # a mean change half way
    return x, mu0, S


def _mask(n, seed=1):
    valid = np.ones(n, bool)
    rng = np.random.default_rng(seed)
    for s in rng.choice(n - 3, size=3, replace=False):
        valid[s : s + rng.integers(1, 3)] = False
    return valid


CASES = [(1, 1, 0), (2, 8, 0), (3, 12, 3), (4, 10, 9), (5, 25, 2)]

# Tolerance: 1e-9 relative, with an absolute floor of 1e-9·max|g| because g of the t-GLRT crosses
# zero (it is a difference of two sums of logarithms). Both sides are exact; what differs is the
# order of summation and the whitening transform, worth ~1e-13 here.


def _close(a, b):
    scale = max(1.0, np.nanmax(np.abs(b)))
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * scale)


@pytest.fixture(params=[False, True], ids=["one-block", "many-blocks"])
def blocks(request, monkeypatch):
    if request.param:  # force block boundaries and the thread pool on small data
        monkeypatch.setattr(glrt, "_BLOCK_ELEMENTS", 300)
        monkeypatch.setattr(glrt, "_BLOCK_WINDOWS_GAUSSIAN", 300)
        monkeypatch.setattr(glrt, "_PARALLEL_MIN_WORK", 0)
    return request.param


@pytest.mark.parametrize("p, window, min_window", CASES)
@pytest.mark.parametrize("masked", [False, True])
def test_t_glrt_matches_reference(p, window, min_window, masked, blocks):
    x, mu0, S = _case(p, seed=p + window)
    valid = _mask(len(x)) if masked else None
    g, start = glrt.glrt(glrt.t_statistic(mu0, S, 4.0), x, window, min_window, valid=valid)
    g_ref, start_ref = reference_t(x, mu0, S, 4.0, window, min_window, valid)
    assert np.array_equal(np.isnan(g), np.isnan(g_ref))
    _close(g, g_ref)
    assert np.array_equal(start, start_ref)
    assert np.allclose(glrt.glrt_t(x, mu0, S, 4.0, window, min_window, valid=valid), g, equal_nan=True)


def test_t_glrt_takes_negative_values_and_keeps_them():
    rng = np.random.default_rng(4)
    x = rng.standard_t(3, size=(300, 2))
    g = glrt.glrt_t(x, np.zeros(2), np.eye(2), 3.0, window=40, min_window=5)
    g_ref, _ = reference_t(x[:120], np.zeros(2), np.eye(2), 3.0, 40, 5)
    assert np.nanmin(g) < 0  # μ̂₁ is the sample mean, not the t-MLE: no clipping
    _close(g[:120], g_ref)


@pytest.mark.parametrize("p, window, min_window", CASES)
@pytest.mark.parametrize("masked", [False, True])
def test_gaussian_glrt_matches_reference(p, window, min_window, masked, blocks):
    x, mu0, S = _case(p, seed=10 + p)
    valid = _mask(len(x)) if masked else None
    g, start = glrt.glrt(glrt.gaussian_statistic(mu0, S), x, window, min_window, valid=valid)
    g_ref, start_ref = reference_gaussian(x, mu0, S, window, min_window, valid)
    _close(g, g_ref)
    assert np.array_equal(start, start_ref)


@pytest.mark.parametrize("masked", [False, True])
def test_univariate_glrt_is_one_gaussian_glrt_per_column(masked, blocks):
    x, mu0, S = _case(3, seed=5)
    var = np.diag(S)
    valid = _mask(len(x)) if masked else None
    g, start = glrt.glrt(glrt.univariate_statistic(mu0, var), x, 9, 2, valid=valid)
    assert g.shape == start.shape == x.shape
    for c in range(3):
        g_ref, s_ref = reference_gaussian(x[:, [c]], mu0[[c]], var[[c], None], 9, 2, valid)
        _close(g[:, c], g_ref)
        assert np.array_equal(start[:, c], s_ref)


def test_nan_rows_are_invalid_samples():
    x, mu0, S = _case(3, seed=8)
    x[20, 1] = np.nan
    valid = np.ones(len(x), bool)
    valid[20] = False
    x_clean = x.copy()
    x_clean[20] = 0.0
    g_nan = glrt.glrt_t(x, mu0, S, 5.0, 10)
    g_mask = glrt.glrt_t(x_clean, mu0, S, 5.0, 10, valid=valid)
    assert np.isnan(g_nan[20])
    np.testing.assert_array_equal(g_nan, g_mask)


def test_first_samples_and_empty_ranges_are_nan():
    x, mu0, S = _case(2, seed=9)
    g, start = glrt.glrt(glrt.t_statistic(mu0, S, 4.0), x, window=10, min_window=4)
    assert np.isnan(g[:4]).all() and (start[:4] == -1).all()
    assert np.isfinite(g[4:]).all()
    assert (start[4:] <= np.arange(4, len(x)) - 4).all()
    assert (start[4:] >= np.maximum(0, np.arange(4, len(x)) - 9)).all()


# ------------------------------------------------------------------ streaming


def _stream_all(stream, x, valid):
    out = [stream.push(row, ok) for row, ok in zip(x, valid, strict=True)]
    return np.array([o[0] for o in out]), np.array([o[1] for o in out])


@pytest.mark.parametrize("window, min_window", [(1, 0), (8, 0), (12, 5)])
def test_streams_give_the_batch_numbers(window, min_window):
    x, mu0, S = _case(3, n=90, seed=12)
    valid = _mask(len(x), seed=3)
    pairs = [
        (glrt.GlrtStream(glrt.t_statistic(mu0, S, 4.0), window, min_window),
         glrt.glrt(glrt.t_statistic(mu0, S, 4.0), x, window, min_window, valid=valid)),
        (glrt.GlrtStream(glrt.gaussian_statistic(mu0, S), window, min_window),
         glrt.glrt(glrt.gaussian_statistic(mu0, S), x, window, min_window, valid=valid)),
        (glrt.GlrtStream(glrt.univariate_statistic(mu0, np.diag(S)), window, min_window),
         glrt.glrt(glrt.univariate_statistic(mu0, np.diag(S)), x, window, min_window, valid=valid)),
    ]  # fmt: skip
    for stream, (g, start) in pairs:
        g_s, start_s = _stream_all(stream, x, valid)
        np.testing.assert_allclose(g_s, g, rtol=1e-12, atol=1e-12 * np.nanmax(np.abs(g)))
        np.testing.assert_array_equal(start_s, start)
        stream.reset()
        g_again, _ = _stream_all(stream, x, valid)
        np.testing.assert_array_equal(g_again, g_s)


# ------------------------------------------------------------------ limits and errors


def test_t_glrt_tends_to_the_gaussian_glrt_as_nu_grows():
    # (p+ν)/2·[ln(1+d₀/ν) − ln(1+d₁/ν)] = (d₀−d₁)/2 + O((p·d + d²)/ν) per term. Here d ≲ 100 and
    # p = 3, so at ν = 1e8 the relative gap is ≲ 1e-6 (measured: 3e-7 of max g). 1e-5 relative, with an
    # absolute floor at 1e-5 of the largest g for values near zero, bounds it; a wrong factor (e.g. a
    # missing 1/2) would be off by 100 %.
    x, mu0, S = _case(3, n=200, seed=13)
    g_t = glrt.glrt_t(x, mu0, S, 1e8, 30, 2)
    g_g = glrt.glrt_gaussian(x, mu0, S, 30, 2)
    np.testing.assert_allclose(g_t, g_g, rtol=1e-5, atol=1e-5 * np.nanmax(g_g))


@pytest.mark.parametrize("window, min_window", [(0, 0), (5, 5), (5, -1), (2.5, 0)])
def test_bad_window_settings_are_refused(window, min_window):
    x, mu0, S = _case(2)
    with pytest.raises(DrilldiagError, match="window"):
        glrt.glrt_gaussian(x, mu0, S, window, min_window)


def test_bad_scale_matrix_is_refused():
    x, mu0, _ = _case(2)
    with pytest.raises(DrilldiagError, match="positive definite"):
        glrt.glrt_t(x, mu0, np.array([[1.0, 2.0], [2.0, 1.0]]), 4.0, 10)


@pytest.mark.parametrize("nu", [0.0, -1.0, np.inf, np.nan])
def test_bad_degrees_of_freedom_are_refused(nu):
    x, mu0, S = _case(2)
    with pytest.raises(DrilldiagError, match="nu"):
        glrt.glrt_t(x, mu0, S, nu, 10)
    with pytest.raises(DrilldiagError, match="nu"):
        glrt.GlrtStream(glrt.t_statistic(mu0, S, nu), 10)


def test_empty_input_gives_empty_output():
    assert glrt.glrt_t(np.empty((0, 2)), np.zeros(2), np.eye(2), 4.0, 10).shape == (0,)
    assert glrt.glrt_univariate(np.empty((0, 2)), np.zeros(2), np.ones(2), 10).shape == (0, 2)


def test_t_glrt_stays_exact_across_a_large_step():
    # Centring on the newest row keeps |zᵢ − z̄ⱼ|² accurate when a step of hundreds of scale units
    # sits inside the window.
    x, mu0, S = _case(3, n=60, seed=14)
    x[30:] += 300.0
    g, start = glrt.glrt(glrt.t_statistic(mu0, S, 4.0), x, 20, 1)
    g_ref, start_ref = reference_t(x, mu0, S, 4.0, 20, 1)
    _close(g, g_ref)
    assert np.array_equal(start, start_ref)


@pytest.mark.parametrize("masked", [False, True])
@pytest.mark.parametrize("first_output", [0, 1, 11, 35, 69, 70])
def test_first_output_gives_the_whole_runs_numbers_from_that_row(first_output, masked, blocks):
    # The earlier rows are history only: g and j of the later rows are the whole run's, bit for bit
    # (g at k reads only the window ending at k), with j still counted from row 0.
    x, mu0, S = _case(3, seed=21)
    valid = _mask(len(x)) if masked else None
    statistics = [
        glrt.t_statistic(mu0, S, 4.0),
        glrt.gaussian_statistic(mu0, S),
        glrt.univariate_statistic(mu0, np.diag(S)),
    ]
    for statistic in statistics:
        g, start = glrt.glrt(statistic, x, 12, 2, valid=valid)
        g_from, start_from = glrt.glrt(statistic, x, 12, 2, valid=valid, first_output=first_output)
        assert g_from.shape == g[first_output:].shape
        assert np.array_equal(g_from, g[first_output:], equal_nan=True)
        assert np.array_equal(start_from, start[first_output:])


@pytest.mark.parametrize("first_output", [-1, 2.5])
def test_bad_first_output_is_refused(first_output):
    x, mu0, S = _case(2, seed=3)
    with pytest.raises(DrilldiagError, match="first_output"):
        glrt.glrt(glrt.t_statistic(mu0, S, 4.0), x, 10, first_output=first_output)


def test_compiled_univariate_kernel_equals_the_numpy_expression_it_replaced():
    # The suffix sums by numpy's cumsum (one addition at a time, newest row first), squared over 2(N−j).
    rng = np.random.default_rng(8)
    w = rng.standard_t(3, size=(40, 25, 3)) * 10.0 ** rng.integers(-3, 4, size=(40, 1, 1))
    sums = np.cumsum(w[:, ::-1], axis=1)[:, ::-1]
    counts = np.arange(w.shape[1], 0, -1, dtype=float)
    assert np.array_equal(glrt._univariate_kernel(w), sums * sums / (2.0 * counts[None, :, None]))


def _numpy_maximise(values, first, last):
    """The numpy expression glrt._maximise replaced (masked argmax along the window positions)."""
    m = np.arange(values.shape[1])
    allowed = (m[None, :] >= first[:, None]) & (m[None, :] <= last)
    if values.ndim == 3:
        allowed = allowed[:, :, None]
    masked = np.where(allowed, values, -np.inf)
    arg = np.argmax(masked, axis=1)
    g = np.take_along_axis(masked, np.expand_dims(arg, 1), axis=1).squeeze(1)
    empty = first > last
    if values.ndim == 3:
        empty = np.broadcast_to(empty[:, None], g.shape)
    return np.where(empty, np.nan, g), np.where(empty, -1, arg)


@pytest.mark.parametrize("shape", [(300, 12), (300, 12, 3)])
def test_compiled_maximise_equals_the_numpy_expression_it_replaced(shape):
    # Ties (values rounded to a few levels), −∞, +∞ and NaN inside and outside the allowed range, and
    # ranges that are empty, start at 0 or begin past the last position.
    rng = np.random.default_rng(5)
    values = np.round(rng.normal(size=shape), 1)
    specials = rng.random(size=shape)
    values[specials < 0.03] = -np.inf
    values[(specials >= 0.03) & (specials < 0.05)] = np.inf
    values[(specials >= 0.05) & (specials < 0.07)] = np.nan
    values[:20] = -np.inf  # every allowed value −∞: numpy's argmax answers 0
    first = rng.integers(0, 14, size=shape[0])
    for last in (0, 5, 11):
        g, arg = glrt._maximise(values, first, last)
        g_ref, arg_ref = _numpy_maximise(values, first, last)
        assert np.array_equal(g, g_ref, equal_nan=True)
        assert np.array_equal(arg, arg_ref)
        assert arg.dtype == arg_ref.dtype and g.shape == g_ref.shape

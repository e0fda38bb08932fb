"""The compiled fit along each direction (line_fit.t_line_fits) against the numpy expression it replaced."""

import numpy as np
import pytest

from drilldiag.detection import isolation, line_fit


def _numpy_fits(whitened, mu0, chol, nu, profile, directions, iterations):
    """The numpy expression isolate_likelihood computed before it was compiled (kept here verbatim as
    the reference)."""
    p = whitened.shape[1]
    y = (whitened - mu0) @ chol
    s = (profile[None, :, :] * directions[:, None, :]) @ chol
    yy = (y * y).sum(axis=1)
    sy = (s * y[None]).sum(axis=2)
    ss = (s * s).sum(axis=2)
    v = np.zeros(len(directions))
    for _ in range(iterations):
        r2 = yy - 2 * v[:, None] * sy + v[:, None] ** 2 * ss
        w = (nu + p) / (nu + np.maximum(r2, 0.0))
        denom = np.einsum("cm,cm->c", w, ss)
        v_new = np.where(
            denom > 0, np.maximum(0.0, np.einsum("cm,cm->c", w, sy) / np.where(denom > 0, denom, 1)), 0
        )
        done = np.all(np.abs(v_new - v) <= 1e-10 * np.maximum(1.0, np.abs(v)))
        v = v_new
        if done:
            break
    r2 = np.maximum(yy - 2 * v[:, None] * sy + v[:, None] ** 2 * ss, 0.0)
    terms = np.log1p(yy / nu) - np.log1p(r2 / nu)
    gain = (nu + p) / 2 * np.sum(terms, axis=1)
    # The rounding scale of the sum: a sum of m terms is exact to m·eps·Σ|terms|.
    return gain, v, (nu + p) / 2 * np.abs(terms).sum(axis=1)


def _case(rng, m, p, n_c, nu, zero_rows=0, opposite=0):
    a = rng.standard_normal((p, p))
    chol = np.linalg.cholesky(np.linalg.inv(a @ a.T + p * np.eye(p)))
    directions = rng.standard_normal((n_c, p)) * rng.uniform(0.1, 3.0, (n_c, 1))
    step = rng.uniform(0.2, 1.5, (m, p))
    change = directions[0] * rng.uniform(0.0, 2.0)
    whitened = rng.standard_t(max(nu, 2.1), (m, p)) + step * change
    mu0 = rng.standard_normal(p) * 0.1
    directions[1 : 1 + zero_rows] = 0.0  # ss = 0: a zero denominator
    directions[1 + zero_rows : 1 + zero_rows + opposite] = -directions[0]  # v clamps to 0
    return whitened, mu0, chol, float(nu), step, directions


@pytest.mark.parametrize("seed", range(6))
def test_compiled_fit_equals_the_numpy_expression(seed):
    rng = np.random.default_rng(seed)
    worst_gain = worst_v = 0.0
    for _ in range(80):
        m = int(rng.integers(1, 420))
        p = int(rng.integers(1, 7))
        n_c = int(rng.integers(3, 14))
        nu = float(rng.choice([2.5, 5.0, 11.9, 40.0, 1e6, 1e12]))
        args = _case(rng, m, p, n_c, nu, zero_rows=int(rng.integers(0, 2)), opposite=int(rng.integers(0, 2)))
        gain, v = line_fit.t_line_fits(*args, isolation.IRLS_ITERATIONS)
        ref_gain, ref_v, scale = _numpy_fits(*args, isolation.IRLS_ITERATIONS)
        assert np.all(np.isfinite(gain)) and np.all(v >= 0)
        # Exactly zero where the numpy expression is: no change along a direction gains nothing.
        assert np.array_equal(v == 0, ref_v == 0)
        assert np.array_equal(gain[ref_v == 0], ref_gain[ref_v == 0])
        worst_gain = max(worst_gain, float(np.max(np.abs(gain - ref_gain) / np.maximum(scale, 1e-300))))
        worst_v = max(worst_v, float(np.max(np.abs(v - ref_v) / np.maximum(np.abs(ref_v), 1e-300))))
    assert worst_gain <= 1e-12
    assert worst_v <= 1e-12


def test_a_zero_direction_has_no_magnitude_and_no_gain():
    rng = np.random.default_rng(7)
    whitened, mu0, chol, nu, step, directions = _case(rng, 150, 4, 5, 11.9)
    directions[2] = 0.0
    gain, v = line_fit.t_line_fits(whitened, mu0, chol, nu, step, directions, 30)
    assert v[2] == 0.0 and gain[2] == 0.0


@pytest.mark.parametrize("n", [*range(1, 20), 127, 128, 129, 255, 256, 257, 1000, 4099])
def test_pairwise_sum_is_numpys(n):
    a = np.random.default_rng(n).standard_normal(n) * 10.0 ** np.random.default_rng(n + 1).uniform(-8, 8, n)
    assert line_fit._pairwise_sum(a, 0, n) == np.sum(a)
    assert line_fit._pairwise_sum(np.r_[1.0, a], 1, n) == np.sum(a)

"""The compiled circulating step of the reference tracker against the numpy expression it replaced."""

import numpy as np
import pytest

from drilldiag.pipeline import reference_step


def _numpy_step(raw, predicted, drift, plateau, scale, noise, short, sigma, friction, short_gain,
                pending_sigmas, offset_variance, drift_gain, friction_weight):  # fmt: skip
    """ReferenceTracker.push's circulating arithmetic as numpy wrote it (the reference)."""
    deviation = raw - (predicted + drift + plateau)
    x = deviation / (scale * noise)
    short += short_gain * (x - short)
    pending = pending_sigmas * sigma * np.sqrt(1.0 + offset_variance)
    if not np.any(np.abs(short) > pending):
        weight = np.ones(len(raw))
        weight[friction] = friction_weight
        drift += drift_gain * weight * deviation
    return x


@pytest.mark.parametrize("seed", range(4))
def test_the_compiled_step_equals_the_numpy_expression_exactly(seed):
    rng = np.random.default_rng(seed)
    for _ in range(300):
        n = int(rng.integers(2, 10))
        friction = np.ones(n, dtype=bool)
        friction[int(rng.integers(0, n))] = False
        theta_bar = rng.uniform(0.1, 30.0, n)
        raw = theta_bar * rng.normal(1.0, 0.02, n)
        if rng.random() < 0.1:
            raw[int(rng.integers(0, n))] = np.nan  # the tracker does not call it so, but NaN must pass
        predicted = theta_bar * rng.normal(1.0, 0.01, n)
        drift, plateau = rng.normal(0, 0.01, n), rng.normal(0, 0.01, n)
        scale = theta_bar * rng.uniform(0.1, 10.0)
        noise, sigma = rng.uniform(0.5, 4.0, n), rng.uniform(0.1, 1.0, n)
        short = rng.normal(0, rng.choice([0.1, 3.0]), n)  # both sides of the pending test
        arrays = [raw, predicted, drift, plateau, scale, noise, short, sigma]
        offset_variance = float(rng.choice([0.0, rng.uniform(0, 3)]))
        scalars = [0.1 / 30, 3.0, offset_variance, 0.1 / 1200, float(rng.choice([1.0, rng.uniform(0, 1)]))]
        mine = [a.copy() for a in arrays]
        theirs = [a.copy() for a in arrays]
        x = reference_step.circulating_residual(*mine, friction, *scalars)
        x_ref = _numpy_step(*theirs, friction, *scalars)
        assert np.array_equal(x, x_ref, equal_nan=True)
        for a, b in zip(mine, theirs, strict=True):  # short and drift updated in place, alike
            assert np.array_equal(a, b, equal_nan=True)

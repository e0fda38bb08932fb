"""The live spike rule's running median against np.median of the same window (brute force)."""

import math

import numpy as np
import pytest

from drilldiag.sensors.live import RunningMedian


@pytest.mark.parametrize("n", [1, 2, 3, 10, 11])
def test_the_running_median_is_np_median_of_the_last_n_values_at_every_sample(n):
    rng = np.random.default_rng(n)
    # Repeats (a frozen reading, equal values to remove), NaN dropouts, infinities, and both zeros.
    values = np.round(rng.normal(size=3000), 1)
    values[rng.random(values.size) < 0.03] = np.nan
    values[rng.random(values.size) < 0.01] = np.inf
    values[rng.random(values.size) < 0.01] = -np.inf
    values[rng.random(values.size) < 0.02] = -0.0
    running = RunningMedian(n)
    for k, x in enumerate(values):
        running.push(float(x))
        got = running.median()
        if k + 1 < n:
            assert got is None
            continue
        want = float(np.median(values[k + 1 - n : k + 1]))
        assert (math.isnan(got) and math.isnan(want)) or got == want, (k, got, want)

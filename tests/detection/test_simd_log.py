"""The SIMD-friendly ln(1 + t) against the C library's log1p: within one unit in the last place."""

from __future__ import annotations

import math

import numba
import numpy as np

from drilldiag.detection import simd_log


@numba.njit(error_model="numpy")
def _log1p_all(t):
    out = np.empty_like(t)
    for i in range(t.size):
        out[i] = simd_log.log1p(t[i])
    return out


def test_log1p_is_within_one_ulp_of_the_c_library():
    rng = np.random.default_rng(3)
    t = np.concatenate(
        [
            rng.exponential(1.0, 200_000),  # the t-GLRT's d/ν: mostly of order one
            10.0 ** rng.uniform(-300, 300, 200_000),
            rng.uniform(0.0, 1e-8, 20_000),  # where log1p differs from log(1 + t)
            [0.0, 5e-324, 1e-16, math.sqrt(2) - 1, 1.0, 2.0, 1.5, 3.0, 1e308],
        ]
    )
    ours = _log1p_all(t)
    theirs = np.log1p(t)
    assert np.all(np.abs(ours - theirs) <= np.spacing(np.abs(theirs)) * (1 + 1e-12))


def test_log1p_of_infinity_is_infinity():
    assert _log1p_all(np.array([math.inf]))[0] == math.inf

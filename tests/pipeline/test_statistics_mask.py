"""GLRT traces computed only on a mask's stretches are the full traces there, bit for bit.

The calibration fits its thresholds on the H0 samples' statistics alone and computes the traces only
there (pipeline/calibration.py); the diagnosis computes localization only while alarmed. Both rely on
each stretch, given its window's history, giving exactly the numbers of the whole-log run.
"""

from __future__ import annotations

import numpy as np

from drilldiag.estimation.tdist import MultivariateT
from drilldiag.pipeline.statistics import GaussianFit, detection_glrts, traces


def test_masked_traces_equal_the_full_traces_on_the_mask():
    rng = np.random.default_rng(11)
    n, p, window, min_window = 900, 3, 40, 3
    x = rng.standard_t(5, size=(n, p))
    x[500:] += 0.7  # a step, so that the statistics are not all near zero
    valid = np.ones(n, dtype=bool)
    valid[300:320] = False  # a pump stop: the windows restart after it
    mask = np.zeros(n, dtype=bool)
    mask[10:100] = mask[310:480] = mask[470:700] = mask[880:] = True  # from the first rows, overlapping
    mask[0:2] = mask[200:203] = mask[720] = True  # stretches shorter than their history
    stats = detection_glrts(
        MultivariateT(np.zeros(p), np.eye(p), 5.0, 0, True, 0.0), GaussianFit(np.zeros(p), np.eye(p))
    )
    full_g, full_start = traces(stats, x, x, valid, window, min_window)
    part_g, part_start = traces(stats, x, x, valid, window, min_window, mask=mask)
    for name in stats:
        assert np.array_equal(part_g[name][mask], full_g[name][mask], equal_nan=True), name
        assert np.array_equal(part_start[name][mask], full_start[name][mask]), name
        assert np.isnan(part_g[name][~mask]).all(), name

"""Is the calibration interval one operating condition? First half against second half of its whitened
Θ_D residuals: an incident or an operating change inside the interval that the calibration cannot
represent moves their mean between the halves (docs/method.md, "Calibration interval stationarity").

The test: per Θ_D channel, the means of non-overlapping blocks of N_D samples (the detection window, so
that the residuals' slow colour is inside each block's variance), Welch's two-sample t-test between the
first and the second half's blocks, at a family-wise level STATIONARITY_LEVEL (Bonferroni over channels).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import stats

from drilldiag.pipeline.front_end import DETECTION_CHANNELS

#: Family-wise probability of warning about a stationary interval.
STATIONARITY_LEVEL = 1e-3
#: Fewest blocks per half for the test to be made.
MIN_BLOCKS_PER_HALF = 4


def stationarity_notices(
    whitened: np.ndarray,
    window: int,
    interval: tuple[float, float],
    channels: Sequence[str] = DETECTION_CHANNELS,
) -> tuple[str, ...]:
    """Notices (empty when stationary) for the (n, len(channels)) whitened Θ_D residuals of the H0 samples
    (``channels``: the sensor layout's detection channels, the full layout's by default)."""
    n_blocks = len(whitened) // window
    half = n_blocks // 2
    if half < MIN_BLOCKS_PER_HALF:
        return ()
    means = whitened[: n_blocks * window].reshape(n_blocks, window, -1).mean(axis=1)
    first, second = means[:half], means[half : 2 * half]
    level = STATIONARITY_LEVEL / len(channels)
    moved = []
    for c, name in enumerate(channels):
        t, p = stats.ttest_ind(first[:, c], second[:, c], equal_var=False)
        if np.isfinite(p) and p < level:
            moved.append(f"{name} (Welch t = {t:.1f}, p = {p:.1g})")
    if not moved:
        return ()
    return (
        f"calibration interval {interval[0]:g}:{interval[1]:g} s is not one steady condition: the mean of "
        f"the whitened residuals of {', '.join(moved)} differs between its first and second half "
        f"(level {STATIONARITY_LEVEL:g}); it may hold an incident or an operating change the calibration "
        "cannot represent, so thresholds and references from it are doubtful: choose another interval",
    )

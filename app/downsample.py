"""Server-side min-max downsampling: a long trace keeps its peaks with ~2,000 points per view.

Each bucket of consecutive samples contributes its minimum and its maximum, in time order, so spikes
(the thing an operator looks for) survive and a figure stays a few hundred kB whatever the log length.
NaN samples never win a bucket unless the whole bucket is NaN, so data gaps stay visible as gaps.
"""

from __future__ import annotations

import numpy as np

DEFAULT_POINTS = 1000


def visible_slice(x: np.ndarray, x_range: tuple[float, float] | None) -> slice:
    """Rows of a sorted x inside x_range, plus one neighbour on each side so lines reach the edges."""
    if x_range is None:
        return slice(0, len(x))
    lo = max(int(np.searchsorted(x, x_range[0], "left")) - 1, 0)
    hi = min(int(np.searchsorted(x, x_range[1], "right")) + 1, len(x))
    return slice(lo, hi)


def minmax_indices(y: np.ndarray, max_points: int = DEFAULT_POINTS) -> np.ndarray:
    """Sorted row indices of the min and max of each of max_points // 2 equal buckets of y."""
    n = len(y)
    if n <= max_points:
        return np.arange(n)
    buckets = max(max_points // 2, 1)
    size = -(-n // buckets)
    padded = np.full(buckets * size, np.nan)
    padded[:n] = y
    rows = padded.reshape(buckets, size)
    nan = np.isnan(rows)
    lows = np.argmin(np.where(nan, np.inf, rows), axis=1)
    highs = np.argmax(np.where(nan, -np.inf, rows), axis=1)
    base = np.arange(buckets) * size
    picked = np.sort(
        np.stack([base + np.minimum(lows, highs), base + np.maximum(lows, highs)], axis=1), axis=1
    )
    picked = np.unique(picked.ravel())
    return picked[picked < n]


def downsample(
    x: np.ndarray, y: np.ndarray, x_range: tuple[float, float] | None = None, max_points: int = DEFAULT_POINTS
) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) restricted to x_range and reduced to at most max_points by min-max buckets."""
    window = visible_slice(x, x_range)
    xs, ys = x[window], y[window]
    keep = minmax_indices(ys, max_points)
    return xs[keep], ys[keep]

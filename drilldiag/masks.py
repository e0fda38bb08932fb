"""Runs of a boolean mask: the [start, stop) row ranges where it holds (monitored stretches, alarms,
gaps, bridged rows). One helper for every stage that needs them."""

from __future__ import annotations

import numpy as np


def true_runs(mask: np.ndarray) -> tuple[tuple[int, int], ...]:
    """[start, stop) ranges of consecutive True entries of a 1-D mask, in order."""
    edges = np.diff(np.concatenate([[0], np.asarray(mask, dtype=bool).astype(np.int8), [0]]))
    return tuple(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist(), strict=True))

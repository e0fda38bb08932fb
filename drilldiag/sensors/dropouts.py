"""Dropouts: a channel with no reading. The reader bridges short gaps (drilldiag.logs.validation); what it
leaves as NaN is a dropout of that channel."""

from __future__ import annotations

import numpy as np


def dropouts(x: np.ndarray) -> np.ndarray:
    """Samples where the channel has no finite value."""
    return ~np.isfinite(x)

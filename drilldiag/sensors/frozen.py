"""Frozen (flat-lined) transmitter: a measured channel that repeats its last value far longer than its
noise ever lets it under H0."""

from __future__ import annotations

import numpy as np

from drilldiag.logs import columns
from drilldiag.sensors import signals
from drilldiag.sensors.noise import ChannelNoise
from drilldiag.sensors.timescales import HYDRAULIC_TIME_S, samples

#: A held value is frozen once it has lasted this many times the longest hold seen under H0 ...
HOLD_FACTOR = 3
#: ... and at least this long (two hydraulic time constants: every live transmitter has moved by then).
MIN_FROZEN_S = 2.0 * HYDRAULIC_TIME_S
#: Commanded or actuator channels: a stroke counter at zero with the pumps off, a choke held fully open,
#: repeat legitimately; only transmitters are checked.
NOT_CHECKED = (columns.PUMP_FLOW, columns.BACKPRESSURE_PUMP_FLOW, columns.CHOKE_OPENING)


def frozen_samples(noise: ChannelNoise, sample_period_s: float) -> int:
    """How many repeats in a row make a channel frozen."""
    return max(samples(MIN_FROZEN_S, sample_period_s), HOLD_FACTOR * (noise.longest_hold + 1))


def frozen(x: np.ndarray, noise: ChannelNoise, sample_period_s: float) -> np.ndarray:
    """Samples at which the channel has repeated one value for :func:`frozen_samples` samples or more."""
    return signals.hold_runs(x) >= frozen_samples(noise, sample_period_s)

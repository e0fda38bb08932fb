"""Spikes: a single sample further from the running median than any H0 noise takes it, with the next
sample back. A hydraulic transient (an incident's onset, a pump ramp) moves the reading and stays, so
it is no spike; a spiked sample is held at its channel's last good value (one sample does not mute the
diagnosis). The rule reads one sample ahead: a spike is known when its channel has come back."""

from __future__ import annotations

import numpy as np

from drilldiag.sensors import signals
from drilldiag.sensors.noise import ChannelNoise
from drilldiag.sensors.timescales import HYDRAULIC_TIME_S, samples

#: "Back": the next sample within this fraction of the spike limit of the same running median.
BACK_FRACTION = 0.5


def spikes(x: np.ndarray, noise: ChannelNoise, sample_period_s: float) -> np.ndarray:
    """Samples k deviating from the median of the HYDRAULIC_TIME_S before them by more than the channel's
    ``spike_limit``, while sample k+1 is within BACK_FRACTION of that limit of the same median."""
    n = samples(HYDRAULIC_TIME_S, sample_period_s, at_least=3)
    median = x - signals.median_deviation(x, n)
    following = np.r_[x[1:], np.nan]
    with np.errstate(invalid="ignore"):
        out = np.abs(x - median) > noise.spike_limit
        return out & (np.abs(following - median) <= BACK_FRACTION * noise.spike_limit)


def hold_last_good(x: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """x with every ``bad`` sample replaced by the last sample before it that is not bad."""
    k = np.arange(len(x))
    last_good = np.maximum.accumulate(np.where(bad, 0, k))
    return x[last_good]

"""A return-flow meter reading zero while the pumps run, reached faster than the hydraulics can stop the
returns (a total loss drains them over the loop's time constants, and the pressures answer it)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from drilldiag.sensors import signals
from drilldiag.sensors.noise import ChannelNoise
from drilldiag.sensors.timescales import HYDRAULIC_TIME_S, samples

#: "Zero" is within this many white-noise σ of the meter (its zero noise is no larger than its noise).
ZERO_SIGMAS = 5.0


def zero_flow(
    q_c: np.ndarray, q_p: np.ndarray, noise: ChannelNoise, min_flow_lpm: float, sample_period_s: float
) -> np.ndarray:
    """Samples where q_c reads zero with q_p at or above ``min_flow_lpm`` (the rig state's pumping
    floor), from a sample at which q_c read at least that floor less than HYDRAULIC_TIME_S before."""
    with np.errstate(invalid="ignore"):
        at_zero = (np.abs(q_c) <= ZERO_SIGMAS * noise.sigma) & (q_p >= min_flow_lpm)
    n = samples(HYDRAULIC_TIME_S, sample_period_s)
    recent = pd.Series(q_c).shift(1).rolling(n, min_periods=1).max().to_numpy()
    with np.errstate(invalid="ignore"):
        onset = at_zero & (recent >= min_flow_lpm)
    return signals.latch(onset, at_zero)

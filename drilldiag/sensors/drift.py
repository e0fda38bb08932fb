"""A drifting annulus transmitter: one annulus pressure moving alone while the pressures on either side
of it and the standpipe stay put. Every downhole incident moves the standpipe pressure and more than one
annulus pressure (a pack-off raises every pressure below it, a loss lowers every one above the bit), so a
pressure that moves alone is its transmitter.

"Stay put" is over the whole comparison window, not only end to end: a pressure that went and came
back within it moved. The net change alone can cancel — a 0.3 bar pack-off that began 60 s after a
washout ended raised the standpipe by as much as its recovery from the washout's end had left to fall,
and read as a drift of the transmitter just below the pack-off (so the event lost its position)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.sensors import signals
from drilldiag.sensors.noise import ChannelNoise, relative_to_neighbours
from drilldiag.sensors.timescales import DRIFT_WINDOW_S, SMOOTHING_S, samples

#: Moving: the change over DRIFT_WINDOW_S beyond this many of its H0 σ. The same band ends the fault:
#: the pressure is back, relative to its neighbours, within it of where it was before it moved (a
#: narrower band would outlast the fault by the slow wander of minutes of transmitter noise).
MOVING_SIGMAS = 6.0
#: Still: each neighbour and the standpipe changed by less than this many of their H0 σ.
STILL_SIGMAS = 3.0


def drift(
    log: Log, channel: str, neighbours: tuple[str, str], noise: Mapping[str, ChannelNoise]
) -> np.ndarray:
    """Samples at which ``channel`` has moved alone and not yet come back relative to its neighbours."""
    dt = log.sample_period_s
    n_smooth, n_lag = samples(SMOOTHING_S, dt), samples(DRIFT_WINDOW_S, dt)
    tolerance = noise[channel].relative_lag_sigma
    relative = signals.trailing_mean(relative_to_neighbours(log, channel, neighbours), n_smooth)
    change = np.full(len(relative), np.nan)
    change[n_lag:] = relative[n_lag:] - relative[:-n_lag]
    with np.errstate(invalid="ignore"):
        onset = np.abs(change) > MOVING_SIGMAS * tolerance
        for other in (*neighbours, columns.PUMP_PRESSURE):
            moved = signals.largest_lagged_excursion(log.column(other), n_smooth, n_lag)
            onset &= moved < STILL_SIGMAS * noise[other].lag_sigma
    mask = np.zeros(len(relative), dtype=bool)
    k = _next(onset, 0)
    while k is not None:
        anchor = relative[k - n_lag]
        with np.errstate(invalid="ignore"):
            back = np.abs(relative[k:] - anchor) < MOVING_SIGMAS * tolerance
        end = k + int(np.argmax(back)) if back.any() else len(relative)
        mask[k:end] = True
        # The next drift is a change measured wholly after this one: the way back is not a new drift.
        k = _next(onset, end + n_lag)
    return mask


def _next(onset: np.ndarray, start: int) -> int | None:
    hits = np.flatnonzero(onset[start:])
    return start + int(hits[0]) if len(hits) else None

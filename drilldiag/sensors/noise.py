"""Each channel's noise, measured on the calibration (H0) interval: what every sensor rule's tolerance is
built from (docs/method.md, "Sensor validation")."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.sensors import signals
from drilldiag.sensors.timescales import DRIFT_WINDOW_S, HYDRAULIC_TIME_S, SMOOTHING_S, samples

#: A spike must exceed this many white-noise σ of its channel ...
SPIKE_SIGMAS = 50.0
#: ... and this multiple of the largest deviation from the running median seen under H0. The
#: transmitters' noise is heavy-tailed: in the bundled samples single samples reach 43 σ, and up to 3.4
#: times the largest of their 10-minute H0 interval, within 40 minutes of clean data.
SPIKE_H0_MARGIN = 4.0


@dataclass(frozen=True)
class ChannelNoise:
    """One channel's noise under H0, in its own unit.

    ``sigma``: white noise from first differences (robust σ of Δx / √2); ``longest_hold``: the most
    samples in a row that repeat the one before (quantisation, a slow logger); ``spike_limit``: the
    one-sample deviation from the running median (over HYDRAULIC_TIME_S) that counts as a spike;
    ``lag_sigma``: robust σ of the change of the SMOOTHING_S mean over DRIFT_WINDOW_S; ``relative_lag_sigma``
    the same for an annulus pressure minus the mean of its two neighbours (NaN for other channels).
    """

    sigma: float
    longest_hold: int
    spike_limit: float
    lag_sigma: float
    relative_lag_sigma: float = float("nan")


def annulus_neighbours(log: Log) -> dict[str, tuple[str, str]]:
    """(below, above) of each annulus pressure of the log (:func:`neighbours_of`)."""
    return neighbours_of(log.n_annulus, columns.BIT_PRESSURE in log.frame)


def neighbours_of(n_annulus: int, bit_pressure: bool) -> dict[str, tuple[str, str]]:
    """(below, above) of each annulus pressure: p_a,i-1 or p_d under it, p_a,i+1 or p_c above it (p_a,1
    has none without p_d)."""
    names = columns.annulus_pressures(n_annulus)
    below_first = columns.BIT_PRESSURE if bit_pressure else None
    out = {}
    for i, name in enumerate(names):
        below = names[i - 1] if i > 0 else below_first
        above = names[i + 1] if i + 1 < len(names) else columns.CHOKE_PRESSURE
        if below is not None:
            out[name] = (below, above)
    return out


def relative_to_neighbours(log: Log, channel: str, neighbours: tuple[str, str]) -> np.ndarray:
    """An annulus pressure minus the mean of its two neighbours: what moves when it moves alone."""
    below, above = neighbours
    return log.column(channel) - 0.5 * (log.column(below) + log.column(above))


def validated_channels(log: Log) -> tuple[str, ...]:
    """The measured channels the rules look at (every canonical column but time)."""
    return tuple(c for c in columns.canonical(log.n_annulus)[1:] if c in log.frame)


def measure_noise(log: Log, interval: Sequence[float]) -> dict[str, ChannelNoise]:
    """:class:`ChannelNoise` of every validated channel, from the rows of ``interval`` (start_s, end_s)."""
    t = log.time_s
    rows = (t >= interval[0]) & (t <= interval[1])
    dt = log.sample_period_s
    n_spike = samples(HYDRAULIC_TIME_S, dt, at_least=3)
    n_smooth, n_lag = samples(SMOOTHING_S, dt), samples(DRIFT_WINDOW_S, dt)
    neighbours = annulus_neighbours(log)
    out = {}
    for c in validated_channels(log):
        x = log.column(c)
        h0 = x[rows]
        sigma = white_sigma(h0)
        deviation = np.abs(signals.median_deviation(x, n_spike)[rows])
        largest = float(np.nanmax(deviation)) if np.isfinite(deviation).any() else 0.0
        relative = float("nan")
        if c in neighbours:
            r = relative_to_neighbours(log, c, neighbours[c])
            relative = signals.robust_sigma(signals.lagged_change(r, n_smooth, n_lag)[rows])
        out[c] = ChannelNoise(
            sigma=float(sigma),
            longest_hold=int(signals.hold_runs(h0).max(initial=0)),
            spike_limit=max(SPIKE_SIGMAS * sigma, SPIKE_H0_MARGIN * largest),
            lag_sigma=signals.robust_sigma(signals.lagged_change(x, n_smooth, n_lag)[rows]),
            relative_lag_sigma=relative,
        )
    return out


def white_sigma(h0: np.ndarray) -> float:
    """White-noise σ of a channel's H0 samples: robust σ of its first differences over √2."""
    return signals.robust_sigma(np.diff(h0)) / np.sqrt(2.0)


def measured_on(log: Log, interval: Sequence[float], noise: Mapping[str, ChannelNoise]) -> bool:
    """Whether ``noise`` was measured on these rows of this log (every channel's white-noise σ agrees):
    a calibration made on another log (a saved one) cannot be re-fitted on its interval here."""
    t = log.time_s
    rows = (t >= interval[0]) & (t <= interval[1])
    return bool(noise) and all(
        c in log.frame and np.isclose(white_sigma(log.column(c)[rows]), n.sigma, rtol=1e-12, equal_nan=True)
        for c, n in noise.items()
    )


def intermittent(noise: Mapping[str, ChannelNoise], channel: str) -> bool:
    """A channel with no two readings in a row on H0: one sent by mud pulse (drilldiag.logs.pulsed),
    blank between its own samples by design, so its blanks are no dropout."""
    n = noise.get(channel)
    return n is not None and not np.isfinite(n.sigma)


def noise_of(noise: Mapping[str, ChannelNoise], channel: str) -> ChannelNoise | None:
    """The channel's noise if it was measured and is usable (a positive, finite σ)."""
    n = noise.get(channel)
    return n if n is not None and np.isfinite(n.sigma) and n.sigma > 0 else None

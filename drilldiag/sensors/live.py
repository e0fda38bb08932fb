"""The sensor rules one sample at a time, for live monitoring (:class:`SensorStream`).

The same rules and tolerances as the batch :func:`~drilldiag.sensors.validate.check_sensors`, each kept
causal with a bounded look-back: the frozen rule counts repeats, the zero-flow rule keeps the return flow
of the last HYDRAULIC_TIME_S, the drift rule the SMOOTHING_S readings and DRIFT_WINDOW_S smoothed values
it compares, and a drift remembers the level it left until it is back. One difference, because the
batch spike rule reads one sample ahead: live, a spike is listed when the next sample has come back, and
it is not repaired (its one sample has already gone through the diagnosis).
"""

from __future__ import annotations

import math
from bisect import bisect_left, insort
from collections import deque
from collections.abc import Mapping

from drilldiag.logs import columns
from drilldiag.sensors.drift import MOVING_SIGMAS, STILL_SIGMAS
from drilldiag.sensors.faults import DRIFT, DROPOUT, FROZEN, SPIKE, ZERO_FLOW, SensorFault
from drilldiag.sensors.frozen import NOT_CHECKED, frozen_samples
from drilldiag.sensors.noise import ChannelNoise, intermittent, neighbours_of, noise_of
from drilldiag.sensors.spikes import BACK_FRACTION
from drilldiag.sensors.timescales import DRIFT_WINDOW_S, HYDRAULIC_TIME_S, SMOOTHING_S, samples
from drilldiag.sensors.zero_flow import ZERO_SIGMAS


class RunningMedian:
    """The median of the last n pushed values as ``np.median`` gives it (NaN while any of them is NaN,
    the mean of the middle two for an even n), None until n have come: a sorted copy of the window is kept
    up to date, so a sample costs a bisection and a shift of n floats instead of a sort."""

    def __init__(self, n: int) -> None:
        self._n = n
        self._window: deque[float] = deque(maxlen=n)
        self._sorted: list[float] = []
        self._nan = 0  # NaNs in the window, which the sorted copy cannot hold

    def push(self, x: float) -> None:
        if len(self._window) == self._n:
            old = self._window[0]
            if math.isnan(old):
                self._nan -= 1
            else:
                del self._sorted[bisect_left(self._sorted, old)]
        self._window.append(x)
        if math.isnan(x):
            self._nan += 1
        else:
            insort(self._sorted, x)

    def median(self) -> float | None:
        if len(self._window) < self._n:
            return None
        if self._nan:
            return math.nan
        middle = self._n // 2
        if self._n % 2:
            return self._sorted[middle]
        return (self._sorted[middle - 1] + self._sorted[middle]) / 2


class _LaggedChange:
    """signals.lagged_change and signals.largest_lagged_excursion one sample at a time: the trailing
    mean, how much it moved and how far it went either way over the last n_lag samples (running
    maximum and minimum of the window in monotonic queues, O(1) a sample)."""

    def __init__(self, n_smooth: int, n_lag: int) -> None:
        self._raw: deque[float] = deque(maxlen=n_smooth)
        self._smooth: deque[float] = deque(maxlen=n_lag + 1)
        self._k = -1  # index of the latest sample
        self._last_nan = -1  # index of the latest NaN smoothed value
        self._high: deque[tuple[int, float]] = deque()  # (index, value), values decreasing
        self._low: deque[tuple[int, float]] = deque()  # values increasing

    def push(self, x: float) -> tuple[float, float, float]:
        self._raw.append(x)
        full = len(self._raw) == self._raw.maxlen
        smooth = sum(self._raw) / len(self._raw) if full else math.nan
        self._smooth.append(smooth)
        self._k += 1
        first = self._k - self._smooth.maxlen + 1  # the window's first (anchor) sample
        if math.isnan(smooth):
            self._last_nan = self._k
        else:
            while self._high and self._high[-1][1] <= smooth:
                self._high.pop()
            while self._low and self._low[-1][1] >= smooth:
                self._low.pop()
            self._high.append((self._k, smooth))
            self._low.append((self._k, smooth))
        for queue in (self._high, self._low):
            while queue and queue[0][0] < first:
                queue.popleft()
        if len(self._smooth) < self._smooth.maxlen:
            return smooth, math.nan, math.nan
        anchor = self._smooth[0]
        if self._last_nan >= first:
            return smooth, smooth - anchor, math.nan
        return smooth, smooth - anchor, max(self._high[0][1] - anchor, anchor - self._low[0][1])


class _Drift:
    """drift.drift for one annulus pressure, one sample at a time."""

    def __init__(self, tolerance: float, still: Mapping[str, float], n_smooth: int, n_lag: int) -> None:
        self.band = MOVING_SIGMAS * tolerance
        self.still = still  # other channel -> the largest excursion that is "still"
        self._relative = _LaggedChange(n_smooth, n_lag)
        self._others = {c: _LaggedChange(n_smooth, n_lag) for c in still}
        self._anchor: float | None = None
        self._lag = n_lag
        # Counts down to the first sample a new onset may count at: one comparison window after a drift,
        # so that the way back is not a new drift.
        self._quiet = 0

    def push(self, relative: float, others: Mapping[str, float]) -> bool:
        smooth, change, _ = self._relative.push(relative)
        onset = abs(change) > self.band
        for c, limit in self.still.items():
            onset &= self._others[c].push(others[c])[2] < limit
        self._quiet -= 1
        if self._anchor is None and onset and self._quiet < 0:
            self._anchor = smooth - change
        if self._anchor is not None and abs(smooth - self._anchor) < self.band:
            self._anchor, self._quiet = None, self._lag - 1
        return self._anchor is not None


class SensorStream:
    """``push(sample)`` returns the (channel, kind) pairs faulty at that sample; ``faults`` lists the
    flagged stretches so far, as :meth:`SensorCheck.faults` does for a whole log."""

    def __init__(
        self,
        noise: Mapping[str, ChannelNoise],
        n_annulus: int,
        bit_pressure: bool,
        min_flow_lpm: float,
        sample_period_s: float,
    ) -> None:
        self.noise, self.min_flow = noise, min_flow_lpm
        dt = sample_period_s
        # The channels validated are those whose noise the calibration measured (the log's channels).
        self._channels = tuple(noise)
        self._dropouts = tuple(c for c in noise if not intermittent(noise, c))
        self._frozen_after = {
            c: frozen_samples(n, dt)
            for c in self._channels
            if c not in NOT_CHECKED and (n := noise_of(noise, c)) is not None
        }
        self._holds = dict.fromkeys(self._frozen_after, 0)
        self._n_spike = samples(HYDRAULIC_TIME_S, dt, at_least=3)
        self._spiked = tuple(c for c in self._channels if noise_of(noise, c) is not None)
        self._medians = {c: RunningMedian(self._n_spike) for c in self._spiked}  # of the samples before this
        self._previous = dict.fromkeys(self._channels, math.nan)  # each channel's last reading
        self._candidate: dict[str, tuple[float, float]] = {}  # channel -> (its median, time) of a spike
        self._qc = noise_of(noise, columns.CHOKE_FLOW)
        self._returns: deque[float] = deque(maxlen=samples(HYDRAULIC_TIME_S, dt))
        self._zero = False
        n_smooth, n_lag = samples(SMOOTHING_S, dt), samples(DRIFT_WINDOW_S, dt)
        self._drift = {}
        self._neighbours = neighbours_of(n_annulus, bit_pressure)
        for c, pair in self._neighbours.items():
            others = (*pair, columns.PUMP_PRESSURE)
            tolerance = noise[c].relative_lag_sigma if noise_of(noise, c) is not None else math.nan
            if all(noise_of(noise, o) is not None for o in others) and tolerance > 0:
                still = {o: STILL_SIGMAS * noise[o].lag_sigma for o in others}
                self._drift[c] = _Drift(tolerance, still, n_smooth, n_lag)
        self._open: dict[tuple[str, str], tuple[float, float]] = {}  # (channel, kind) -> (start, last)
        self._closed: list[SensorFault] = []

    def push(self, sample: Mapping[str, float]) -> frozenset[tuple[str, str]]:
        t = float(sample[columns.TIME])
        x = {c: float(sample.get(c, math.nan)) for c in self._channels}
        now = {(c, DROPOUT) for c in self._dropouts if not math.isfinite(x[c])}
        for c, after in self._frozen_after.items():
            self._holds[c] = self._holds[c] + 1 if self._previous[c] == x[c] else 0
            if self._holds[c] >= after:
                now.add((c, FROZEN))
        for c in self._spiked:
            self._spike(c, t, x[c])
        if self._qc is not None:
            self._zero_flow(x, now)
        for c, rule in self._drift.items():
            below, above = self._neighbours[c]
            if rule.push(x[c] - 0.5 * (x[below] + x[above]), x):
                now.add((c, DRIFT))
        self._previous.update(x)
        for c in self._spiked:
            self._medians[c].push(x[c])
        self._record(now, t)
        return frozenset(now)

    def _spike(self, c: str, t: float, x: float) -> None:
        limit = self.noise[c].spike_limit
        candidate = self._candidate.pop(c, None)
        if candidate is not None and abs(x - candidate[0]) <= BACK_FRACTION * limit:
            self._closed.append(SensorFault(c, SPIKE, candidate[1], candidate[1]))
        median = self._medians[c].median()
        if median is not None and abs(x - median) > limit:
            self._candidate[c] = (median, t)

    def _zero_flow(self, x: Mapping[str, float], now: set) -> None:
        q_c, q_p = x[columns.CHOKE_FLOW], x[columns.PUMP_FLOW]
        at_zero = abs(q_c) <= ZERO_SIGMAS * self._qc.sigma and q_p >= self.min_flow
        recent = [q for q in self._returns if math.isfinite(q)]
        onset = at_zero and bool(recent) and max(recent) >= self.min_flow
        self._zero = at_zero and (self._zero or onset)
        self._returns.append(q_c)
        if self._zero:
            now.add((columns.CHOKE_FLOW, ZERO_FLOW))

    def _record(self, now: set, t: float) -> None:
        for key in list(self._open):
            if key not in now:
                start, last = self._open.pop(key)
                self._closed.append(SensorFault(*key, start, last))
        for key in now:
            self._open[key] = (self._open.get(key, (t, t))[0], t)

    @property
    def faults(self) -> tuple[SensorFault, ...]:
        """Every flagged stretch so far (one still flagged ends at its last sample), in time order."""
        found = [*self._closed, *(SensorFault(*key, a, b) for key, (a, b) in self._open.items())]
        return tuple(sorted(found, key=lambda f: (f.start_s, f.channel, f.kind)))

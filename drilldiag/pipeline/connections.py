"""Connections (pumps off): the well's volume balance against the shut choke, while the GLRTs wait.

With the pumps off nothing is estimated (the observer's condition (8) fails) and the GLRTs are off. The
MPD choke then closes and holds the choke pressure: an influx pushes returns out through it (q_c > 0,
or p_c rising where the choke cannot bleed fast enough), a loss drains the shut-in well (the pressures
fall). Both show in the volume balance of the closed well, the pumps-off form of eq. 2a-2b:

    r = q_c − q_p − q_bpp + 60·(V_d/β_d · dp̄_d/dt + V_a/β_a · dp̄_a/dt)     (L/min, V in L, β in bar)

with p̄_d the mean of the drillstring's pressures (p_p and p_d) and p̄_a that of the annulus's (p_a,i
and p_c). Returns beyond what the pressures' fall releases (r > 0) are an influx; pressure falling with
no returns (r < 0) is a loss. The compression flow-back right after the stop is in the compression term,
but the first seconds are not: the choke closing, the pressure wave and the meter's lag swing r by tens
of L/min. So the check waits a hold-off after each stop, and that hold-off is a **fingerprint of the
earlier connections of the same log**: how long after their stop r took to settle within half the
alarm limit for a whole window (their flow-back; the median over the incident-free stops so far), plus
the window. Until a connection has been seen, ``first_hold_off_s``.

The check is a running ``window_s`` mean of r (the pressures' rate of change as the least-squares slope
over the window) against ``limit_lpm`` (the flow balance's limit at zero
pump flow, :mod:`.flow_balance`): an alarm is a ``gas_influx`` (r > 0) or a ``lost_circulation``
(r < 0) of size |r̄|, no position. It watches only in ``pumps_off`` with the pump flow no more than the
alarm limit (the pumps fully off; a sensor fault mutes it, as it mutes the rest) and restarts at every
stop. Causal:
:class:`ConnectionCheck` is pushed one sample at a time, and :func:`check_connections` is that same
check over a log, so batch and stream give the same decisions.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.decision import NO_ALARM, Decision, DecisionTrace
from drilldiag.pipeline.results import name_in
from drilldiag.well import WellConfig

#: Seconds per minute: the compliance term is in L/s, the balance in L/min.
S_PER_MIN = 60.0


@dataclass(frozen=True)
class ConnectionSettings:
    """Window (s), alarm limit (L/min) and the hold-off before any connection was seen (s)."""

    window_s: float = 3.0
    limit_lpm: float = 15.0
    first_hold_off_s: float = 30.0


@dataclass(frozen=True)
class WellCompliance:
    """V/β of the drillstring and the annulus (L/bar, eq. 2a-2b) and which pressures average each."""

    drillstring_l_per_bar: float
    annulus_l_per_bar: float
    drillstring_pressures: tuple[str, ...]
    annulus_pressures: tuple[str, ...]

    @classmethod
    def of(cls, well: WellConfig, bit_pressure: bool, n_annulus: int) -> WellCompliance:
        drill = (columns.PUMP_PRESSURE, columns.BIT_PRESSURE) if bit_pressure else (columns.PUMP_PRESSURE,)
        annulus = (*columns.annulus_pressures(n_annulus), columns.CHOKE_PRESSURE)
        return cls(
            1000.0 * well.drillstring.volume_m3 / well.drillstring.bulk_modulus_bar,
            1000.0 * well.annulus.volume_m3 / well.annulus.bulk_modulus_bar,
            drill,
            annulus,
        )

    def stored_l(self, sample: Mapping[str, float]) -> float:
        """Volume stored by compression above zero pressure, in L (its changes are what matter)."""
        p_d = np.mean([sample[c] for c in self.drillstring_pressures])
        p_a = np.mean([sample[c] for c in self.annulus_pressures])
        return float(self.drillstring_l_per_bar * p_d + self.annulus_l_per_bar * p_a)


class ConnectionCheck:
    """Causal: ``push(sample, state)`` returns the sample's :class:`Decision`; ``watching`` says whether
    the check was on for that sample; ``hold_off_s`` is the hold-off in force (the fingerprint)."""

    def __init__(self, settings: ConnectionSettings, compliance: WellCompliance, dt: float) -> None:
        self.settings, self.compliance, self.dt = settings, compliance, dt
        self._n = max(1, round(settings.window_s / dt))
        self._stored: deque[float] = deque(maxlen=self._n)
        # Least-squares slope over the window: Σ(k − k̄)·V_k / Σ(k − k̄)², k in samples.
        lag = np.arange(self._n) - 0.5 * (self._n - 1)
        self._slope_weights = lag / (float(lag @ lag) * dt) if self._n > 1 else np.zeros(1)
        self._returns: deque[float] = deque(maxlen=self._n)
        self._flow_backs: list[float] = []
        self._off_s = -1.0  # time since the stop; < 0 while the pumps run
        self._quiet_since_s: float | None = None  # start of the current stretch within the band
        self._flow_back_s: float | None = None  # when this stop's flow-back had settled
        self._alarmed = False
        self.watching = False

    @property
    def hold_off_s(self) -> float:
        if not self._flow_backs:
            return self.settings.first_hold_off_s
        return float(np.median(self._flow_backs)) + self.settings.window_s

    def push(self, sample: Mapping[str, float], state: str) -> Decision:
        q_p = sample[columns.PUMP_FLOW]
        q_bpp = sample.get(columns.BACKPRESSURE_PUMP_FLOW, 0.0)
        # Only with the pumps fully off: a pump starting into a well holding gas compresses the gas, which
        # the liquid's V/β does not cover (measured: a 50 L/min "loss" at the restart after an influx).
        if not (state == rigstate.PUMPS_OFF and q_p <= self.settings.limit_lpm):
            self._end_of_stop()
            return NO_ALARM
        stored = self.compliance.stored_l(sample)
        inputs = (q_p, q_bpp, sample[columns.CHOKE_FLOW], stored)
        if not np.all(np.isfinite(inputs)):
            self._end_of_stop()
            return NO_ALARM
        self._off_s = 0.0 if self._off_s < 0 else self._off_s + self.dt
        self._stored.append(stored)
        self._returns.append(inputs[2] - q_p - (q_bpp if np.isfinite(q_bpp) else 0.0))
        if len(self._stored) < self._n:
            self.watching = False
            return NO_ALARM
        # The least-squares slope, not the window's end points: at twice the default noise (t-tailed,
        # 0.06 bar) an end-point difference gave one 16.5 L/min false loss in 24 stops.
        released = -float(self._slope_weights @ np.fromiter(self._stored, float, self._n)) * S_PER_MIN
        balance = sum(self._returns) / self._n - released
        if abs(balance) > 0.5 * self.settings.limit_lpm:
            self._quiet_since_s = None
        elif self._quiet_since_s is None:
            self._quiet_since_s = self._off_s
        elif self._flow_back_s is None and self._off_s - self._quiet_since_s >= self.settings.window_s:
            self._flow_back_s = self._quiet_since_s
        self.watching = self._off_s >= self.hold_off_s
        if not self.watching or abs(balance) <= self.settings.limit_lpm:
            return NO_ALARM
        self._alarmed = True
        return Decision(True, "gas_influx" if balance > 0 else "lost_circulation", 0, abs(balance))

    def _end_of_stop(self) -> None:
        """A stop that raised no alarm and settled is a fingerprint of the flow-back."""
        if self._off_s >= 0 and not self._alarmed and self._flow_back_s is not None:
            self._flow_backs.append(self._flow_back_s)
        self._stored.clear()
        self._returns.clear()
        self._off_s, self._quiet_since_s, self._flow_back_s = -1.0, None, None
        self._alarmed = self.watching = False


def connection_columns(compliance: WellCompliance) -> tuple[str, ...]:
    """The log columns the check reads."""
    return (
        columns.PUMP_FLOW,
        columns.CHOKE_FLOW,
        *compliance.drillstring_pressures,
        *compliance.annulus_pressures,
    )


def check_connections(
    log: Log, state: np.ndarray | pd.Categorical, well: WellConfig, settings: ConnectionSettings
) -> tuple[DecisionTrace, np.ndarray]:
    """:class:`ConnectionCheck` over a log: its decisions and where it watched."""
    compliance = WellCompliance.of(well, log.bit_pressure, log.n_annulus)
    check = ConnectionCheck(settings, compliance, log.sample_period_s)
    names = connection_columns(compliance)
    data = {c: log.column(c) for c in names}
    if columns.BACKPRESSURE_PUMP_FLOW in log.frame:
        data[columns.BACKPRESSURE_PUMP_FLOW] = log.column(columns.BACKPRESSURE_PUMP_FLOW)
    n = len(log)
    alarm, watching = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    kinds = np.full(n, "", dtype=object)
    magnitude = np.full(n, np.nan)
    # With the pumps running ``push`` only ends a stop (no alarm, not watching): on a day's log only the
    # stopped samples and the one after each stretch of them need it.
    stopped = name_in(state, (rigstate.PUMPS_OFF,)) & (data[columns.PUMP_FLOW] <= settings.limit_lpm)
    for k in np.flatnonzero(stopped | np.r_[False, stopped[:-1]]):
        d = check.push({c: float(v[k]) for c, v in data.items()}, str(state[k]))
        alarm[k], kinds[k], magnitude[k], watching[k] = d.alarm, d.incident, d.magnitude, check.watching
    return DecisionTrace.unplaced(alarm, kinds, magnitude), watching

"""Flow balance through operating transients: losses and influxes seen while the GLRTs wait.

The GLRTs stay off through a pump ramp, its settling and its re-referencing (:mod:`.rigstate`): there
the friction residuals move by 5-20 % of their H0 friction (the friction characteristic's error across
the flow range, the choke loop settling, adaptation held during the ramp) — far more than the incidents
the GLRTs detect. The flow residual does not: the observer's Δq̂ is corrected for the compression flows
(eq. 5-7), and its deviation from the calibrated prediction μ_Δq = c·q_p (plus the tracked drift and the
last plateau's offset, :mod:`.reference`) stayed within a few L/min through every ramp, settling and
restart of the simulated busy operation (``tools/transient_trials.py``, docs/method.md "Detection
through transients"). So in those states the diagnosis watches the flow balance alone:

* the mean of the flow residual over ``window_s`` (a running mean, restarted whenever the check is off);
* an alarm when that mean is beyond ``limit_lpm`` + ``limit_fraction``·q_p — returns short of the pumps
  are a ``lost_circulation`` of that size, returns above them a ``gas_influx``; no position.

After a sensor fault (rig state ``sensor_fault``) the check waits for ``circulating``: the settling and
re-referencing that follow a fault are not a pump transient, and the observer's Δq̂ is still
re-converging from the faulty readings there (a return-flow meter at zero for 60 s left a 170 L/min
flow residual for 10 s after it, measured on the injected-fault log of tests/sensors).

Washouts, pluggings and pack-offs do not move Δq̂ and are left to the GLRTs after the re-reference (the
reference guard keeps an incident begun in the transient out of the new plateau, so they see it then).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
import pandas as pd

from drilldiag.pipeline import rigstate
from drilldiag.pipeline.decision import NO_ALARM, Decision, DecisionTrace
from drilldiag.pipeline.results import name_in

#: The rig states in which the flow balance watches (the GLRTs are off in them).
WATCHED_STATES = rigstate.TRANSIENT_STATES


@dataclass(frozen=True)
class FlowBalanceSettings:
    """Window (s) and alarm limit (L/min, fraction of the pump flow) of the flow-balance check."""

    window_s: float = 3.0
    limit_lpm: float = 15.0
    limit_fraction: float = 0.01


class FlowBalanceCheck:
    """Causal: ``push(deviation_lpm, q_p, state)`` returns the sample's :class:`Decision`;
    ``watching`` says whether the check was on for that sample."""

    def __init__(self, settings: FlowBalanceSettings, sample_period_s: float) -> None:
        self.settings = settings
        self._window: deque[float] = deque(maxlen=max(1, round(settings.window_s / sample_period_s)))
        self.watching = False
        self._after_fault = False

    def push(self, deviation_lpm: float, q_p: float, state: str) -> Decision:
        if state in (rigstate.SENSOR_FAULT, rigstate.CIRCULATING):
            self._after_fault = state == rigstate.SENSOR_FAULT
        self.watching = state in WATCHED_STATES and not self._after_fault and np.isfinite(deviation_lpm)
        if not self.watching:
            self._window.clear()
            return NO_ALARM
        self._window.append(deviation_lpm)
        if len(self._window) < self._window.maxlen:
            return NO_ALARM
        mean = sum(self._window) / len(self._window)
        s = self.settings
        if abs(mean) <= s.limit_lpm + s.limit_fraction * abs(q_p):
            return NO_ALARM
        return Decision(True, "lost_circulation" if mean < 0 else "gas_influx", 0, abs(mean))


def check_flow_balance(
    deviation_lpm: np.ndarray,
    q_p: np.ndarray,
    state: np.ndarray | pd.Categorical,
    settings: FlowBalanceSettings,
    sample_period_s: float,
) -> tuple[DecisionTrace, np.ndarray]:
    """:class:`FlowBalanceCheck` over a log, vectorised: its decisions and where it watched, the very
    numbers of ``push`` sample by sample (tests/pipeline/test_flow_balance_batch.py)."""
    deviation_lpm, q_p = np.asarray(deviation_lpm, float), np.asarray(q_p, float)
    n = len(q_p)
    m = max(1, round(settings.window_s / sample_period_s))
    # Each full-length intermediate is freed once read: on a 48-hour log each is 14 MB, and this check
    # runs at the end of a batch run, on top of everything the run keeps.
    # After a sensor fault the check waits for circulating: the last of the two states decides.
    index = np.arange(n)
    fault = name_in(state, (rigstate.SENSOR_FAULT,))
    last = np.where(fault | name_in(state, (rigstate.CIRCULATING,)), index, -1)
    np.maximum.accumulate(last, out=last)
    after_fault = last >= 0
    np.maximum(last, 0, out=last)
    after_fault &= fault[last]
    watching = name_in(state, WATCHED_STATES) & ~after_fault & np.isfinite(deviation_lpm)
    del after_fault, fault
    # The window is cleared whenever the check is off: a full one needs m watched samples in a row.
    last[:] = index  # the last sample off, then the length of the watched run since it
    last[watching] = -1
    np.maximum.accumulate(last, out=last)
    np.subtract(index, last, out=last)
    del index
    k = np.flatnonzero(watching & (last >= m))  # the samples with a full window
    del last
    # Left to right, as Python's sum over the window does, so that the means are the stream's bits.
    total = deviation_lpm[k - m + 1].copy()
    for j in range(m - 2, -1, -1):
        total += deviation_lpm[k - j]
    mean = total / m
    out = ~(np.abs(mean) <= settings.limit_lpm + settings.limit_fraction * np.abs(q_p[k]))
    rows, mean = k[out], mean[out]
    alarm = np.zeros(n, dtype=bool)
    alarm[rows] = True
    kinds = np.full(n, "", dtype=object)
    kinds[rows] = np.where(mean < 0, "lost_circulation", "gas_influx")
    magnitude = np.full(n, np.nan)
    magnitude[rows] = np.abs(mean)
    return DecisionTrace.unplaced(alarm, kinds, magnitude), watching


def combined(glrt: DecisionTrace, balance: DecisionTrace) -> DecisionTrace:
    """The GLRT decisions, with the flow balance's where the GLRTs raise no alarm (they are off there)."""
    use = balance.alarm & ~glrt.alarm
    alternatives = tuple(() if u else a for u, a in zip(use, glrt.alternatives, strict=True))
    return DecisionTrace(
        glrt.alarm | balance.alarm,
        np.where(use, balance.incident, glrt.incident),
        np.where(use, balance.position, glrt.position),
        np.where(use, balance.magnitude, glrt.magnitude),
        alternatives,
        np.where(use, balance.position_margin, glrt.position_margin),
    )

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

from drilldiag.pipeline import rigstate
from drilldiag.pipeline.decision import NO_ALARM, Decision, DecisionTrace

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
    state: np.ndarray,
    settings: FlowBalanceSettings,
    sample_period_s: float,
) -> tuple[DecisionTrace, np.ndarray]:
    """:class:`FlowBalanceCheck` over a log, vectorised: its decisions and where it watched, the very
    numbers of ``push`` sample by sample (tests/pipeline/test_flow_balance_batch.py)."""
    deviation_lpm, q_p, state = np.asarray(deviation_lpm, float), np.asarray(q_p, float), np.asarray(state)
    n = len(q_p)
    m = max(1, round(settings.window_s / sample_period_s))
    # After a sensor fault the check waits for circulating: the last of the two states decides.
    marks = np.isin(state, (rigstate.SENSOR_FAULT, rigstate.CIRCULATING))
    last_mark = np.maximum.accumulate(np.where(marks, np.arange(n), -1))
    after_fault = (last_mark >= 0) & (state[np.maximum(last_mark, 0)] == rigstate.SENSOR_FAULT)
    watching = np.isin(state, WATCHED_STATES) & ~after_fault & np.isfinite(deviation_lpm)
    # The window is cleared whenever the check is off: a full one needs m watched samples in a row.
    run_start = np.maximum.accumulate(np.where(watching, -1, np.arange(n))) + 1
    full = watching & (np.arange(n) - run_start + 1 >= m)
    mean = np.full(n, np.nan)
    k = np.flatnonzero(full)
    if len(k):
        # Left to right, as Python's sum over the window does, so that the means are the stream's bits.
        total = deviation_lpm[k - m + 1].copy()
        for j in range(m - 2, -1, -1):
            total += deviation_lpm[k - j]
        mean[k] = total / m
    alarm = full & ~(np.abs(mean) <= settings.limit_lpm + settings.limit_fraction * np.abs(q_p))
    kinds = np.full(n, "", dtype=object)
    kinds[alarm] = np.where(mean[alarm] < 0, "lost_circulation", "gas_influx")
    magnitude = np.where(alarm, np.abs(mean), np.nan)
    none = np.zeros(n, dtype=int)
    return DecisionTrace(alarm, kinds, none, magnitude, ((),) * n, np.full(n, np.nan)), watching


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

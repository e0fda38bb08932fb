"""Rig state from the commanded inputs: when the diagnosis may watch, and when it must re-reference.

Only the pump flows (rig pump q_p and back-pressure pump q_bpp) and the observer's own condition (8)
decide the rig state: all are set by the crew or by physics that no incident changes. Choke pressure
and opening are *not* used, because the MPD choke controller answers every incident (a loss closes the
choke, an influx opens it), so a rule on them would mute exactly what must be seen.

States, in the order a pump-rate change walks through them:

* ``circulating`` — steady flow, observer adapting: detection is on.
* ``pump_ramp`` — a filtered pump flow is moving (|Δq̄_p| or |Δq̄_bpp| over ``ramp_window_s`` above
  ``ramp_threshold``): detection off, GLRT windows restart afterwards.
* ``settling`` — ``settle_s`` after a ramp ends: the choke controller and the observer's adaptation
  settle (the loop's hydraulic time constants are ~1 s; the choke loop and adaptation take ~10-20 s).
* ``re_referencing`` — the next ``reference_s``: the H0 reference is re-estimated for the new operating
  point (see :mod:`drilldiag.pipeline.reference`); detection stays off.
* ``pumps_off`` — q_p below ``min_flow_lpm`` or the observer's condition (8) fails: nothing is estimated.
* ``sensor_fault`` — a transmitter is flagged faulty (:mod:`drilldiag.sensors`): treated as ``pumps_off``
  by the machine, so the diagnosis settles and re-references after the fault as after a pump stop.

A pump stop and restart thus costs the ramp plus settle plus reference time, about a minute; an
operating point that does not change costs nothing.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

CIRCULATING = "circulating"
PUMP_RAMP = "pump_ramp"
SETTLING = "settling"
RE_REFERENCING = "re_referencing"
PUMPS_OFF = "pumps_off"
SENSOR_FAULT = "sensor_fault"
RIG_STATES = (CIRCULATING, PUMP_RAMP, SETTLING, RE_REFERENCING, PUMPS_OFF, SENSOR_FAULT)


@dataclass(frozen=True)
class RigStateSettings:
    """Thresholds of the rig-state machine (times in s, flows in L/min)."""

    min_flow_lpm: float = 150.0
    smoothing_s: float = 1.0
    ramp_window_s: float = 2.0
    ramp_threshold_lpm: float = 10.0
    ramp_threshold_fraction: float = 0.01
    settle_s: float = 30.0
    reference_s: float = 30.0
    slow_window_s: float = 30.0
    operating_change_fraction: float = 0.05


class RigStateMachine:
    """Causal classifier: ``push(q_p, observer_ok)`` returns the state of that sample.

    ``ramp_threshold`` is max(ramp_threshold_lpm, ramp_threshold_fraction·q̄_p): a stroke-counter pump
    flow averaged over ``smoothing_s`` moves far less than 1 % in 2 s at steady rate, while an operator's
    rate change of 50 L/min or more crosses it within a second. Slow changes are operational changes
    too: while circulating, a move of more than ``ramp_threshold`` over ``slow_window_s``, or a flow more
    than ``operating_change_fraction`` away from the flow of the last reference, starts the same
    settle-and-re-reference sequence (a slow ramp then keeps detection off until it ends, instead of
    reading the friction characteristic's error across the range as an incident).
    """

    def __init__(self, settings: RigStateSettings, sample_period_s: float) -> None:
        self.settings = settings
        self.dt = sample_period_s
        self._n_smooth = max(1, round(settings.smoothing_s / sample_period_s))
        self._n_lag = max(1, round(settings.ramp_window_s / sample_period_s))
        self._n_settle = round(settings.settle_s / sample_period_s)
        self._n_ref = round(settings.reference_s / sample_period_s)
        self._n_slow = max(1, round(settings.slow_window_s / sample_period_s))
        self.reset()

    def reset(self) -> None:
        self._raw: deque[tuple[float, float]] = deque(maxlen=self._n_smooth)
        self._smooth: deque[tuple[float, float]] = deque(maxlen=self._n_lag + 1)
        self._slow: deque[tuple[float, float]] = deque(maxlen=self._n_slow + 1)
        self._reference_flow = (np.nan, np.nan)
        self._state = PUMPS_OFF
        self._countdown = 0
        self._first = True

    def push(self, q_p: float, observer_ok: bool, q_bpp: float = 0.0) -> str:
        s = self.settings
        q_p = q_p if np.isfinite(q_p) else 0.0
        q_bpp = q_bpp if np.isfinite(q_bpp) else 0.0
        self._raw.append((q_p, q_bpp))
        q_bar = sum(r[0] for r in self._raw) / len(self._raw)
        bpp_bar = sum(r[1] for r in self._raw) / len(self._raw)
        self._smooth.append((q_bar, bpp_bar))
        limit = max(s.ramp_threshold_lpm, s.ramp_threshold_fraction * abs(q_bar))
        first, last = self._smooth[0], self._smooth[-1]
        moving = len(self._smooth) > 1 and (
            abs(last[0] - first[0]) > limit or abs(last[1] - first[1]) > limit
        )
        self._slow.append((q_bar, bpp_bar))
        if self._state == CIRCULATING:
            old, ref = self._slow[0], self._reference_flow
            band = s.operating_change_fraction * max(abs(ref[0]), s.min_flow_lpm)
            moving = moving or any(
                abs(last[i] - old[i]) > limit or abs(last[i] - ref[i]) > band for i in (0, 1)
            )
        if q_bar < s.min_flow_lpm or not observer_ok:
            self._state = PUMPS_OFF
        elif moving:
            self._state = PUMP_RAMP
        elif self._state in (PUMP_RAMP, PUMPS_OFF):
            # The first steady sample of a log counts as after a ramp: the observer is still starting.
            self._state, self._countdown = SETTLING, self._n_settle
        if self._state == SETTLING:
            if self._countdown <= 0:
                self._state, self._countdown = RE_REFERENCING, self._n_ref
            self._countdown -= 1
        elif self._state == RE_REFERENCING:
            if self._countdown <= 0:
                still_moving = any(abs(last[i] - self._slow[0][i]) > limit for i in (0, 1))
                if still_moving:  # a slow ramp goes on: settle and re-reference again
                    self._state, self._countdown = SETTLING, self._n_settle
                else:
                    self._state = CIRCULATING
                    self._reference_flow = (q_bar, bpp_bar)
            self._countdown -= 1
        return self._state


def classify(
    q_p: np.ndarray,
    observer_ok: np.ndarray,
    settings: RigStateSettings,
    dt: float,
    q_bpp: np.ndarray | None = None,
) -> np.ndarray:
    """Rig state of every sample (batch form of :class:`RigStateMachine`, same numbers)."""
    machine = RigStateMachine(settings, dt)
    bpp = np.zeros(len(q_p)) if q_bpp is None else q_bpp
    return np.array(
        [machine.push(float(q), bool(ok), float(b)) for q, ok, b in zip(q_p, observer_ok, bpp, strict=True)]
    )

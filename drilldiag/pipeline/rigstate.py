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

from dataclasses import dataclass

import numpy as np

from drilldiag.compiled import compiled

CIRCULATING = "circulating"
PUMP_RAMP = "pump_ramp"
SETTLING = "settling"
RE_REFERENCING = "re_referencing"
PUMPS_OFF = "pumps_off"
SENSOR_FAULT = "sensor_fault"
RIG_STATES = (CIRCULATING, PUMP_RAMP, SETTLING, RE_REFERENCING, PUMPS_OFF, SENSOR_FAULT)
#: An operating transient's states: the GLRTs wait, the flow balance and the early verdict watch.
TRANSIENT_STATES = (PUMP_RAMP, SETTLING, RE_REFERENCING)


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
        self._limits = np.array(
            [
                settings.min_flow_lpm,
                settings.ramp_threshold_lpm,
                settings.ramp_threshold_fraction,
                settings.operating_change_fraction,
            ]
        )
        self._durations = np.array([self._n_settle, self._n_ref], dtype=np.int64)
        self.reset()

    def reset(self) -> None:
        # The last n_smooth raw flows, the last n_lag + 1 and n_slow + 1 smoothed ones (rings of
        # (q_p, q_bpp) rows), and the flow of the last reference.
        self._raw = np.zeros((self._n_smooth, 2))
        self._smooth = np.zeros((self._n_lag + 1, 2))
        self._slow = np.zeros((self._n_slow + 1, 2))
        self._reference_flow = np.full(2, np.nan)
        self._counters = np.array([0, _CODES[PUMPS_OFF], 0], dtype=np.int64)  # pushes, state, countdown

    def push(self, q_p: float, observer_ok: bool, q_bpp: float = 0.0) -> str:
        code = self.run(np.array([q_p], dtype=float), np.array([observer_ok]), np.array([q_bpp], dtype=float))
        return RIG_STATES[code[0]]

    def run(self, q_p: np.ndarray, observer_ok: np.ndarray, q_bpp: np.ndarray) -> np.ndarray:
        """The state codes (indices into RIG_STATES) of these samples, continuing from the last push."""
        return _advance(
            np.ascontiguousarray(q_p, dtype=float),
            np.ascontiguousarray(observer_ok, dtype=np.bool_),
            np.ascontiguousarray(q_bpp, dtype=float),
            self._raw,
            self._smooth,
            self._slow,
            self._reference_flow,
            self._counters,
            self._limits,
            self._durations,
        )


_CODES = {name: i for i, name in enumerate(RIG_STATES)}
_C, _RAMP, _SETTLE, _REF, _OFF = (_CODES[s] for s in RIG_STATES[:5])


@compiled
def _advance(
    q_p, observer_ok, q_bpp, raw, smooth, slow, reference, counters, limits, durations
):  # pragma: no cover - compiled
    """The machine of :class:`RigStateMachine` over these samples; its memory is updated in place.

    Compiled (the batch form runs it over every row of a log), with Python's float arithmetic in
    Python's order: the flow averages summed oldest first, as ``sum`` over a deque did.
    """
    min_flow, ramp_lpm, ramp_fraction, change_fraction = limits[0], limits[1], limits[2], limits[3]
    n_settle, n_ref = durations[0], durations[1]
    pushes, state, countdown = counters[0], counters[1], counters[2]
    codes = np.empty(len(q_p), dtype=np.int8)
    for k in range(len(q_p)):
        q = q_p[k] if np.isfinite(q_p[k]) else 0.0
        b = q_bpp[k] if np.isfinite(q_bpp[k]) else 0.0
        raw[pushes % len(raw)] = q, b
        smooth_at, slow_at = pushes % len(smooth), pushes % len(slow)
        pushes += 1
        n_raw, first_raw = min(pushes, len(raw)), (pushes - min(pushes, len(raw))) % len(raw)
        q_sum, b_sum = 0.0, 0.0
        for i in range(n_raw):
            q_sum += raw[(first_raw + i) % len(raw), 0]
            b_sum += raw[(first_raw + i) % len(raw), 1]
        q_bar, b_bar = q_sum / n_raw, b_sum / n_raw
        smooth[smooth_at] = q_bar, b_bar
        slow[slow_at] = q_bar, b_bar
        limit = max(ramp_lpm, ramp_fraction * abs(q_bar))
        first = (pushes - min(pushes, len(smooth))) % len(smooth)
        moving = pushes > 1 and (
            abs(q_bar - smooth[first, 0]) > limit or abs(b_bar - smooth[first, 1]) > limit
        )
        old = (pushes - min(pushes, len(slow))) % len(slow)
        if state == _C:
            band = change_fraction * max(abs(reference[0]), min_flow)
            moving = (
                moving
                or abs(q_bar - slow[old, 0]) > limit
                or abs(q_bar - reference[0]) > band
                or abs(b_bar - slow[old, 1]) > limit
                or abs(b_bar - reference[1]) > band
            )
        if q_bar < min_flow or not observer_ok[k]:
            state = _OFF
        elif moving:
            state = _RAMP
        elif state in (_RAMP, _OFF):
            # The first steady sample of a log counts as after a ramp: the observer is still starting.
            state, countdown = _SETTLE, n_settle
        if state == _SETTLE:
            if countdown <= 0:
                state, countdown = _REF, n_ref
            countdown -= 1
        elif state == _REF:
            if countdown <= 0:
                still_moving = abs(q_bar - slow[old, 0]) > limit or abs(b_bar - slow[old, 1]) > limit
                if still_moving:  # a slow ramp goes on: settle and re-reference again
                    state, countdown = _SETTLE, n_settle
                else:
                    state = _C
                    reference[0], reference[1] = q_bar, b_bar
            countdown -= 1
        codes[k] = state
    counters[0], counters[1], counters[2] = pushes, state, countdown
    return codes


def classify_codes(
    q_p: np.ndarray,
    observer_ok: np.ndarray,
    settings: RigStateSettings,
    dt: float,
    q_bpp: np.ndarray | None = None,
) -> np.ndarray:
    """Rig state of every sample as its code, an index into RIG_STATES (batch form of
    :class:`RigStateMachine`, same numbers), without the array of names."""
    machine = RigStateMachine(settings, dt)
    bpp = np.zeros(len(q_p)) if q_bpp is None else q_bpp
    return machine.run(np.asarray(q_p, dtype=float), observer_ok, bpp)


def classify(
    q_p: np.ndarray,
    observer_ok: np.ndarray,
    settings: RigStateSettings,
    dt: float,
    q_bpp: np.ndarray | None = None,
) -> np.ndarray:
    """Rig state of every sample by name (:func:`classify_codes`)."""
    return np.array(RIG_STATES)[classify_codes(q_p, observer_ok, settings, dt, q_bpp)]

"""drilldiag/pipeline/account.py: the notes that keep a diagnosis from a silent "no events"."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag.detection.events import Event
from drilldiag.pipeline.account import (
    monitored_fraction,
    monitoring_note,
    unreported_note,
)
from drilldiag.vocabulary import format_duration

TIME = np.arange(0.0, 1800.0, 0.1)  # 30 min at 10 Hz


def _mask(*spans_s: tuple[float, float]) -> np.ndarray:
    mask = np.zeros(len(TIME), bool)
    for a, b in spans_s:
        mask[(a <= TIME) & (b > TIME)] = True
    return mask


def test_the_monitoring_note_says_how_much_was_off_and_why():
    state = np.full(len(TIME), "circulating", dtype=object)
    state[_mask((0, 60))] = "pumps_off"
    state[_mask((60, 80))] = "pump_ramp"
    state[_mask((80, 110))] = "settling"
    state[_mask((110, 140))] = "re_referencing"
    note = monitoring_note(TIME, state)
    assert note == (
        "monitoring was off for 7.8 % of the log (2 min 20 s of 30 min): pumps off 1 min, "
        "pump ramps 20 s, settling after a ramp 30 s, re-referencing 30 s"
    )
    assert monitoring_note(TIME, np.full(len(TIME), "circulating", dtype=object)) is None
    # The JSON's monitored_fraction is a share of the circulating time: pumps off is not blind time.
    assert monitored_fraction(state) == pytest.approx((1800 - 140) / (1800 - 60), abs=1e-9)


def test_a_gap_between_segments_counts_as_neither_monitored_nor_off():
    time = np.concatenate([np.arange(0, 600, 0.1), np.arange(1200, 1800, 0.1)])
    state = np.full(len(time), "circulating", dtype=object)
    state[:600] = "pumps_off"  # the first minute
    assert "of 20 min" in monitoring_note(time, state)


def test_unreported_exceedances_are_counted_with_their_reason_and_reported_ones_are_not():
    exceeds = _mask((100, 160), (400, 402), (900, 1000))
    alarm = _mask((400, 402), (900, 1000))  # the first stretch never reached a reporting floor
    event = Event("washout", 3, 900.0, 999.9, 250.0, "L/min")
    note = unreported_note(TIME, exceeds, np.ones(len(TIME), bool), alarm, [event], "t", 5.0)
    assert note == (
        "the detection statistic g of the t-GLRT (whitened) exceeded its threshold for 1 min 2 s in 2 "
        "stretches that are in no event: 1 (1 min) where the isolated incident stayed below its reporting "
        "floor; 1 (2 s) where the alarm never lasted the 5 s confirmation"
    )


def test_exceedances_while_monitoring_is_off_and_a_clean_log_say_nothing():
    exceeds = _mask((100, 160))
    off = ~_mask((100, 160))
    nothing = np.zeros(len(TIME), bool)
    assert unreported_note(TIME, exceeds, off, nothing, [], "t", 1.0) is None
    assert unreported_note(TIME, nothing, np.ones(len(TIME), bool), nothing, [], "t", 1.0) is None


def test_durations_read_as_people_say_them():
    assert [format_duration(s) for s in (0.4, 35, 60, 250, 3600, 7530)] == [
        "0 s",
        "35 s",
        "1 min",
        "4 min 10 s",
        "1 h 00 min",
        "2 h 05 min",
    ]

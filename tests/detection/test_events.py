"""From alarms to events: maximal stretches, merge gap, majority type, position, magnitude."""

import numpy as np

from drilldiag.detection.events import EventRules, alarm_stretches, build_events


def test_stretches_merge_short_gaps_only():
    t = np.arange(100) * 0.1
    alarm = np.zeros(100, dtype=bool)
    alarm[10:20] = True
    alarm[25:30] = True  # 0.6 s after the first: merged at 5 s gap
    alarm[90:95] = True  # 6.1 s later: a new event
    assert alarm_stretches(alarm, t, 5.0) == [(10, 29), (90, 94)]
    assert alarm_stretches(alarm, t, 0.0) == [(10, 19), (25, 29), (90, 94)]


def test_event_takes_majority_type_last_position_and_median_magnitude():
    n = 50
    t = np.arange(n) * 0.1
    alarm = np.zeros(n, dtype=bool)
    alarm[5:25] = True
    kinds = np.full(n, "", dtype=object)
    kinds[5:25] = "lost_circulation"
    kinds[5:8] = "washout"
    pos = np.zeros(n, dtype=int)
    pos[15:25] = 1
    pos[12:15] = 2
    mag = np.full(n, np.nan)
    mag[5:25] = np.linspace(100, 300, 20)
    (event,) = build_events(alarm, t, kinds, pos, mag, EventRules())
    assert event.type == "lost_circulation"
    assert event.position == 1
    assert event.start_s == t[5] and event.end_s == t[24]
    assert event.magnitude == np.median(mag[8:25])
    assert event.magnitude_unit == "lpm"


def test_event_without_located_samples_has_null_position():
    t = np.arange(10.0)
    alarm = np.ones(10, dtype=bool)
    kinds = np.full(10, "bit_plugging", dtype=object)
    (event,) = build_events(alarm, t, kinds, np.zeros(10, dtype=int), np.full(10, 0.2), EventRules())
    assert event.position is None and event.magnitude_unit == "fraction"


def test_short_excursions_do_not_open_events_but_join_confirmed_ones():
    t = np.arange(200) * 0.1
    alarm = np.zeros(200, dtype=bool)
    alarm[10:13] = True  # 0.2 s, 2.8 s before the next run: alone, never confirmed
    alarm[40:43] = True  # 0.2 s, 1.3 s before a confirmed run: joins it (the onset flickers)
    alarm[55:75] = True  # 1.9 s: confirmed
    alarm[80:82] = True  # 0.6 s after: joins
    alarm[180:182] = True  # alone: dropped
    assert alarm_stretches(alarm, t, 2.0, 1.0) == [(40, 81)]
    assert alarm_stretches(alarm, t, 2.0, 0.0) == [(10, 12), (40, 81), (180, 181)]


def test_the_position_and_its_margin_are_the_last_decisions():
    """events.py: the position "is the one its last sample of that type located", and
    ``position_margin_nats`` "is that decision's lead"."""
    n = 40
    t = np.arange(n) * 0.1
    alarm = np.ones(n, dtype=bool)
    kinds = np.full(n, "washout", dtype=object)
    kinds[35:] = "lost_circulation"  # a minority type at the end: not the event's last decision
    pos = np.zeros(n, dtype=int)
    pos[5:25] = 2  # an early lead, overturned
    pos[25:35] = 3
    margin = np.full(n, np.nan)
    margin[:5] = 1.0  # below the reporting margin, no position
    margin[5:25] = 50.0
    margin[25:35] = np.linspace(3.0, 13.0, 10)
    margin[35:] = 99.0
    (event,) = build_events(alarm, t, kinds, pos, np.full(n, 80.0), EventRules(), None, margin)
    assert event.type == "washout" and event.position == 3
    assert event.position_margin_nats == margin[34]
    assert event.to_dict()["position_margin_nats"] == event.position_margin_nats


def test_an_event_without_a_position_has_no_margin_in_its_json():
    t = np.arange(10.0)
    alarm = np.ones(10, dtype=bool)
    kinds = np.full(10, "lost_circulation", dtype=object)
    margin = np.full(10, 1.5)
    (event,) = build_events(alarm, t, kinds, np.zeros(10, dtype=int), np.ones(10), EventRules(), None, margin)
    assert event.position is None and event.position_margin_nats is None
    assert "position_margin_nats" not in event.to_dict()


def test_samples_where_localization_did_not_run_are_not_the_last_decision():
    """events.py: the last decision is the last sample of the event's type "at which localization ran"
    (a position or a margin): eq. 21 (``--isolation paper``) gives no margin and runs only above the
    Θ_I GLRT's threshold, so its trailing unplaced samples leave the last placement standing; a
    likelihood decision that placed nothing (a finite margin under 3 nats) is a decision."""
    n = 30
    t = np.arange(n) * 0.1
    alarm = np.ones(n, dtype=bool)
    kinds = np.full(n, "washout", dtype=object)
    pos = np.zeros(n, dtype=int)
    pos[5:20] = 3
    margin = np.full(n, np.nan)
    (paper,) = build_events(alarm, t, kinds, pos, np.full(n, 80.0), EventRules(), None, margin)
    assert paper.position == 3 and paper.position_margin_nats is None
    margin[20:] = 1.0  # the likelihood rule ran there and placed nothing
    (likelihood,) = build_events(alarm, t, kinds, pos, np.full(n, 80.0), EventRules(), None, margin)
    assert likelihood.position is None

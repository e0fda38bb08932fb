"""Scoring rules of drilldiag.evaluation.metrics on hand-made events and truths."""

from dataclasses import replace

import numpy as np
import pytest
from scipy import stats

from drilldiag.detection.events import EventRules, alarm_stretches
from drilldiag.evaluation.metrics import (
    MISSED,
    Incident,
    alarm_starts,
    count_false_alarms,
    detected_at_levels,
    monitored_seconds,
    predicted_rate_clustered,
    predicted_rate_paper,
    rate_with_interval,
    score_incident,
    upcrossings,
)
from drilldiag.pipeline.results import Event

# merge gaps without confirmation, to test merging alone
GAP_1S = replace(EventRules(), merge_gap_s=1.0, confirm_s=0.0)
GAP_3S = replace(GAP_1S, merge_gap_s=3.0)
LOSS = Incident("lost_circulation", 2, 1000.0, 1300.0, 200.0, "lpm")


def event(kind, start, end=None, position=None, magnitude=None, unit="lpm"):
    return Event(kind, position, start, end if end is not None else start + 50.0, magnitude, unit)


def test_detection_delay_type_position_and_magnitude_come_from_the_stated_events():
    events = [
        event("washout", 1012.0),  # first alarm: wrong type, no position
        event("lost_circulation", 1040.0, position=2, magnitude=180.0),
        event("lost_circulation", 1100.0, position=3, magnitude=500.0),
    ]
    out = score_incident(LOSS, events[::-1], grace_s=45.0)
    assert out.detected and out.delay_s == pytest.approx(12.0)
    assert out.diagnosed_type == "washout" and not out.type_correct
    assert out.located_position == 2 and out.position_scored and out.position_correct
    assert out.magnitude_estimate == 180.0
    assert out.magnitude_abs_error == pytest.approx(-20.0)
    assert out.magnitude_rel_error == pytest.approx(-0.1)


def test_event_started_before_the_incident_does_not_detect_it_but_grace_extends_the_window():
    before = score_incident(LOSS, [event("lost_circulation", 990.0, 1200.0)], grace_s=45.0)
    assert not before.detected and before.diagnosed_type == MISSED
    late = score_incident(LOSS, [event("lost_circulation", 1340.0)], grace_s=45.0)
    assert late.detected and late.delay_s == pytest.approx(340.0)
    too_late = score_incident(LOSS, [event("lost_circulation", 1346.0)], grace_s=45.0)
    assert not too_late.detected


def test_position_is_not_scored_for_types_drilldiag_does_not_localize():
    plug = Incident("bit_plugging", None, 100.0, 200.0, 0.3, "fraction")
    out = score_incident(plug, [event("bit_plugging", 120.0, magnitude=0.25, unit="fraction")], 10.0)
    assert not out.position_scored and out.position_correct is None
    assert out.magnitude_rel_error == pytest.approx(-0.05 / 0.3)


def test_magnitude_in_another_unit_is_not_compared():
    out = score_incident(LOSS, [event("lost_circulation", 1010.0, magnitude=3.0, unit="m3/h")], 10.0)
    assert out.detected and out.magnitude_estimate is None


def test_false_alarms_exclude_incident_windows_and_calibration_and_monitored_time_matches():
    t = np.arange(0.0, 3600.0, 0.1)
    monitoring = np.ones(t.size, dtype=bool)
    monitoring[(t >= 2000.0) & (t < 2300.0)] = False  # a pump stop: 300 s unmonitored
    events = [
        event("washout", 100.0),
        event("pack_off", 700.0),
        event("washout", 1320.0),
        event("gas_influx", 3000.0),
    ]
    fa = count_false_alarms(events, [LOSS], 45.0, t, monitoring, calibration=(0.0, 600.0))
    assert fa.false_alarms == 2 and fa.alarm_starts_s == (700.0, 3000.0)
    # 3600 s − 600 s calibration − 345 s incident window − 300 s pump stop (the interval ends are
    # inclusive, so a sample at exactly 600.0 and at 1345.0 is excluded: up to 0.2 s less)
    assert fa.monitored_s == pytest.approx(3600.0 - 600.0 - 345.0 - 300.0, abs=0.25)
    assert fa.monitored_hours == pytest.approx(fa.monitored_s / 3600.0)


def test_monitored_seconds_brute_force():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.05, 0.15, 500))
    mon = rng.random(500) > 0.3
    excluded = [(5.0, 12.0), (30.0, 31.0)]
    dt = np.append(np.diff(t), np.median(np.diff(t)))
    brute = sum(dt[i] for i in range(500) if mon[i] and not any(a <= t[i] <= b for a, b in excluded))
    assert monitored_seconds(t, mon, excluded) == pytest.approx(brute, rel=1e-12)


def test_rate_interval_matches_garwood_and_zero_count_upper_bound():
    rate, lo, hi = rate_with_interval(0, 100.0)
    assert rate == 0.0 and lo == 0.0
    assert hi == pytest.approx(-np.log(0.025) / 100.0, rel=1e-9)  # exact for zero counts
    rate, lo, hi = rate_with_interval(7, 50.0)
    assert rate == pytest.approx(0.14)
    # Garwood interval: Poisson(lo·T) has P(X >= 7) = 2.5 %, Poisson(hi·T) has P(X <= 7) = 2.5 %
    assert stats.poisson.sf(6, lo * 50.0) == pytest.approx(0.025, rel=1e-6)
    assert stats.poisson.cdf(7, hi * 50.0) == pytest.approx(0.025, rel=1e-6)


def test_predicted_rates_reproduce_the_papers_figures():
    assert predicted_rate_paper(1e-6, 10.0, 150) == pytest.approx(0.00024)
    assert predicted_rate_paper(1e-4, 10.0, 400) == pytest.approx(0.009)
    assert predicted_rate_clustered(1e-6, 10.0, 1.0) == pytest.approx(0.036)
    assert predicted_rate_clustered(1e-6, 10.0, 0.25) == pytest.approx(0.009)


def test_alarm_starts_are_the_event_builders_stretch_starts_with_nan_below():
    rng = np.random.default_rng(11)
    t = np.arange(4000) * 0.1
    g = np.convolve(rng.standard_normal(4000), np.ones(15) / 4, mode="same")
    g[1000:1100] = np.nan  # monitoring off
    rules = EventRules()
    for level in (0.5, 1.5, 2.5):
        above = np.nan_to_num(g, nan=-np.inf) > level
        reference = [first for first, _ in alarm_stretches(above, t, rules.merge_gap_s, rules.confirm_s)]
        assert alarm_starts(t, g, level, rules).tolist() == reference
        assert not np.isnan(g[alarm_starts(t, g, level, rules)]).any()


def test_upcrossings_merge_short_gaps_and_nan_ends_an_excursion():
    t = np.arange(9.0)
    g = np.array([5.0, 0.0, 2.0, 3.0, 1.0, np.nan, 3.0, 0.0, 4.0])
    levels = np.array([0.5, 2.5, 3.5, 10.0])
    # merge gap = one sample period, so nothing merges: level 0.5: [5], [2,3,1], [3], [4] -> 4;
    # 2.5: [5], [3], [3], [4] -> 4; 3.5: [5], [4] -> 2
    assert upcrossings(t, g, levels, GAP_1S).tolist() == [4, 4, 2, 0]
    # alarm samples up to 3 s apart merge: level 2.5 alarms at 0, 3, 6, 8 s are one event; 3.5: 0 and 8 s
    assert upcrossings(t, g, levels, GAP_3S).tolist() == [1, 1, 2, 0]


def test_detected_at_levels_needs_an_event_start_inside_the_window():
    t = np.arange(10.0)
    g = np.array([0.0, 6.0, 6.0, 1.0, 1.0, 3.0, 1.0, 8.0, 0.0, 0.0])
    window = (2.0, 6.0)  # the 6.0 excursion started at t=1, before the window
    assert detected_at_levels(t, g, window, np.array([2.0, 5.0]), GAP_1S).tolist() == [True, False]
    # merged with the excursion at t=1-2 when gaps up to 3 s merge: no new start inside the window
    assert detected_at_levels(t, g, window, np.array([2.0]), GAP_3S).tolist() == [False]
    assert not detected_at_levels(t, g, (20.0, 30.0), np.array([2.0]), GAP_1S).any()

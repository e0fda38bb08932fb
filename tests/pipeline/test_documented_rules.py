"""The numbered rules of docs/method.md for the rig state, the reference, events and reporting floors.

Each documented value is written here as docs/method.md states it (30 s, 1 %, 10 L/min, 5 %, 0.1 bar,
3 nats, a third ...), never read from the settings classes: a test that reads the default it checks
cannot notice that the default changed. The components are driven through their public entry points with
their default settings, as the Diagnoser builds them. docs/testing.md lists which test guards which rule.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from reference_models import flat_reference_model

from drilldiag.detection.events import EventRules, ReportingFloors, build_events
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.reference import ReferenceModel, ReferenceSettings, ReferenceTracker

DT = 0.1  # s: a 10 Hz log


def _states(q, q_bpp=None):
    q = np.asarray(q, float)
    return rigstate.classify(q, np.ones(len(q), bool), rigstate.RigStateSettings(), DT, q_bpp)


def _first(states, state, after=0):
    return after + int(np.flatnonzero(states[after:] == state)[0])


# ------------------------------------------------------------------------------------------- rig state


def test_a_pump_rate_change_costs_the_ramp_then_30_s_settling_then_30_s_re_referencing():
    """method.md: "A pump-rate change costs the ramp + 30 s settling + 30 s re-referencing"."""
    q = np.r_[np.full(1000, 1300.0), np.linspace(1300, 900, 100), np.full(1200, 900.0)]
    st = _states(q)
    # The start of a log counts as after a ramp: 30 s + 30 s before monitoring.
    assert set(st[:300]) == {rigstate.SETTLING}
    assert set(st[300:600]) == {rigstate.RE_REFERENCING}
    assert st[600] == rigstate.CIRCULATING
    ramp = np.flatnonzero(st == rigstate.PUMP_RAMP)
    end = ramp[-1] + 1
    assert 1100 <= end <= 1100 + 30  # seen within the 1 s smoothing and the 2 s ramp window
    assert set(st[end : end + 300]) == {rigstate.SETTLING}
    assert set(st[end + 300 : end + 600]) == {rigstate.RE_REFERENCING}
    assert set(st[end + 600 :]) == {rigstate.CIRCULATING}


def test_a_pump_stop_and_restart_costs_the_same_sequence():
    """A stop and restart: pumps off while stopped, then ramp, 30 s settling, 30 s re-referencing."""
    q = np.r_[np.full(700, 1200.0), np.zeros(300), np.full(1000, 1200.0)]
    st = _states(q)
    assert rigstate.PUMPS_OFF in set(st[700:1000])
    back = _first(st, rigstate.SETTLING, after=1000)
    assert back <= 1000 + 30
    assert set(st[back : back + 300]) == {rigstate.SETTLING}
    assert set(st[back + 300 : back + 600]) == {rigstate.RE_REFERENCING}
    assert st[back + 600] == rigstate.CIRCULATING


def _creep(q0: float, rate_lpm_per_s: float, hold_s: float = 120.0, creep_s: float = 400.0):
    """Steady q0 for hold_s, then a slow linear creep at rate (L/min per s)."""
    t = np.arange(round((hold_s + creep_s) / DT)) * DT
    return q0 + rate_lpm_per_s * np.clip(t - hold_s, 0, None), round(hold_s / DT)


@pytest.mark.parametrize(
    ("q0", "rate", "moved_lpm"),
    [
        (1500.0, 0.6, 15.0),  # 1 % of 1500 L/min is 15 L/min
        (300.0, 0.4, 10.0),  # 1 % of 300 L/min is 3 L/min: the 10 L/min floor applies
    ],
)
def test_a_move_of_more_than_1_percent_at_least_10_lpm_over_30_s_starts_the_sequence(q0, rate, moved_lpm):
    """method.md: "while circulating, a move of more than 1 % (10 L/min at least) over 30 s ... starts the
    same sequence". The creeps here are far below the 2 s ramp threshold; the 30 s window sees the move
    once the flow has moved moved_lpm (after moved_lpm / rate seconds)."""
    q, onset = _creep(q0, rate)
    st = _states(q)
    assert st[onset - 1] == rigstate.CIRCULATING
    left = _first(st, rigstate.PUMP_RAMP, after=onset)
    delay_s = (left - onset) * DT
    expected_s = moved_lpm / rate
    assert expected_s - 1.5 <= delay_s <= expected_s + 1.5  # the 1 s smoothing delays by ~0.5 s


def test_a_creep_of_less_than_1_percent_per_30_s_is_watched_until_it_is_5_percent_away():
    """The window is 30 s: 0.4 L/min/s at 1500 L/min moves 12 L/min in 30 s (under 1 %, 15 L/min) — but
    24 L/min in 60 s — so monitoring goes on until the flow is 5 % (75 L/min) from the reference's,
    after 187.5 s."""
    q, onset = _creep(1500.0, 0.4, creep_s=240.0)
    st = _states(q)
    left = _first(st, rigstate.PUMP_RAMP, after=onset)
    assert 183.0 <= (left - onset) * DT <= 190.0


def test_a_flow_5_percent_from_the_last_reference_starts_the_sequence():
    """method.md: "... or a flow more than 5 % from the flow of the last reference": a creep of
    0.2 L/min/s at 1000 L/min never moves 10 L/min in 30 s (6 L/min) but is 50 L/min away after 250 s."""
    q, onset = _creep(1000.0, 0.2, creep_s=320.0)
    st = _states(q)
    left = _first(st, rigstate.PUMP_RAMP, after=onset)
    assert 245.0 <= (left - onset) * DT <= 252.0


def test_a_reference_window_that_ends_on_a_still_moving_flow_starts_another():
    """method.md: "a reference window that ends on a still-moving flow starts another": a 0.5 L/min/s
    creep from 1000 L/min (15 L/min per 30 s, more than 1 % up to 1300 L/min) never lets monitoring
    start."""
    q, _ = _creep(1000.0, 0.5, hold_s=0.0, creep_s=600.0)
    st = _states(q)
    assert rigstate.CIRCULATING not in set(st)
    assert (st == rigstate.SETTLING).sum() > 2 * 300  # settled more than once


def test_a_steady_flow_costs_nothing():
    """method.md: "a steady operating point costs nothing": stroke-counter noise of 0.3 % never leaves
    circulating after the first minute."""
    q = 1200.0 * (1 + 0.003 * np.random.default_rng(3).standard_normal(6000))
    st = _states(q)
    assert set(st[600:]) == {rigstate.CIRCULATING}


def test_a_back_pressure_pump_step_is_treated_like_a_rig_pump_change():
    """method.md: "A back-pressure pump change is treated like a rig-pump change"."""
    q = np.full(2500, 1200.0)
    bpp = np.r_[np.zeros(1000), np.linspace(0, 200, 50), np.full(1450, 200.0)]
    st = _states(q, bpp)
    end = np.flatnonzero(st == rigstate.PUMP_RAMP)[-1] + 1
    assert 1000 < end <= 1050 + 30
    assert set(st[end : end + 300]) == {rigstate.SETTLING}
    assert set(st[end + 300 : end + 600]) == {rigstate.RE_REFERENCING}
    assert st[end + 600] == rigstate.CIRCULATING


# ------------------------------------------------------------------------------------------- reference


def _model(sigma: float = 1e-9) -> ReferenceModel:
    """A negligible H0 spread by default, so that only the fixed guards count (the noise allowance has its
    own test in test_rigstate_reference.py)."""
    return flat_reference_model(sigma)


def _re_reference(tracker: ReferenceTracker, raw: np.ndarray, q: float, seconds: float = 30.0) -> np.ndarray:
    """A re-referencing window of ``seconds`` at ``raw``, then one circulating sample (returned)."""
    for _ in range(round(seconds / DT)):
        tracker.push(raw, q, rigstate.RE_REFERENCING)
    return tracker.push(raw, q, rigstate.CIRCULATING)


def _shifted(model: ReferenceModel, q: float, channel: int, shift: float) -> np.ndarray:
    raw = np.array(model.prediction(q))
    raw[channel] += shift
    return raw


def test_friction_residuals_are_in_pressure_terms_at_the_current_flow():
    """method.md: "Friction residuals are taken in pressure terms at the current flow, relative to the
    calibration friction (transmitter noise divided by f(q) then has the same spread at every pump rate)":
    a 0.03 bar error on the θ_b difference reads, at any flow q, as θ_b off by 0.03/(q/1000)² bar at
    1000 L/min, and as the same residual 0.03 / (θ̄_b·(q̄/1000)²) = 0.03/(4·1.44) at every flow."""
    model = dataclasses.replace(_model(sigma=10.0), q_bar=1200.0, dq_per_q=-0.002)
    for q in (600.0, 1200.0, 2000.0):
        tracker = ReferenceTracker(model, ReferenceSettings(), DT)
        x = tracker.push(_shifted(model, q, 1, 0.03 / (q / 1000.0) ** 2), q, rigstate.CIRCULATING)
        assert x[1] == pytest.approx(0.03 / (4.0 * 1.44), rel=1e-12)
        assert x[3] == pytest.approx(0.0, abs=1e-15)


def test_the_flow_residual_follows_a_part_proportional_to_the_pump_flow():
    """reference.py 2: "the flow change has a part proportional to the flow ... μ_Δq = c·q_p": with
    c = −0.002, Δq̂ = −4 L/min is H0 at 2000 L/min; 12 L/min less is a residual of −12/q̄."""
    model = dataclasses.replace(_model(sigma=10.0), q_bar=1200.0, dq_per_q=-0.002)
    tracker = ReferenceTracker(model, ReferenceSettings(), DT)
    raw = np.array(model.theta_bar)
    raw[3] = -4.0 - 12.0
    x = tracker.push(raw, 2000.0, rigstate.CIRCULATING)
    assert x[3] == pytest.approx(-12.0 / 1200.0, rel=1e-12)


@pytest.mark.parametrize(("q", "bar", "rejected"), [(1000.0, 0.09, 0), (1000.0, 0.11, 1), (1500.0, 0.09, 0)])
def test_a_plateau_offset_of_up_to_0_1_bar_of_pressure_is_accepted(q, bar, rejected):
    """method.md: re-referencing is "accepted only within what an operating change can explain (0.1 bar of
    pressure ...)". The guard is in pressure at the new flow: at 1500 L/min a θ_a shift of 0.09/2.25 bar
    at 1000 L/min is 0.09 bar."""
    model = _model()
    tracker = ReferenceTracker(model, ReferenceSettings(), DT)
    raw = _shifted(model, q, 2, bar / (q / 1000.0) ** 2)
    _re_reference(tracker, raw, q)
    assert tracker.rejected_references == rejected


def test_the_pressure_guard_is_in_bar_at_the_new_flow():
    """0.06 bar at 1000 L/min is 0.135 bar at 1500 L/min: accepted at the first, rejected at the second."""
    model = _model()
    for q, rejected in ((1000.0, 0), (1500.0, 1)):
        tracker = ReferenceTracker(model, ReferenceSettings(), DT)
        _re_reference(tracker, _shifted(model, q, 0, 0.06), q)
        assert tracker.rejected_references == rejected


@pytest.mark.parametrize(
    ("q", "lpm", "rejected"),
    [
        (1000.0, 4.5, 0),  # at the calibration flow: 5 L/min
        (1000.0, 5.5, 1),
        (1500.0, 14.5, 0),  # 500 L/min from calibration: 5 + 2 % of 500 = 15 L/min
        (1500.0, 15.5, 1),
        (500.0, -14.5, 0),
        (500.0, -15.5, 1),
    ],
)
def test_a_flow_offset_of_5_lpm_plus_2_percent_of_the_distance_from_calibration_is_accepted(q, lpm, rejected):
    """method.md: "5 L/min + 2 % of the flow's distance from calibration"."""
    model = _model()
    tracker = ReferenceTracker(model, ReferenceSettings(), DT)
    _re_reference(tracker, _shifted(model, q, 3, lpm), q)
    assert tracker.rejected_references == rejected


def test_an_accepted_offset_becomes_the_plateau_reference_and_a_rejected_one_does_not():
    model = _model()
    tracker = ReferenceTracker(model, ReferenceSettings(), DT)
    x = _re_reference(tracker, _shifted(model, 1500.0, 3, 14.0), 1500.0)
    assert x[3] == pytest.approx(0.0, abs=1e-12)
    x = _re_reference(tracker, _shifted(model, 1500.0, 3, 40.0), 1500.0)
    # Rejected: measured against the calibrated prediction, so the 40 L/min show (noise ratio 0.5 here).
    assert x[3] * tracker.noise[3] == pytest.approx(40.0 / 1000.0)


def test_the_guard_is_measured_from_the_calibration_never_from_the_previous_plateau():
    """method.md: "The guard is measured from the calibration, never from the previous plateau, so
    offsets do not accumulate": two steps of 0.06 bar are each within 0.1 bar of the plateau before,
    the second is 0.12 bar from calibration."""
    model = _model()
    tracker = ReferenceTracker(model, ReferenceSettings(), DT)
    _re_reference(tracker, _shifted(model, 1000.0, 2, 0.06), 1000.0)
    assert tracker.rejected_references == 0
    _re_reference(tracker, _shifted(model, 1000.0, 2, 0.12), 1000.0)
    assert tracker.rejected_references == 1


def test_drift_is_tracked_with_a_20_minute_average():
    """method.md: "Slow drift (temperature-like) is tracked with a 20-minute average": a constant offset
    that never looks like a pending change (large H0 spread) is followed as d·(1 − e^(−t/1200 s))."""
    model = _model(sigma=10.0)
    tracker = ReferenceTracker(model, ReferenceSettings(), DT)
    offset = 0.01
    raw = _shifted(model, 1000.0, 0, offset)
    for _ in range(round(1200.0 / DT)):
        tracker.push(raw, 1000.0, rigstate.CIRCULATING)
    assert tracker.drift[0] == pytest.approx(offset * (1 - np.exp(-1.0)), rel=2e-3)


@pytest.mark.parametrize(("sigmas", "halted"), [(2.5, False), (3.6, True)])
def test_drift_tracking_halts_while_the_30_s_average_is_beyond_3_sigma(sigmas, halted):
    """method.md: drift tracking "halts while a 30 s average of the residual is beyond 3σ — σ of H0" (on
    the calibrated reference). A bias of 2.5σ is tracked throughout: after 10 minutes the drift has
    absorbed 1 − e^(−600/1200) ≈ 39 % of it; 3.6σ crosses 3σ within a minute and then halts the drift."""
    sigma = 0.01
    model = _model(sigma=sigma)
    tracker = ReferenceTracker(model, ReferenceSettings(), DT)
    bias = sigmas * sigma * model.theta_bar[0]
    raw = _shifted(model, 1000.0, 0, bias)
    for _ in range(round(600.0 / DT)):
        tracker.push(raw, 1000.0, rigstate.CIRCULATING)
    absorbed = tracker.drift[0] / bias
    if halted:
        assert absorbed < 0.1
    else:
        assert absorbed == pytest.approx(1 - np.exp(-0.5), rel=0.01)


# -------------------------------------------------------------------------------------- reporting floors


@pytest.mark.parametrize("kind", ["lost_circulation", "gas_influx", "washout"])
@pytest.mark.parametrize(("q_p", "floor"), [(500.0, 10.0), (1000.0, 10.0), (2000.0, 20.0)])
def test_flow_like_incidents_need_10_lpm_or_1_percent_of_the_pump_flow(kind, q_p, floor):
    """method.md: "10 L/min or 1 % of the pump flow for flow-like incidents"."""
    floors = ReportingFloors()
    assert not floors.reached(kind, 0.99 * floor, q_p, 0.0)
    assert floors.reached(kind, 1.01 * floor, q_p, 0.0)


def test_a_pack_off_needs_0_1_bar():
    """method.md: "0.1 bar for pack-off"."""
    floors = ReportingFloors()
    assert not floors.reached("pack_off", 0.099, 1000.0, 0.0)
    assert floors.reached("pack_off", 0.101, 1000.0, 0.0)


def test_a_plugging_needs_0_1_bar_of_extra_bit_loss_and_1_percent_of_the_nozzle_area():
    """method.md: "0.1 bar ... for a plugging's extra bit pressure loss (and 1 % of the nozzle area)"."""
    floors = ReportingFloors()
    assert not floors.reached("bit_plugging", 0.2, 1000.0, 0.099)
    assert floors.reached("bit_plugging", 0.2, 1000.0, 0.101)
    assert not floors.reached("bit_plugging", 0.0099, 1000.0, 5.0)
    assert floors.reached("bit_plugging", 0.0101, 1000.0, 5.0)


# --------------------------------------------------------------------------------------------- events


def _events(alarm, kinds="lost_circulation", positions=None, magnitudes=None, rules=None):
    n = len(alarm)
    t = np.arange(n) * DT
    kinds = np.where(alarm, kinds, "").astype(object) if isinstance(kinds, str) else kinds
    positions = np.zeros(n, int) if positions is None else positions
    magnitudes = np.where(alarm, 100.0, np.nan) if magnitudes is None else magnitudes
    return build_events(np.asarray(alarm, bool), t, kinds, positions, magnitudes, rules or EventRules())


@pytest.mark.parametrize(("gap_s", "n_events"), [(29.9, 1), (30.5, 2)])
def test_stretches_less_than_30_s_apart_merge(gap_s, n_events):
    """method.md: "stretches less than 30 s apart merge"."""
    alarm = np.zeros(1000, bool)
    alarm[100:130] = True  # 2.9 s, confirmed
    second = 129 + round(gap_s / DT)
    alarm[second : second + 30] = True
    events = _events(alarm)
    assert len(events) == n_events
    assert events[0].start_s == pytest.approx(10.0)
    assert events[-1].end_s == pytest.approx((second + 29) * DT)


@pytest.mark.parametrize(("samples", "n_events"), [(10, 0), (11, 1)])
def test_one_unbroken_second_above_threshold_confirms_an_event(samples, n_events):
    """method.md: "One unbroken second above threshold confirms an event": 10 samples at 10 Hz span
    0.9 s, 11 span 1.0 s."""
    alarm = np.zeros(300, bool)
    alarm[100 : 100 + samples] = True
    assert len(_events(alarm)) == n_events


def test_unconfirmed_flicker_before_a_confirmed_run_joins_it_and_the_event_starts_at_the_flicker():
    """events.py docstring: "The confirmed event still starts at its first exceedance"."""
    alarm = np.zeros(1000, bool)
    alarm[100:105] = True  # 0.4 s, 25 s before the confirmed run
    alarm[355:400] = True
    (event,) = _events(alarm)
    assert event.start_s == pytest.approx(10.0) and event.end_s == pytest.approx(39.9)


@pytest.mark.parametrize(("last", "position"), [(0, None), (2, 2)])
def test_the_events_position_is_its_last_decision(last, position):
    """method.md: the event's position is "the last decision's", from the mean of every row since the
    onset: an early lead that the later rows overturn does not decide it (20 of 30 samples at
    segment 3, then segment 2 or no position to the end)."""
    alarm = np.zeros(300, bool)
    alarm[100:130] = True
    positions = np.zeros(300, int)
    positions[100:120] = 3
    positions[120:130] = last
    (event,) = _events(alarm, positions=positions)
    assert event.position == position


def test_the_last_decision_is_the_last_of_the_events_type():
    """The position is read from the last sample isolated as the event's type (events.py docstring)."""
    alarm = np.zeros(300, bool)
    alarm[100:145] = True
    kinds = np.full(300, "", dtype=object)
    kinds[100:130] = "lost_circulation"
    kinds[130:145] = "gas_influx"
    positions = np.zeros(300, int)
    positions[100:130] = 3  # the influx samples (no position) come after
    (event,) = _events(alarm, kinds=kinds, positions=positions)
    assert event.type == "lost_circulation" and event.position == 3

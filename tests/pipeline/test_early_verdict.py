"""The re-reference guard's early verdict (reference.py 6) and the pumps-off share of the account."""

from dataclasses import replace

import numpy as np
import pytest
from reference_models import flat_reference_model

from drilldiag.pipeline import rigstate
from drilldiag.pipeline.account import monitored_fraction, monitoring_note, pumps_off_monitored_fraction
from drilldiag.pipeline.reference import ReferenceSettings, ReferenceTracker, step_spread_about_trend

DT = 0.1
SIGMA = 0.01  # residual units: the H0 spread of a 30 s average of each channel
SETTINGS = ReferenceSettings(drift_time_s=1e12)


def _verdict_limit_bar(noise_ratio: float = 1.0) -> float:
    """θ_d at 1000 L/min (θ̄_d = 2 bar): the zero-error allowance 0.1 bar plus 4.5 spreads of a 5 s mean,
    short_sigma·√(2·30 s / 5 s) each at the noise ratio, in bar."""
    return 0.1 + 4.5 * SIGMA * np.sqrt(12.0) * noise_ratio * 2.0


def _after_a_ramp(offset_bar: float, settle_n: int = 300, ref_n: int = 300):
    """Residuals of a tracker fed, after a ramp, θ_d raised by ``offset_bar`` through settling and
    re-referencing and then one circulating sample; and the tracker."""
    tr = ReferenceTracker(flat_reference_model(SIGMA), SETTINGS, DT)
    raw = np.array(tr.model.prediction(1000.0))
    raw[0] += offset_bar  # bar at 1000 L/min = θ units here
    out = [tr.push(raw, 1000.0, rigstate.PUMP_RAMP)]
    out += [tr.push(raw, 1000.0, rigstate.SETTLING) for _ in range(settle_n)]
    out += [tr.push(raw, 1000.0, rigstate.RE_REFERENCING) for _ in range(ref_n)]
    out += [tr.push(raw, 1000.0, rigstate.CIRCULATING)]
    return np.array(out), tr


def test_a_shift_beyond_the_guard_opens_detection_once_the_verdict_window_is_full():
    x, tr = _after_a_ramp(1.02 * _verdict_limit_bar())
    assert tr.early_rejections == 1 and tr.rejected_references == 1
    assert np.all(tr.plateau == 0.0)  # kept on the calibrated prediction, as a rejection at the end does
    window = round(SETTINGS.verdict_window_s / DT)
    # NaN through the first window - 1 samples of the transient (the ramp's sample counts: the observer
    # adapts in it), then the residual of θ_d: the offset against the calibrated prediction, relative to
    # θ̄_d (noise ratio 1).
    assert np.all(np.isnan(x[: window - 1]))
    assert np.all(np.isfinite(x[window - 1 :]))
    assert x[window - 1 :, 0] == pytest.approx(1.02 * _verdict_limit_bar() / 2.0)


def test_a_shift_within_the_verdict_limit_waits_for_the_guard_at_the_end():
    x, tr = _after_a_ramp(0.98 * _verdict_limit_bar())
    assert tr.early_rejections == 0
    assert np.all(np.isnan(x[:-1]))  # detection off through settling and re-referencing, as before
    # The guard at the end, on the 30 s window with 3 spreads of its mean, rejects it.
    assert tr.rejected_references == 1


def test_the_verdict_window_restarts_after_each_transient():
    """Only samples of the current transient count: a shift that lasted less than the window before the
    pumps stopped (or the rig went back to circulating) raises no verdict."""
    tr = ReferenceTracker(flat_reference_model(SIGMA), SETTINGS, DT)
    raw = np.array(tr.model.prediction(1000.0))
    raw[0] += 2 * _verdict_limit_bar()
    window = round(SETTINGS.verdict_window_s / DT)
    for between in (rigstate.PUMPS_OFF, rigstate.CIRCULATING, rigstate.PUMPS_OFF):
        for _ in range(window - 1):
            tr.push(raw, 1000.0, rigstate.SETTLING)
        tr.push(raw, 1000.0, between)
    assert tr.early_rejections == 0
    for _ in range(window):
        tr.push(raw, 1000.0, rigstate.SETTLING)
    assert tr.early_rejections == 1


def test_the_verdict_watches_the_pump_ramp_and_keeps_the_window_into_settling():
    """A ramp in which the observer adapts is part of the transient: a shift there opens detection in the
    ramp itself, and a window begun in the ramp runs on into settling."""
    tr = ReferenceTracker(flat_reference_model(SIGMA), SETTINGS, DT)
    raw = np.array(tr.model.prediction(1000.0))
    raw[0] += 1.02 * _verdict_limit_bar()
    window = round(SETTINGS.verdict_window_s / DT)
    x = [tr.push(raw, 1000.0, rigstate.PUMP_RAMP) for _ in range(window)]
    assert tr.early_rejections == 1
    assert np.all(np.isnan(x[:-1])) and np.all(np.isfinite(x[-1]))  # the residual flows from the ramp on
    tr.reset()
    for _ in range(window // 2):
        tr.push(raw, 1000.0, rigstate.PUMP_RAMP)
    assert tr.early_rejections == 0
    for _ in range(window - window // 2):
        tr.push(raw, 1000.0, rigstate.SETTLING)
    assert tr.early_rejections == 1


@pytest.mark.parametrize(("shift", "fires"), [(0.98, False), (1.02, True)])
def test_the_verdict_spread_follows_the_window_own_noise(shift, fires):
    """θ_d alternating ±2 bar about the shift: sample-to-sample steps of 2 in residual units (θ̄_d = 2) against
    the model's H0 step of 1, a noise ratio of 2 measured in the window itself (the plateau's is 1), so the
    limit is the one at ratio 2; the mean over the (even) window is the shift alone."""
    tr = ReferenceTracker(flat_reference_model(SIGMA), SETTINGS, DT)
    base = np.array(tr.model.prediction(1000.0))
    window = round(SETTINGS.verdict_window_s / DT)
    for k in range(3 * window):
        raw = base.copy()
        raw[0] += shift * _verdict_limit_bar(2.0) + (2.0 if k % 2 else -2.0)
        tr.push(raw, 1000.0, rigstate.SETTLING)
    assert tr.early_rejections == int(fires)
    assert shift * _verdict_limit_bar(2.0) > 1.5 * _verdict_limit_bar(
        1.0
    )  # at the plateau's ratio: a verdict


def test_the_flow_channel_is_left_to_the_flow_balance():
    tr = ReferenceTracker(flat_reference_model(SIGMA), SETTINGS, DT)
    raw = np.array(tr.model.prediction(1000.0))
    raw[3] -= 200.0  # a 200 L/min loss: the flow balance's, not the verdict's
    for _ in range(300):
        tr.push(raw, 1000.0, rigstate.SETTLING)
    assert tr.early_rejections == 0


TIME = np.arange(0.0, 600.0, 0.1)


def test_the_pumps_off_share_is_reported_beside_the_pumps_on_share():
    state = np.full(len(TIME), rigstate.CIRCULATING, dtype=object)
    state[(TIME >= 100) & (TIME < 220)] = rigstate.PUMPS_OFF
    monitoring = state == rigstate.CIRCULATING
    monitoring[(TIME >= 130) & (TIME < 220)] = True  # the connection check after a 30 s hold-off
    assert pumps_off_monitored_fraction(state, monitoring) == pytest.approx(90 / 120, abs=1e-9)
    assert monitored_fraction(state, monitoring) == 1.0  # pumps-on share: unchanged by the stop
    assert pumps_off_monitored_fraction(np.full(3, rigstate.CIRCULATING), np.ones(3, bool)) is None
    assert monitoring_note(TIME, state, monitoring) == (
        "monitoring was off for 5.0 % of the log (30 s of 10 min): pumps off 30 s; "
        "the connection check watched 1 min 30 s with the pumps off"
    )


def _white_noise_expectation(n: int, sigma: float) -> float:
    """E of the mean over n changes of |d_k − d̄| for white noise of spread σ: d̄ = (x_n − x_0)/n, so
    Var(d_k − d̄) = 2σ²(1 − 1/n + 1/n²) at the two ends and 2σ²(1 + 1/n²) inside; E|N(0, v)| = √(2v/π)."""
    ends = 2.0 * np.sqrt(2.0 * 2.0 * sigma**2 * (1.0 - 1.0 / n + 1.0 / n**2) / np.pi)
    inside = (n - 2) * np.sqrt(2.0 * 2.0 * sigma**2 * (1.0 + 1.0 / n**2) / np.pi)
    return (ends + inside) / n


@pytest.mark.parametrize("m", [5, 50])
def test_the_window_step_spread_about_its_trend_has_the_white_noise_closed_form(m):
    """20,000 windows (columns) of white noise (σ = 0.3): the mean over windows is the closed form within
    4 of its standard errors; at m = 50 (5 s at 10 Hz) the closed form is E|d_k| = 2σ/√π within 0.03 %, so the
    H0 mean absolute change serves as its reference without a factor."""
    sigma, windows = 0.3, 20_000
    x = np.random.default_rng(14).normal(0.0, sigma, (m, windows))
    values = step_spread_about_trend(np.diff(x, axis=0))
    expected = _white_noise_expectation(m - 1, sigma)
    assert abs(values.mean() - expected) < 4.0 * values.std() / np.sqrt(windows)
    if m == 50:
        assert expected == pytest.approx(2.0 * sigma / np.sqrt(np.pi), rel=3e-4)


def test_a_linear_trend_adds_nothing_to_the_window_step_spread():
    x = np.random.default_rng(3).normal(0.0, 0.1, (50, 3))
    trend = np.arange(50.0)[:, None] * np.array([0.0, 0.5, -20.0]) + 7.0
    about = step_spread_about_trend(np.diff(x + trend, axis=0))
    assert about == pytest.approx(step_spread_about_trend(np.diff(x, axis=0)), abs=1e-12)
    plain = np.mean(np.abs(np.diff(x + trend, axis=0)), axis=0)
    assert plain[2] > 19.0  # the plain mean |d_k| is the slope itself


def _trend_through_a_ramp(mean_bar: float, slope_bar: float) -> ReferenceTracker:
    """A tracker fed one verdict window of θ_d changing by ``slope_bar`` a sample (0.004 bar = 0.002 in
    residual units, twice the model's H0 step of 0.001) about a window mean of ``mean_bar``."""
    model = replace(flat_reference_model(SIGMA), step_spread=(0.001,) * 5)
    tr = ReferenceTracker(model, SETTINGS, DT)
    base = np.array(tr.model.prediction(1000.0))
    window = round(SETTINGS.verdict_window_s / DT)
    for k in range(window):
        raw = base.copy()
        raw[0] += mean_bar + slope_bar * (k - (window - 1) / 2.0)
        tr.push(raw, 1000.0, rigstate.PUMP_RAMP)
    return tr


@pytest.mark.parametrize(("shift", "fires"), [(0.98, False), (1.02, True)])
def test_a_deviation_growing_away_from_zero_is_judged_at_the_plateau_noise_not_its_slope(shift, fires):
    """An incident's onset: θ_d's deviation rising from zero at 0.004 bar a sample. The plain mean |d_k|
    would read a noise ratio of 2 and double the spread; about the trend it is 0, so the limit at the
    first full window is the one at the plateau's ratio 1."""
    tr = _trend_through_a_ramp(shift * _verdict_limit_bar(1.0), 0.004)
    assert tr.early_rejections == int(fires)
    assert 1.02 * _verdict_limit_bar(1.0) < 0.6 * _verdict_limit_bar(2.0)  # at ratio 2: no verdict


def test_a_deviation_shrinking_towards_zero_keeps_the_plain_noise_ratio():
    """The observer catching up after a hold of its adaptation: θ_d's deviation falling at 0.004 bar a
    sample through a window whose mean lies above the limit at ratio 1 but inside the one at ratio 2
    (the plain mean |d_k|): no verdict."""
    assert _trend_through_a_ramp(1.02 * _verdict_limit_bar(1.0), -0.004).early_rejections == 0
    assert _trend_through_a_ramp(1.02 * _verdict_limit_bar(2.0), -0.004).early_rejections == 1

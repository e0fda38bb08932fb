"""Rig-state machine and the operating-point reference: known sequences, guards, floors."""

import numpy as np
import pandas as pd
import pytest
from reference_models import flat_reference_model

from drilldiag.detection.events import ReportingFloors
from drilldiag.logs.log import Log
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.calibration import pressure_transmitter_noise
from drilldiag.pipeline.reference import ReferenceModel, ReferenceSettings, ReferenceTracker

DT = 0.1


def _states(q):
    s = rigstate.RigStateSettings()
    return rigstate.classify(np.asarray(q, float), np.ones(len(q), bool), s, DT)


def test_a_pump_step_walks_ramp_settle_reference_then_circulating():
    q = np.r_[np.full(1000, 1300.0), np.linspace(1300, 900, 200), np.full(1500, 900.0)]
    st = _states(q)
    s = rigstate.RigStateSettings()
    # Start of the log: settle and reference before monitoring.
    n_start = round((s.settle_s + s.reference_s) / DT)
    assert set(st[:n_start]) <= {rigstate.SETTLING, rigstate.RE_REFERENCING}
    assert st[n_start] == rigstate.CIRCULATING
    ramp = np.flatnonzero(st == rigstate.PUMP_RAMP)
    assert 1000 <= ramp[0] <= 1000 + 20 and ramp[-1] >= 1199 - 20  # the ramp is seen within 2 s
    after = st[ramp[-1] + 1 :]
    n_settle, n_ref = round(s.settle_s / DT), round(s.reference_s / DT)
    assert set(after[:n_settle]) == {rigstate.SETTLING}
    assert set(after[n_settle : n_settle + n_ref]) == {rigstate.RE_REFERENCING}
    assert set(after[n_settle + n_ref :]) == {rigstate.CIRCULATING}


def test_pumps_off_below_the_flow_floor_and_a_steady_pump_is_never_a_ramp():
    rng = np.random.default_rng(0)
    q = 1300 * (1 + 0.002 * rng.standard_normal(3000))  # stroke-counter noise 0.2 %
    st = _states(q)
    assert rigstate.PUMP_RAMP not in set(st)
    st = _states(np.r_[np.full(700, 1300.0), np.zeros(300)])
    assert set(st[-290:]) == {rigstate.PUMPS_OFF}


def _model():
    return flat_reference_model(1e-3)


def _feed(tracker, raw, q, state, n):
    return [tracker.push(np.asarray(raw, float), q, state) for _ in range(n)][-1]


def test_reference_accepts_an_operating_shift_within_the_guard_and_rejects_an_incident():
    model = _model()
    tr = ReferenceTracker(model, ReferenceSettings(drift_time_s=1e12), DT)
    # At 1500 L/min θ_d reads 0.02 bar·(1000/1500)² higher: a 0.02 bar zero offset, within 0.1 bar.
    shifted = np.array(model.theta_bar) + np.array([0.02 / 2.25, 0, 0, 0, 0])
    shifted[3] = model.dq_per_q * 1500
    _feed(tr, shifted, 1500.0, rigstate.RE_REFERENCING, 300)
    x = _feed(tr, shifted, 1500.0, rigstate.CIRCULATING, 1)
    assert np.allclose(x, 0.0, atol=1e-12) and tr.rejected_references == 0
    # A 60 L/min loss that began during the ramp: more than the 5 + 2 % · 500 L/min flow guard.
    lossy = shifted.copy()
    lossy[3] -= 60.0
    _feed(tr, lossy, 1500.0, rigstate.RE_REFERENCING, 300)
    x = _feed(tr, lossy, 1500.0, rigstate.CIRCULATING, 1)
    assert tr.rejected_references == 1
    # Noise-free input: the noise ratio sits at its lower bound and scales the residual by 1/0.5.
    assert x[3] * tr.noise[3] == pytest.approx(-60.0 / model.q_bar)


JITTER = 1e-4  # residual units: the reference windows below alternate ±JITTER around their mean


def _noisy_model(sigma: float):
    """short_sigma = sigma; step_spread = 2·JITTER, so an alternating window has noise ratio 1."""
    return ReferenceModel(
        **{**_model().__dict__, "short_sigma": (sigma,) * 5, "step_spread": (2 * JITTER,) * 5}
    )


def _reference_window(tracker, mean, q, n=300):
    scale = tracker.model.scale(q)
    for k in range(n):
        tracker.push(np.asarray(mean, float) + (-1) ** k * JITTER * scale, q, rigstate.RE_REFERENCING)


def test_the_guard_allows_for_the_noise_of_the_reference_window():
    """A 30 s mean has spread short_sigma·√2 (EWMA over τ = 30 s against a block mean over 30 s): the
    guard on θ_d at 1000 L/min is 0.1 bar + 3 of those, in bar."""
    sigma = 0.01  # residual units (relative change of θ_d)
    allowance_bar = 3 * sigma * np.sqrt(2.0) * 2.0  # θ̄_d = 2 bar at 1000 L/min
    for excess, rejected in ((0.9, 0), (1.1, 1)):
        tr = ReferenceTracker(_noisy_model(sigma), ReferenceSettings(drift_time_s=1e12), DT)
        raw = np.array(_model().prediction(1000.0))
        raw[0] += 0.1 + excess * allowance_bar  # bar at 1000 L/min = θ units here
        _reference_window(tr, raw, 1000.0)
        _feed(tr, raw, 1000.0, rigstate.CIRCULATING, 1)
        assert tr.noise == pytest.approx(1.0)
        assert tr.rejected_references == rejected


@pytest.mark.parametrize(
    ("noise_bar", "offset_bar", "rejected"),
    [(0.03, 0.095, 0), (0.03, 0.105, 1), (0.015, 0.105, 1), (0.06, 0.195, 0), (0.06, 0.205, 1)],
)
def test_the_zero_error_allowance_grows_with_the_transmitters_noise(noise_bar, offset_bar, rejected):
    """reference.py 3: the guard's 0.1 bar zero error is for transmitters of 0.03 bar white noise;
    twice as noisy ones are allowed 0.2 bar, quieter ones never less than 0.1 bar (θ_a at 1000 L/min,
    a noise-free window: the window-noise term is ~0)."""
    model = ReferenceModel(**{**_noisy_model(1e-9).__dict__, "pressure_noise_bar": noise_bar})
    assert model.zero_error_bar(ReferenceSettings()) == pytest.approx(0.1 * max(1.0, noise_bar / 0.03))
    tr = ReferenceTracker(model, ReferenceSettings(drift_time_s=1e12), DT)
    raw = np.array(model.prediction(1000.0))
    raw[2] += offset_bar
    _reference_window(tr, raw, 1000.0)
    _feed(tr, raw, 1000.0, rigstate.CIRCULATING, 1)
    assert tr.rejected_references == rejected


def test_the_transmitter_noise_is_the_white_noise_of_the_downhole_and_choke_pressures():
    """pressure_transmitter_noise: std of first differences / √2 is σ for white noise (here 0.05 bar on
    every pressure but p_p, which carries a large pump pulsation and is left out), whatever the slow
    signal (a 0.2 bar/s set-point move changes a 10 Hz difference by 0.02 bar, a constant)."""
    rng = np.random.default_rng(5)
    n = 20000
    t = np.arange(n) * DT
    frame = {"time_s": t, "p_p_bar": 30.0 + 3.0 * np.sin(t * 20.0)}
    for name in ("p_c_bar", "p_d_bar", "p_a1_bar", "p_a2_bar"):
        frame[name] = 10.0 + 0.2 * t + 0.05 * rng.standard_normal(n)
    log = Log(pd.DataFrame(frame), "synthetic.csv", 2, DT, ((0, n),), np.zeros(n, bool))
    rows = np.ones(n, bool)
    # The std of n−1 differences has relative standard error ≈ 1/√(2n): 0.5 % here; 3 % is ~6 of it.
    assert pressure_transmitter_noise(log, rows) == pytest.approx(0.05, rel=0.03)


def test_drift_tracking_allows_for_the_error_of_a_re_referenced_offset():
    """A bias of 4 short_sigma halts drift tracking on the calibrated reference (a pending change), but
    not after a 30 s re-reference, whose own error makes the test's spread short_sigma·√3."""
    sigma = 0.01
    model = _noisy_model(sigma)
    mu = np.array(model.prediction(1000.0))
    biased = mu.copy()
    biased[0] += 4 * sigma * model.theta_bar[0]
    calibrated = ReferenceTracker(model, ReferenceSettings(), DT)
    _feed(calibrated, biased, 1000.0, rigstate.CIRCULATING, 3000)
    re_referenced = ReferenceTracker(model, ReferenceSettings(), DT)
    _reference_window(re_referenced, mu, 1000.0)
    _feed(re_referenced, biased, 1000.0, rigstate.CIRCULATING, 3000)
    # Both track for the first ~30 s while the short average builds up; only the second goes on.
    assert re_referenced.drift[0] > 5 * calibrated.drift[0] > 0


def test_noise_ratio_rescales_residuals_of_a_noisier_plateau():
    # The short spread matches the white noise fed (std 0.2 a sample: 0.2·√(0.1 s / 60 s) ≈ 0.008 for the
    # 30 s average), as a calibration on that noise would give; with _model()'s 1e-3 the spread of a 5 s
    # mean of that noise (0.028) would be 8 of the model's (1e-3·√12), an incident to the early verdict.
    model = flat_reference_model(0.01)
    rng = np.random.default_rng(1)
    tr = ReferenceTracker(model, ReferenceSettings(drift_time_s=1e12), DT)
    mu = np.array(model.prediction(1000.0))
    for _ in range(300):
        tr.push(
            mu + 2.0 * rng.standard_normal(5) * np.array(model.theta_bar) * 0.1,
            1000.0,
            rigstate.RE_REFERENCING,
        )
    tr.push(mu, 1000.0, rigstate.CIRCULATING)
    # Mean |Δx| of white noise of std σ is 2σ/sqrt(pi); H0 spread was 1.0 in these units.
    expected = 2 * 0.2 * 2 / np.sqrt(np.pi)
    assert np.all(tr.noise >= 0.5) and np.all(tr.noise <= 4.0)
    assert tr.noise[0] == pytest.approx(max(0.5, expected), rel=0.15)


def test_reporting_floors():
    f = ReportingFloors()
    assert not f.reached("lost_circulation", 9.0, 500.0, 0.0)
    assert f.reached("lost_circulation", 12.0, 500.0, 0.0)
    assert not f.reached("lost_circulation", 12.0, 1500.0, 0.0)  # 1 % of 1500 L/min is 15
    assert not f.reached("bit_plugging", 0.03, 400.0, 0.05)  # too little bit pressure change
    assert f.reached("bit_plugging", 0.03, 1300.0, 0.3)
    assert not f.reached("pack_off", 0.05, 1300.0, 0.0)
    assert not f.reached("gas_influx", float("nan"), 1300.0, 0.0)


def test_a_back_pressure_pump_change_is_an_operational_change_too():
    q = np.full(2000, 1300.0)
    bpp = np.r_[np.zeros(1000), np.linspace(0, 300, 100), np.full(900, 300.0)]
    st = rigstate.classify(q, np.ones(2000, bool), rigstate.RigStateSettings(), DT, bpp)
    assert rigstate.PUMP_RAMP in set(st[1000:1110])
    assert st[-1] == rigstate.RE_REFERENCING or st[-1] == rigstate.CIRCULATING


def test_a_slow_ramp_is_an_operational_change_and_keeps_monitoring_off():
    # 2 L/min/s from 600 to 1200 L/min: below the 2 s ramp threshold, far above the 30 s one.
    q = np.r_[np.full(1500, 600.0), np.linspace(600, 1200, 3000), np.full(1500, 1200.0)]
    st = _states(q)
    during = st[1500 + 400 : 4500]
    assert rigstate.CIRCULATING not in set(during)
    assert st[-1] == rigstate.CIRCULATING


def test_drift_learns_a_friction_bias_at_its_inverse_error_variance_below_the_calibration_flow():
    """The same small θ_d bias, seen on the calibrated reference at q̄ and at q̄/2: the drift is its
    exponential average with gain α = dt/drift_time_s at q̄, and α·(1/2)^(2e) at q̄/2 (θ̂'s error grows
    as (q̄/q)^e); above q̄ the gain stays α. Closed form: drift_n = bias·(1 − (1 − gain)^n)."""
    model = flat_reference_model(0.01)
    settings = ReferenceSettings()
    alpha, n = DT / settings.drift_time_s, 3000
    bias = 0.1 * 0.01 * model.theta_bar[0]  # 0.1 short spreads: never a pending change
    for q, weight in ((1000.0, 1.0), (500.0, 0.5 ** (2 * model.friction_exponent)), (1500.0, 1.0)):
        raw = np.array(model.prediction(q))
        raw[0] += bias
        tracker = ReferenceTracker(model, settings, DT)
        _feed(tracker, raw, q, rigstate.CIRCULATING, n)
        assert tracker.drift[0] == pytest.approx(bias * (1 - (1 - alpha * weight) ** n), rel=1e-9)
        assert tracker.drift[3] == 0.0  # Δq̂ carries no bias here

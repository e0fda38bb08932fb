"""The Diagnoser end to end on the observer's own model with a known loss; batch = stream; errors."""

import dataclasses

import numpy as np
import pandas as pd
import pytest

from drilldiag.errors import CalibrationError, ConfigError
from drilldiag.pipeline.diagnoser import Diagnoser
from drilldiag.pipeline.serialize import load_calibration, load_diagnosis, save_calibration, save_diagnosis
from drilldiag.pipeline.settings import DiagnoserSettings

LOSS_START_S, LOSS_LPM = 700.0, 150.0  # as in conftest's shared log
SETTINGS = DiagnoserSettings(window_localization=200)


def test_shared_log_is_the_one_described(loss_case):
    assert loss_case == (LOSS_START_S, LOSS_LPM, SETTINGS)


def test_known_loss_is_detected_typed_located_and_sized(diagnosis):
    losses = [e for e in diagnosis.events if e.type == "lost_circulation"]
    assert len(losses) == 1
    (loss,) = losses
    # The loss ramps in over 20 s from 700 s: a 150 L/min loss is ~10 σ of Δq̂ within seconds.
    assert LOSS_START_S <= loss.start_s <= LOSS_START_S + 30.0
    assert loss.position == 1  # the model's loss leaves just above the bit
    # Magnitude from −Δq̂: the steady loss within 5 % (the observer's Δq̂ is unbiased in model 2).
    assert loss.magnitude == pytest.approx(LOSS_LPM, rel=0.05)
    assert loss.magnitude_unit == "lpm"


def test_before_the_loss_the_statistic_stays_mostly_below_threshold(diagnosis):
    """In-sample (mostly the calibration's own 0-600 s): the only passing check of the exceedance rate; its
    fresh-data twin in test_diagnosis_rules.py is a strict xfail (docs/testing.md, superseded assertions)."""
    t = diagnosis.time_s
    h0 = (t > 100) & (t < LOSS_START_S) & diagnosis.monitoring
    g = diagnosis.statistics["g_det_t"].to_numpy()[h0]
    # P_FA = 1e-6 per sample; allow the known Weibull-tail optimism (notes: ~1e-4 actual) and no more.
    assert np.mean(g > diagnosis.thresholds["det_t"]) < 1e-3


def test_batch_equals_stream(calibrated, loss_log, diagnosis):
    diagnoser, calibration = calibrated
    stream = diagnoser.stream(calibration)
    steps = [stream.push(row) for row in loss_log.frame.to_dict("records")]
    g = np.array([s.g_detection for s in steps])
    ref = diagnosis.statistics["g_det_t"].to_numpy()
    assert np.array_equal(np.isnan(g), np.isnan(ref))
    np.testing.assert_allclose(g[~np.isnan(g)], ref[~np.isnan(ref)], rtol=1e-9, atol=1e-9)
    gl = np.array([s.g_localization for s in steps])
    ref_l = diagnosis.statistics["g_loc_t"].to_numpy()
    assert np.array_equal(np.isnan(gl), np.isnan(ref_l))
    np.testing.assert_allclose(gl[~np.isnan(gl)], ref_l[~np.isnan(ref_l)], rtol=1e-9, atol=1e-9)
    assert [s.incident for s in steps] == list(diagnosis.isolated_type)
    assert [s.position for s in steps] == list(diagnosis.position)
    assert len(stream.events) == len(diagnosis.events)
    for a, b in zip(stream.events, diagnosis.events, strict=True):
        assert (a.type, a.position, a.start_s, a.end_s, a.magnitude_unit) == (
            b.type,
            b.position,
            b.start_s,
            b.end_s,
            b.magnitude_unit,
        )
        # Magnitudes are medians of window means summed in a different order: equal to rounding.
        assert a.magnitude == pytest.approx(b.magnitude, rel=1e-9)


def test_calibration_round_trips_through_json(tmp_path, calibrated, loss_log, diagnosis):
    diagnoser, calibration = calibrated
    save_calibration(calibration, tmp_path / "cal.json")
    again = diagnoser.run(loss_log, load_calibration(tmp_path / "cal.json"))
    assert again.events == diagnosis.events
    np.testing.assert_allclose(
        again.statistics["g_det_t"].to_numpy(), diagnosis.statistics["g_det_t"].to_numpy(), equal_nan=True
    )


def test_diagnosis_round_trips_through_its_files(tmp_path, diagnosis):
    save_diagnosis(diagnosis, tmp_path / "run")
    back = load_diagnosis(tmp_path / "run")
    assert back.events == diagnosis.events
    assert np.array_equal(back.alarm, diagnosis.alarm)
    assert list(back.isolated_type) == list(diagnosis.isolated_type)


def test_detector_and_isolation_change_without_recalibration(calibrated, loss_log):
    diagnoser, calibration = calibrated
    for detector in ("gaussian", "univariate"):
        s = dataclasses.replace(SETTINGS, detector=detector, isolation="paper")
        out = Diagnoser(diagnoser.well, s).run(loss_log, calibration)
        assert any(e.type == "lost_circulation" and e.start_s >= LOSS_START_S for e in out.events)


def test_other_windows_need_a_new_calibration(calibrated, loss_log):
    diagnoser, calibration = calibrated
    other = Diagnoser(diagnoser.well, dataclasses.replace(SETTINGS, window_detection=100))
    with pytest.raises(CalibrationError, match="calibrate again"):
        other.run(loss_log, calibration)


def test_shared_calibration_and_runs_equal_separate_ones(calibrated, loss_log):
    """calibrate_windows/run_many only share work: every number equals a separate calibrate/run."""
    diagnoser, _ = calibrated
    windows = (60, SETTINGS.window_detection)
    shared = diagnoser.calibrate_windows(loss_log, (0.0, 600.0), windows)
    # Every detector and both isolation rules, on both shared calibrations: each pair once, not the
    # product (each is checked against a calibration and run of its own).
    variants = [
        (0, "t", "likelihood"),
        (1, "gaussian", "paper"),
        (0, "univariate", "likelihood"),
        (1, "t", "paper"),
    ]
    pairs = [
        (shared[c], dataclasses.replace(shared[c].settings, detector=d, isolation=i)) for c, d, i in variants
    ]
    together = diagnoser.run_many(loss_log, pairs)
    for (cal, settings), got in zip(pairs, together, strict=True):
        alone = Diagnoser(diagnoser.well, settings)
        own_cal = alone.calibrate(loss_log, (0.0, 600.0))
        assert cal.thresholds == own_cal.thresholds
        want = alone.run(loss_log, own_cal)
        pd.testing.assert_frame_equal(got.statistics, want.statistics, check_exact=True)
        assert got.events == want.events
        assert np.array_equal(got.position, want.position) and np.array_equal(got.alarm, want.alarm)


@pytest.mark.parametrize(
    ("interval", "message"),
    [((0.0, 90.0), "fewer than"), ((500.0, 400.0), "empty"), ((0.0, 5000.0), "outside the log")],
)
def test_unusable_calibration_intervals_say_why(well, loss_log, interval, message):
    with pytest.raises(CalibrationError, match=message):
        Diagnoser(well, SETTINGS).calibrate(loss_log, interval)


def test_settings_are_validated():
    with pytest.raises(ConfigError, match="window_detection"):
        DiagnoserSettings(window_detection=1)
    with pytest.raises(ConfigError, match="p_fa_detection"):
        DiagnoserSettings(p_fa_detection=1.5)


def test_batch_equals_stream_for_the_univariate_detector(calibrated, loss_log):
    """The per-channel detector alarms when any channel is above its own threshold, in both forms."""
    diagnoser, calibration = calibrated
    uni = Diagnoser(diagnoser.well, dataclasses.replace(SETTINGS, detector="univariate"))
    batch = uni.run(loss_log, calibration)
    stream = uni.stream(calibration)
    steps = [stream.push(row) for row in loss_log.frame.to_dict("records")]
    assert [s.alarm for s in steps] == list(batch.alarm)
    assert [s.incident for s in steps] == list(batch.isolated_type)
    assert [s.position for s in steps] == list(batch.position)

"""check_calibration_interval: the one rule for a calibration interval's bounds (core and dashboard)."""

from __future__ import annotations

import pytest

from drilldiag.errors import CalibrationError
from drilldiag.pipeline.calibration import check_calibration_interval


def test_an_interval_inside_the_log_is_returned_as_floats(loss_log):
    assert check_calibration_interval(loss_log, (0, 600)) == (0.0, 600.0)


def test_the_end_may_reach_one_sample_period_past_the_last_row(loss_log):
    last, dt = float(loss_log.time_s[-1]), loss_log.sample_period_s
    assert check_calibration_interval(loss_log, (0.0, last + dt)) == (0.0, last + dt)
    with pytest.raises(
        CalibrationError, match=r"<simulate_model2>: .* lies outside the log \(0\.0-820\.0 s\)"
    ):
        check_calibration_interval(loss_log, (0.0, last + 2 * dt))
    with pytest.raises(CalibrationError, match="lies outside the log"):
        check_calibration_interval(loss_log, (-1.0, 600.0))


@pytest.mark.parametrize("interval", [(600.0, 600.0), (600.0, 100.0)])
def test_an_empty_interval_is_refused_by_name(loss_log, interval):
    with pytest.raises(CalibrationError, match=r"<simulate_model2>: calibration interval .* is empty"):
        check_calibration_interval(loss_log, interval)

"""PWD by mud pulse: a downhole channel with one value every 10 s keeps only its own samples (blank or
repeated rows are not data), is never bridged nor splits the log, and the observer updates the friction
that needs it only when a value arrives."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag.estimation.observer import AdaptiveObserver
from drilldiag.logs.layout import SensorLayout, keep_first_sensors
from drilldiag.logs.pulsed import fresh_samples
from drilldiag.logs.reader import read_log
from drilldiag.well import load_well

PULSE_S = 10.0


def _pwd_frame(log_frame, hold: bool):
    frame = log_frame(600).drop(columns=["p_d_bar", "p_a2_bar", "p_a3_bar", "p_a4_bar"])
    t = frame["time_s"].to_numpy()
    arrives = np.r_[True, np.diff(np.floor(t / PULSE_S)) > 0]
    values = frame["p_a1_bar"].to_numpy().copy()
    if hold:  # the recorder repeats the last value until the next arrives
        last = np.maximum.accumulate(np.where(arrives, np.arange(len(t)), 0))
        values = values[last]
    else:
        values[~arrives] = np.nan
    frame["p_a1_bar"] = values
    return frame, arrives


@pytest.mark.parametrize("hold", [False, True])
def test_a_mud_pulse_channel_keeps_its_own_samples(tmp_log, log_frame, hold):
    frame, arrives = _pwd_frame(log_frame, hold)
    log = read_log(tmp_log(frame), well=keep_first_sensors(load_well(), 1))
    assert log.pulsed == ("p_a1_bar",)
    np.testing.assert_array_equal(np.isfinite(log.column("p_a1_bar")), arrives)
    np.testing.assert_array_equal(log.column("p_a1_bar")[arrives], frame["p_a1_bar"].to_numpy()[arrives])
    assert log.segments == ((0, len(frame)),) and not log.bridged.any()
    assert any("mud-pulse" in n and "every 10 s" in n for n in log.notices)


def test_a_channel_sampled_at_the_log_rate_is_not_pulsed(tmp_log, log_frame):
    frame = log_frame(600)
    frame["p_a1_bar"] = frame["p_a1_bar"].round(1)  # coarse resolution repeats values, but often changes
    log = read_log(tmp_log(frame))
    assert log.pulsed == ()


def test_fresh_samples_are_new_finite_values():
    v = np.array([np.nan, 1.0, 1.0, np.nan, 2.0, 2.0, 1.0])
    np.testing.assert_array_equal(fresh_samples(v), [False, True, False, False, True, False, True])


def test_the_observer_moves_the_annulus_friction_only_when_a_value_arrives(tmp_log, log_frame):
    frame, arrives = _pwd_frame(log_frame, hold=False)
    well = keep_first_sensors(load_well(), 1)
    log = read_log(tmp_log(frame), well=well)
    estimates = AdaptiveObserver(well, layout=SensorLayout(False, 1)).run(log).frame
    adapting = estimates["adapting"].to_numpy()
    moved = np.r_[False, np.diff(estimates["theta_a"].to_numpy()) != 0]
    assert moved.any()
    assert not np.any(moved & ~arrives)
    # The string-and-bit friction needs p_a1 too (p_p − p_a1); Δq̂ needs no downhole pressure.
    moved_db = np.r_[False, np.diff(estimates["theta_db"].to_numpy()) != 0]
    assert not np.any(moved_db & ~arrives)
    assert np.all(np.isfinite(estimates["dq_hat"].to_numpy()[adapting]))

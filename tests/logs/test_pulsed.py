"""PWD by mud pulse: a downhole channel with one value every 10 s keeps only its own samples (blank or
repeated rows are not data), is never bridged nor splits the log, and the observer updates the friction
that needs it only when a value arrives. A channel without a telemetry cadence (constant with a rare
change) is not pulsed: it is the sensor validation's frozen rule's; a pulsed channel that stops sending is
the validation's dropout."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag.estimation.observer import AdaptiveObserver
from drilldiag.logs.layout import SensorLayout, keep_first_sensors
from drilldiag.logs.pulsed import MAX_SILENT_FRACTION, SILENT_PERIODS, fresh_samples
from drilldiag.logs.reader import read_log
from drilldiag.sensors import check_sensors, measure_noise
from drilldiag.sensors.faults import DROPOUT, FROZEN
from drilldiag.well import load_well

PULSE_S = 10.0


PWD_WELL = keep_first_sensors(load_well(), 1)


def _pwd_frame(log_frame, hold: bool, n: int = 600):
    frame = log_frame(n).drop(columns=["p_d_bar", "p_a2_bar", "p_a3_bar", "p_a4_bar"])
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


def _held(values: np.ndarray, changes: np.ndarray) -> np.ndarray:
    """``values`` repeated from each row where ``changes`` is True until the next (a recorder's hold)."""
    return values[np.maximum.accumulate(np.where(changes, np.arange(len(values)), 0))]


def test_a_constant_channel_with_a_rare_change_is_not_read_as_pulsed(tmp_log, log_frame):
    """Synthetic data, or a transmitter frozen from the start: a new value once a minute is no telemetry
    cadence (mud pulse sends every 5-20 s), so every row is kept as the log's own sample."""
    frame, _ = _pwd_frame(log_frame, hold=True, n=6000)
    t = frame["time_s"].to_numpy()
    frame["p_a1_bar"] = _held(frame["p_a1_bar"].to_numpy(), np.r_[True, np.diff(np.floor(t / 60.0)) > 0])
    log = read_log(tmp_log(frame), well=PWD_WELL)
    assert log.pulsed == ()
    np.testing.assert_array_equal(log.column("p_a1_bar"), frame["p_a1_bar"].to_numpy())


def test_a_cadence_that_stops_for_most_of_the_log_is_not_pulsed(tmp_log, log_frame):
    """Values every 10 s for 2 minutes, then one value held for 8 minutes while pumping: the silence
    covers far more than MAX_SILENT_FRACTION of the pumping time, a long constant stretch."""
    frame, arrives = _pwd_frame(log_frame, hold=True, n=6000)
    t = frame["time_s"].to_numpy()
    frame["p_a1_bar"] = _held(frame["p_a1_bar"].to_numpy(), arrives & (t < 120.0))
    assert MAX_SILENT_FRACTION < 480.0 / 600.0
    assert read_log(tmp_log(frame), well=PWD_WELL).pulsed == ()


def test_a_live_transmitter_that_freezes_is_flagged_by_the_frozen_rule_not_read_as_pulsed(tmp_log, log_frame):
    """Live at 10 Hz over the calibration interval, then stuck with a rare change: sampled at the log's
    rate, and the sensor validation's frozen rule flags each held stretch."""
    frame = log_frame(6000).drop(columns=["p_d_bar", "p_a2_bar", "p_a3_bar", "p_a4_bar"])
    t = frame["time_s"].to_numpy()
    stuck = t >= 300.0
    changes = ~stuck | (np.r_[True, np.diff(np.floor(t / 100.0)) > 0])
    frame["p_a1_bar"] = _held(frame["p_a1_bar"].to_numpy(), changes)
    log = read_log(tmp_log(frame), well=PWD_WELL)
    assert log.pulsed == ()
    check = check_sensors(log, measure_noise(log, (0.0, 300.0)), 150.0)
    faults = check.faults(log.time_s)
    assert {(f.channel, f.kind) for f in faults} == {("p_a1_bar", FROZEN)}
    assert faults[0].start_s == pytest.approx(302.0, abs=0.2)  # 2 s of holding: no live transmitter does
    assert faults[-1].end_s == pytest.approx(599.9, abs=1e-6)


def test_a_mud_pulse_channel_is_a_dropout_only_when_it_falls_silent(tmp_log, log_frame):
    """Every 10 s over 20 minutes but for 2 minutes of one held value while pumping: read as pulsed (the
    silence is 10 % of the log); no fault between regular values, a dropout from SILENT_PERIODS periods
    after the last value until the next one."""
    frame, arrives = _pwd_frame(log_frame, hold=True, n=12000)
    t = frame["time_s"].to_numpy()
    frame["p_a1_bar"] = _held(frame["p_a1_bar"].to_numpy(), arrives & ~((t > 600.0) & (t < 720.0)))
    log = read_log(tmp_log(frame), well=PWD_WELL)
    assert log.pulsed == ("p_a1_bar",)
    check = check_sensors(log, measure_noise(log, (0.0, 300.0)), 150.0)
    (fault,) = check.faults(log.time_s)
    assert (fault.channel, fault.kind) == ("p_a1_bar", DROPOUT)
    assert fault.start_s == pytest.approx(600.0 + SILENT_PERIODS * PULSE_S + 0.1, abs=1e-6)
    assert fault.end_s == pytest.approx(719.9, abs=1e-6)

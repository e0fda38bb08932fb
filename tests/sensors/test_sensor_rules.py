"""Each sensor rule on a synthetic canonical log with a known noise: it flags the fault it is for, at the
channel and time it was put, and nothing on clean data or on what the hydraulics do."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag.sensors import check_sensors, measure_noise, repaired, signals
from drilldiag.sensors.faults import DRIFT, DROPOUT, FROZEN, SPIKE, ZERO_FLOW, SensorCheck
from drilldiag.sensors.frozen import frozen_samples
from drilldiag.sensors.spikes import hold_last_good
from drilldiag.simulate.sensor_faults import as_log, constant, drifting, frozen, spiked

N, PERIOD = 6000, 0.1  # 600 s at 10 Hz; the first 300 s measure the noise
H0 = (0.0, 300.0)
MIN_FLOW = 150.0


@pytest.fixture
def clean(log_frame):
    return log_frame(n=N, period_s=PERIOD, seed=3)


def _check(frame) -> tuple[SensorCheck, np.ndarray]:
    log = as_log(frame)
    return check_sensors(log, measure_noise(log, H0), MIN_FLOW), log.time_s


def _only(check: SensorCheck, time_s: np.ndarray) -> tuple:
    return tuple((f.channel, f.kind) for f in check.faults(time_s))


def test_the_noise_is_measured_as_the_gaussian_sigma_it_was_drawn_with(clean):
    """canonical_frame draws white Gaussian noise of σ = 0.05 bar and 2 L/min; MAD of 3000 differences has
    a relative standard error of about 1.1/√3000 ≈ 2 %: 10 % is five of them."""
    noise = measure_noise(as_log(clean), H0)
    assert noise["p_p_bar"].sigma == pytest.approx(0.05, rel=0.10)
    assert noise["q_c_lpm"].sigma == pytest.approx(2.0, rel=0.10)
    assert noise["p_p_bar"].longest_hold == 0  # continuous noise never repeats a value


def test_a_clean_log_has_no_fault(clean):
    check, t = _check(clean)
    assert check.faults(t) == ()


def test_a_frozen_channel_is_flagged_once_it_has_held_longer_than_noise_allows(clean):
    check, t = _check(frozen(clean, "p_c_bar", 400.0, 450.0))
    assert _only(check, t) == (("p_c_bar", FROZEN),)
    (fault,) = check.faults(t)
    # Flagged at the sample where the hold reaches frozen_samples (2 s at 10 Hz), cleared when it moves.
    assert fault.start_s == pytest.approx(400.0 + (frozen_samples_of(clean) - 1) * PERIOD, abs=1e-6)
    assert fault.end_s == pytest.approx(449.9, abs=1e-6)


def frozen_samples_of(frame) -> int:
    log = as_log(frame)
    return frozen_samples(measure_noise(log, H0)["p_c_bar"], PERIOD)


def test_a_pump_flow_held_constant_is_not_a_frozen_meter(clean):
    """q_p is the operator's command (a stroke counter at a set rate may repeat its value)."""
    check, t = _check(frozen(clean, "q_p_lpm", 400.0, 450.0))
    assert check.faults(t) == ()


def test_a_return_flow_meter_at_zero_with_the_pumps_running_is_flagged(clean):
    check, t = _check(constant(clean, "q_c_lpm", 400.0, 460.0, 0.0))
    kinds = check.faults(t)
    zero = [f for f in kinds if f.kind == ZERO_FLOW]
    assert [(f.channel, f.start_s, f.end_s) for f in zero] == [
        ("q_c_lpm", pytest.approx(400.0), pytest.approx(459.9))
    ]


def test_returns_that_fall_to_zero_as_slowly_as_the_hydraulics_are_not_a_dead_meter(clean):
    """A total loss drains the returns over seconds: q_c ramps from 1200 to 0 in 20 s, pumps running."""
    frame = clean.copy()
    t = frame["time_s"].to_numpy()
    ramp = np.clip((t - 400.0) / 20.0, 0.0, 1.0)
    frame["q_c_lpm"] = frame["q_c_lpm"] * (1.0 - ramp) + 2.0 * np.random.default_rng(1).standard_normal(N)
    check, times = _check(frame)
    assert ZERO_FLOW not in {f.kind for f in check.faults(times)}


def test_a_spike_is_flagged_held_at_the_last_good_value_and_does_not_mute(clean):
    frame = spiked(clean, "p_p_bar", [350.0, 500.0], 20.0)  # 400 σ
    check, t = _check(frame)
    assert [(f.channel, f.kind, f.start_s) for f in check.faults(t)] == [
        ("p_p_bar", SPIKE, pytest.approx(350.0)),
        ("p_p_bar", SPIKE, pytest.approx(500.0)),
    ]
    assert not check.muting(["p_p_bar"]).any()
    log = as_log(frame)
    fixed = repaired(log, check).column("p_p_bar")
    k = int(np.argmin(np.abs(t - 350.0)))
    assert fixed[k] == log.column("p_p_bar")[k - 1]
    assert np.array_equal(np.delete(fixed, [k, k + 1500]), np.delete(log.column("p_p_bar"), [k, k + 1500]))


def test_a_step_that_stays_is_no_spike(clean):
    """A pressure that jumps and stays (a fast hydraulic change) is left to the diagnosis."""
    frame = clean.copy()
    frame.loc[frame["time_s"] >= 400.0, "p_p_bar"] += 20.0
    check, t = _check(frame)
    assert SPIKE not in {f.kind for f in check.faults(t)}


def test_one_annulus_pressure_drifting_alone_is_flagged_until_it_comes_back(clean):
    frame = drifting(clean, "p_a2_bar", 350.0, 450.0, 0.3)  # 0.5 bar over 100 s, then held
    frame = drifting(frame, "p_a2_bar", 500.0, 600.0, -0.3)  # and back
    check, t = _check(frame)
    (fault,) = check.faults(t)
    assert (fault.channel, fault.kind) == ("p_a2_bar", DRIFT)
    assert 350.0 < fault.start_s < 380.0
    assert 500.0 < fault.end_s < 600.0


def test_a_change_shared_by_the_neighbours_and_the_standpipe_is_no_drift(clean):
    """An incident or a flow change moves several pressures together: no transmitter moves alone."""
    frame = clean.copy()
    for c in ("p_p_bar", "p_d_bar", "p_a1_bar", "p_a2_bar", "p_a3_bar"):
        frame = drifting(frame, c, 350.0, 450.0, 0.3)
    check, t = _check(frame)
    assert check.faults(t) == ()


def test_a_dropout_is_the_channel_left_without_a_reading(clean):
    check, t = _check(constant(clean, "p_a3_bar", 400.0, 430.0, np.nan))
    assert [(f.channel, f.kind, f.start_s, f.end_s) for f in check.faults(t)] == [
        ("p_a3_bar", DROPOUT, pytest.approx(400.0), pytest.approx(429.9))
    ]


def test_hold_runs_and_latch_by_hand():
    assert signals.hold_runs(np.array([1.0, 1.0, 2.0, 2.0, 2.0, 3.0])).tolist() == [0, 1, 0, 1, 2, 0]
    onset = np.array([0, 0, 1, 0, 0, 0, 1, 0], dtype=bool)
    hold = np.array([1, 1, 1, 1, 0, 1, 1, 0], dtype=bool)
    assert signals.latch(onset, hold).tolist() == [0, 0, 1, 1, 0, 0, 1, 0]
    assert hold_last_good(np.array([1.0, 9.0, 9.0, 4.0]), np.array([0, 1, 1, 0], bool)).tolist() == [
        1.0,
        1.0,
        1.0,
        4.0,
    ]

"""Each sensor rule on a synthetic canonical log with a known noise: it flags the fault it is for, at the
channel and time it was put, and nothing on clean data or on what the hydraulics do."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from drilldiag.live.incremental import sensor_notes
from drilldiag.logs import columns
from drilldiag.logs.layout import SensorLayout
from drilldiag.logs.log import Log
from drilldiag.pipeline.reduced import plan
from drilldiag.pipeline.stream import StreamStep
from drilldiag.sensors import check_sensors, measure_noise, repaired, signals
from drilldiag.sensors.faults import DRIFT, DROPOUT, FROZEN, SPIKE, ZERO_FLOW, SensorCheck
from drilldiag.sensors.frozen import frozen_samples
from drilldiag.sensors.live import SensorStream
from drilldiag.sensors.roles import (
    droppable,
    localization_only,
    loses_position,
    mutes_detection,
    required,
    without,
)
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


@pytest.mark.parametrize(("standpipe_away", "flagged"), [(False, True), (True, False)])
def test_a_standpipe_that_went_and_came_back_within_the_window_did_not_stay_put(
    clean, standpipe_away, flagged
):
    """method.md, drift: the neighbours and p_p must stay put *all through* the comparison window. A
    0.5 bar step of p_a2 alone is a drift. Not when p_p had been 0.5 bar up until 15 s before the step
    and rises 0.5 bar with it (an incident 60 s after another's end): p_p's net change over the window
    is nil, its path is not."""
    frame = drifting(clean, "p_a2_bar", 400.0, 410.0, 3.0)
    if standpipe_away:
        away = (frame["time_s"] >= 340.0) & (frame["time_s"] < 385.0)
        frame.loc[away, "p_p_bar"] += 0.5
        frame = drifting(frame, "p_p_bar", 400.0, 410.0, 3.0)
    check, t = _check(frame)
    assert (("p_a2_bar", DRIFT) in _only(check, t)) == flagged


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


def test_the_live_rules_flag_every_fault_as_the_batch_rules_do(clean):
    """SensorStream (one sample at a time, causal) against check_sensors on one log with a fault of each
    kind: the same stretches, to the sample."""
    frame = frozen(clean, "p_c_bar", 320.0, 360.0)
    frame = constant(frame, "q_c_lpm", 370.0, 380.0, 0.0)
    frame = spiked(frame, "p_p_bar", [390.0], 20.0)
    frame = drifting(frame, "p_a2_bar", 400.0, 450.0, 0.6)
    frame = drifting(frame, "p_a2_bar", 500.0, 550.0, -0.6)
    frame = constant(frame, "p_a3_bar", 580.0, 585.0, np.nan)
    log = as_log(frame)
    noise = measure_noise(log, H0)
    live = SensorStream(noise, log.n_annulus, log.bit_pressure, MIN_FLOW, PERIOD)
    for sample in log.frame.to_dict("records"):
        live.push(sample)
    batch = check_sensors(log, noise, MIN_FLOW).faults(log.time_s)
    assert {(f.channel, f.kind) for f in batch} == {
        ("p_c_bar", FROZEN),
        ("q_c_lpm", ZERO_FLOW),
        ("p_p_bar", SPIKE),
        ("p_a2_bar", DRIFT),
        ("p_a3_bar", DROPOUT),
    } | {("q_c_lpm", FROZEN)}
    assert live.faults == batch


def _log_of(n: int) -> Log:
    frame = pd.DataFrame({c: np.zeros(n) for c in columns.canonical(4)})
    frame[columns.TIME] = np.arange(n, dtype=float)
    return Log(frame, "plan.csv", 4, 1.0, ((0, n),), np.zeros(n, dtype=bool))


def test_the_plan_picks_the_layout_the_faults_leave_and_covers_the_settle_after():
    """p_d faulty 10-30, p_a1 20-40, q_c 35-45: no_bit_pressure 10-20, surface 20-30, bit_pressure_only
    30-35 and, after q_c is back, nothing (q_c's own settle is the full layout's); p_d again 60-70, then
    the full layout's settle and re-reference 70-80 are the reduced layout's too."""
    n = 100
    log = _log_of(n)
    k = np.arange(n)
    masks = {
        ("p_d_bar", FROZEN): ((k >= 10) & (k < 30)) | ((k >= 60) & (k < 70)),
        ("p_a1_bar", DRIFT): (k >= 20) & (k < 40),
        ("q_c_lpm", FROZEN): (k >= 35) & (k < 45),
        ("p_p_bar", SPIKE): k == 5,  # repaired, never muting
    }
    state = np.full(n, "circulating", dtype=object)
    state[(k >= 10) & (k < 45) | (k >= 60) & (k < 70)] = "sensor_fault"
    state[(k >= 45) & (k < 50)] = state[(k >= 70) & (k < 75)] = "settling"
    state[(k >= 75) & (k < 80)] = "re_referencing"
    got = plan(log, SensorCheck(masks, n), state)
    rows = {layout.name: tuple(np.flatnonzero(m)) for layout, m in got.items()}
    assert rows == {
        "no_bit_pressure": (*range(10, 20), *range(60, 80)),
        "surface": tuple(range(20, 30)),
        "bit_pressure_only": tuple(range(30, 35)),
    }


def test_the_channel_roles():
    """q_p, q_bpp, u_c, p_p, p_c and q_c: every layout needs them; p_d and p_a1 a reduced layout drops;
    p_a2..p_a4 feed only the positions."""
    log = _log_of(3)
    assert required(log) == ("q_p_lpm", "q_bpp_lpm", "u_c_pct", "p_p_bar", "p_c_bar", "q_c_lpm")
    assert droppable(log) == ("p_d_bar", "p_a1_bar")
    assert localization_only(log) == ("p_a2_bar", "p_a3_bar", "p_a4_bar")
    full = log.layout
    assert without(full, ("p_d_bar",)) == SensorLayout(False, 4)
    assert without(full, ("p_a1_bar",)) == SensorLayout(True, 0)
    assert mutes_detection({("q_c_lpm", FROZEN)}, full) and not mutes_detection({("p_p_bar", SPIKE)}, full)
    assert loses_position({("p_a3_bar", DROPOUT)}, full) and not mutes_detection(
        {("p_a3_bar", DROPOUT)}, full
    )


def test_the_monitor_notes_a_fault_where_it_is_flagged_and_where_it_clears():
    def step(t: float, *flagged) -> StreamStep:
        return StreamStep(t, "circulating", 0.0, 0.0, False, "", 0, np.nan, {}, frozenset(flagged))

    zero = ("q_c_lpm", ZERO_FLOW)
    steps = [step(1399.9), step(1400.0, zero), step(1400.1, zero), step(1460.0)]
    assert sensor_notes(steps, frozenset()) == (
        "sensor fault q_c_lpm zero flow from 0:23:20 (not an incident)",
        "sensor fault q_c_lpm zero flow cleared at 0:24:20",
    )
    assert sensor_notes(steps[2:], frozenset({zero})) == (
        "sensor fault q_c_lpm zero flow cleared at 0:24:20",
    )


def test_a_mud_pulse_channel_blank_between_its_samples_is_no_dropout(clean):
    """p_a2 arriving every 10 s by mud pulse (blank between, by design: drilldiag.logs.pulsed): no fault,
    batch or live; a dropout of a channel logged at the full rate still is one."""
    frame = clean.copy()
    frame.loc[frame.index % 100 != 0, "p_a2_bar"] = np.nan
    frame = constant(frame, "p_a3_bar", 400.0, 405.0, np.nan)
    log = as_log(frame)
    assert log.pulsed == ("p_a2_bar",)
    noise = measure_noise(log, H0)
    check = check_sensors(log, noise, MIN_FLOW)
    assert _only(check, log.time_s) == (("p_a3_bar", DROPOUT),)
    live = SensorStream(noise, log.n_annulus, log.bit_pressure, MIN_FLOW, PERIOD)
    for sample in log.frame.to_dict("records"):
        live.push(sample)
    assert live.faults == check.faults(log.time_s)

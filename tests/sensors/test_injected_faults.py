"""Sensor faults injected into simulated logs (drilldiag.simulate): each is flagged with its channel and
kind, none is reported as an incident, real losses outside the faults are still found, and a loss during
a fault of p_d is found by the reduced layout without it.

Two simulated logs at 1500 L/min and 15 bar, the simulator's default sensor noise, calibrated on
0-600 s: one incident-free with seven faults, one with five losses around and inside three faults; the
first 1000 s of the second, with p_d frozen instead, calibrated on 0-400 s. The live sensor rules are
checked against the batch ones on the first."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag import Diagnoser, DiagnoserSettings, load_well
from drilldiag.live.rows import usable_samples
from drilldiag.sensors import check_sensors
from drilldiag.sensors.live import SensorStream
from drilldiag.simulate import simulate
from drilldiag.simulate.sensor_faults import (
    SEVEN_FAULTS,
    as_log,
    drifting,
    frozen,
    seven_faults,
    steady_scenario,
)

pytestmark = pytest.mark.slow

CALIBRATION = (0.0, 600.0)
FAULTS = SEVEN_FAULTS
#: Lost circulation (start, end, L/min) of the second log, and its faults.
LOSSES = ((700.0, 850.0, 300.0), (1050.0, 1200.0, 1000.0), (1400.0, 1550.0, 300.0), (1850.0, 2150.0, 600.0))
LOSSES += ((2500.0, 2650.0, 300.0),)
FROZEN_METER = ((950.0, 1250.0), (1700.0, 1900.0))
DRIFT_FROM_S = 2300.0


@pytest.fixture(scope="module")
def diagnoser():
    return Diagnoser(load_well(), DiagnoserSettings())


@pytest.fixture(scope="module")
def faulty_free_log():
    return as_log(seven_faults(simulate(steady_scenario(2400.0, seed=1)).frame))


@pytest.fixture(scope="module")
def faulty_free_calibration(diagnoser, faulty_free_log):
    return diagnoser.calibrate(faulty_free_log, CALIBRATION)


@pytest.fixture(scope="module")
def faulty_free(diagnoser, faulty_free_log, faulty_free_calibration):
    return diagnoser.run(faulty_free_log, faulty_free_calibration)


def test_every_injected_fault_is_flagged_with_its_channel_and_kind(faulty_free):
    found = faulty_free.sensor_faults
    for channel, kind, start, end in FAULTS:
        # Flagged within T_w = 60 s of its start (a drift must grow past its tolerance over one comparison
        # window; the p_p spike at 2000 s holds p_p "moving" for 10 s of it) and not before; listed
        # stretches end by the fault's end.
        hits = [
            f for f in found if (f.channel, f.kind) == (channel, kind) and start <= f.start_s < start + 60
        ]
        assert hits, (channel, kind, start, found)
        assert all(f.end_s < end + 0.1 for f in hits)


def test_nothing_is_flagged_outside_the_injected_faults(faulty_free):
    for f in faulty_free.sensor_faults:
        assert any(c == f.channel and a <= f.start_s and f.end_s < b + 0.1 for c, _, a, b in FAULTS), f


def test_no_sensor_fault_is_reported_as_an_incident(faulty_free):
    assert faulty_free.events == ()


def test_muted_time_counts_as_unmonitored_and_detection_resumes_after(faulty_free):
    t, state = faulty_free.time_s, faulty_free.rig_state
    assert np.all(state[(t > 710.0) & (t < 1299.0)] == "sensor_fault")
    assert not faulty_free.monitoring[(t > 710.0) & (t < 1299.0)].any()
    assert faulty_free.monitoring[(t > 1370.0) & (t < 1399.0)].all()  # 30 s settle + 30 s re-reference


@pytest.fixture(scope="module")
def losses_frame():
    return simulate(steady_scenario(2800.0, 1, LOSSES)).frame


@pytest.fixture(scope="module")
def losses_with_faults(diagnoser, losses_frame):
    frame = losses_frame
    for a, b in FROZEN_METER:
        frame = frozen(frame, "q_c_lpm", a, b)
    log = as_log(drifting(frame, "p_a2_bar", DRIFT_FROM_S, DRIFT_FROM_S + 400.0, 0.3))
    return diagnoser.run(log, diagnoser.calibrate(log, CALIBRATION))


def _losses_found(diagnosis, start: float, end: float):
    return [e for e in diagnosis.events if e.type == "lost_circulation" and start <= e.start_s < end]


def test_losses_before_and_after_a_frozen_meter_are_still_found(losses_with_faults):
    for start, _, size in (LOSSES[0], LOSSES[2]):
        (event,) = _losses_found(losses_with_faults, start, start + 30.0)
        assert event.magnitude == pytest.approx(size, rel=0.25)


def test_a_loss_during_a_frozen_meter_is_not_misread_and_one_going_on_after_it_is_found(losses_with_faults):
    d = losses_with_faults
    for a, b in FROZEN_METER:
        assert not [e for e in d.events if a <= e.start_s <= b], d.events
    # The 600 L/min loss began under the second frozen stretch (1700-1900 s) and lasts to 2150 s: found
    # once the meter is back, after the settle and re-reference (whose guard keeps the loss out of it).
    (event,) = _losses_found(d, 1900.0, 2150.0)
    assert event.magnitude == pytest.approx(600.0, rel=0.25)


def test_a_loss_during_an_annulus_drift_is_detected_without_a_position(losses_with_faults):
    d = losses_with_faults
    assert any(f.channel == "p_a2_bar" and f.kind == "drift" for f in d.sensor_faults)
    (event,) = _losses_found(d, LOSSES[4][0], LOSSES[4][0] + 30.0)
    assert event.position is None
    assert event.magnitude == pytest.approx(300.0, rel=0.25)


def test_a_fault_of_a_channel_every_layout_needs_mutes_and_the_notes_say_so(losses_with_faults):
    notes = [n for n in losses_with_faults.notes if n.startswith("sensor fault q_c_lpm frozen")]
    assert len(notes) == len(FROZEN_METER)
    assert all("no sensor layout does without q_c_lpm" in n and "detection was off" in n for n in notes)
    (drift,) = {n for n in losses_with_faults.notes if n.startswith("sensor fault p_a2_bar drift")}
    assert "without a position" in drift


#: p_d frozen over the first loss (700-850 s, 300 L/min) of the losses log.
FROZEN_BIT_PRESSURE = (650.0, 950.0)


@pytest.fixture(scope="module")
def loss_under_frozen_bit_pressure(diagnoser, losses_frame):
    frame = frozen(losses_frame[losses_frame["time_s"] < 1000.0], "p_d_bar", *FROZEN_BIT_PRESSURE)
    log = as_log(frame)
    return diagnoser.run(log, diagnoser.calibrate(log, (0.0, 400.0)))


def test_a_loss_during_a_bit_pressure_fault_is_found_by_the_layout_without_it(loss_under_frozen_bit_pressure):
    """The full layout is muted from the flag on; the no_bit_pressure layout (θ_db, θ_a, Δq̂, the four
    annulus segments), calibrated on the same interval, finds the loss, types it, places it and sizes it."""
    d = loss_under_frozen_bit_pressure
    (fault,) = d.sensor_faults
    assert (fault.channel, fault.kind) == ("p_d_bar", "frozen")
    assert FROZEN_BIT_PRESSURE[0] <= fault.start_s < FROZEN_BIT_PRESSURE[0] + 10.0
    start, end, size = LOSSES[0]
    (event,) = d.events
    assert event.type == "lost_circulation" and event.position == 1 and event.alternatives == ()
    assert start < event.start_s < start + 10.0 and event.end_s < end + 5.0
    assert event.magnitude == pytest.approx(size, rel=0.10)
    # Monitoring never stops: through the fault, and through the minute the full layout would have
    # spent settling and re-referencing after it.
    t = d.time_s
    assert d.monitoring[(t > 620.0) & (t < 1000.0)].all()
    (note,) = [n for n in d.notes if n.startswith("sensor fault p_d_bar frozen")]
    assert "reduced layout no_bit_pressure" in note


def test_the_live_sensor_rules_flag_what_the_batch_rules_flag(faulty_free_log, faulty_free_calibration):
    """Every row pushed (live monitoring leaves out the rows of a gap the reader splits the log at, as
    the p_a3 dropout here: the stream restarts there)."""
    cal = faulty_free_calibration
    batch = check_sensors(faulty_free_log, cal.sensor_noise, cal.rig.min_flow_lpm)
    live = SensorStream(cal.sensor_noise, 4, True, cal.rig.min_flow_lpm, faulty_free_log.sample_period_s)
    for sample in faulty_free_log.frame.to_dict("records"):
        live.push(sample)
    assert live.faults == batch.faults(faulty_free_log.time_s)


def test_the_live_diagnosis_mutes_a_faulty_meter(diagnoser, faulty_free_log, faulty_free_calibration):
    """DiagnosisStream over 1380-1480 s: the return-flow meter at zero from 1400 s mutes it (rig state
    sensor_fault) and is listed, as in the batch run."""
    stream = diagnoser.stream(faulty_free_calibration)
    steps = [stream.push(s) for s in usable_samples(faulty_free_log) if 1380.0 <= s["time_s"] < 1480.0]
    flagged = [s for s in steps if ("q_c_lpm", "zero_flow") in s.sensor_faults]
    assert flagged and all(s.rig_state == "sensor_fault" and not s.alarm for s in flagged)
    assert 1400.0 <= flagged[0].time_s < 1401.0 and flagged[-1].time_s < 1460.0
    assert ("q_c_lpm", "zero_flow") in {(f.channel, f.kind) for f in stream.sensor_faults}

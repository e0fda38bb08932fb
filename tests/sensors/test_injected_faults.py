"""Sensor faults injected into simulated logs (drilldiag.simulate): each is flagged with its channel and
kind, none is reported as an incident, and real losses outside the faults are still found.

Two simulated logs at 1500 L/min and 15 bar, the simulator's default sensor noise, calibrated on
0-600 s: one incident-free with seven faults, one with five losses around and inside three faults."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag import Diagnoser, DiagnoserSettings, load_well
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
def faulty_free(diagnoser, faulty_free_log):
    return diagnoser.run(faulty_free_log, diagnoser.calibrate(faulty_free_log, CALIBRATION))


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
def losses_with_faults(diagnoser):
    frame = simulate(steady_scenario(2800.0, 1, LOSSES)).frame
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

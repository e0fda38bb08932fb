"""Sensor faults injected into simulated logs (drilldiag.simulate): each is flagged with its channel and
kind, none is reported as an incident, and real losses outside the faults are still found.

Two simulated logs at 1500 L/min and 15 bar, the simulator's default sensor noise, calibrated on
0-600 s: one incident-free with seven faults, one with five losses around and inside three faults."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag import Diagnoser, DiagnoserSettings, load_well
from drilldiag.simulate import Incident, NoiseSettings, Scenario, simulate
from drilldiag.simulate.sensor_faults import as_log, constant, drifting, frozen, spiked

pytestmark = pytest.mark.slow

CALIBRATION = (0.0, 600.0)
#: (channel, kind, injected start, injected end) of the incident-free log's faults.
FAULTS = (
    ("q_c_lpm", "frozen", 700.0, 1300.0),  # the return-flow meter frozen for 10 min
    ("q_c_lpm", "zero_flow", 1400.0, 1460.0),  # ... reading 0 for 60 s
    ("p_p_bar", "frozen", 1550.0, 1700.0),
    ("p_c_bar", "frozen", 1800.0, 1950.0),
    ("p_p_bar", "spike", 650.0, 650.1),
    ("p_p_bar", "spike", 2000.0, 2000.1),
    ("p_a2_bar", "drift", 2050.0, 2300.0),  # 0.5 bar up over 100 s, held, then back
    ("p_a3_bar", "dropout", 2330.0, 2360.0),
)
#: Lost circulation (start, end, L/min) of the second log, and its faults.
LOSSES = ((700.0, 850.0, 300.0), (1050.0, 1200.0, 1000.0), (1400.0, 1550.0, 300.0), (1850.0, 2150.0, 600.0))
LOSSES += ((2500.0, 2650.0, 300.0),)
FROZEN_METER = ((950.0, 1250.0), (1700.0, 1900.0))
DRIFT_FROM_S = 2300.0


def _scenario(duration_s: float, losses=()) -> Scenario:
    return Scenario(
        duration_s=duration_s,
        pump_lpm=((0.0, 1500.0),),
        choke_setpoint_bar=((0.0, 15.0),),
        incidents=tuple(
            Incident("lost_circulation", start_s=a, end_s=b, magnitude=m, position=1, ramp_s=10.0)
            for a, b, m in losses
        ),
        noise=NoiseSettings(scale=1.0),
        seed=1,
    )


@pytest.fixture(scope="module")
def diagnoser():
    return Diagnoser(load_well(), DiagnoserSettings())


@pytest.fixture(scope="module")
def faulty_free_log():
    frame = simulate(_scenario(2400.0)).frame
    frame = frozen(frame, "q_c_lpm", 700.0, 1300.0)
    frame = constant(frame, "q_c_lpm", 1400.0, 1460.0, 0.0)
    frame = frozen(frame, "p_p_bar", 1550.0, 1700.0)
    frame = frozen(frame, "p_c_bar", 1800.0, 1950.0)
    frame = spiked(frame, "p_p_bar", [650.0, 2000.0], 20.0)
    frame = drifting(frame, "p_a2_bar", 2050.0, 2150.0, 0.3)
    frame = drifting(frame, "p_a2_bar", 2200.0, 2300.0, -0.3)
    return as_log(constant(frame, "p_a3_bar", 2330.0, 2360.0, np.nan))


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
    frame = simulate(_scenario(2800.0, LOSSES)).frame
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

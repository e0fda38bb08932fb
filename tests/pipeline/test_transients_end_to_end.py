"""Detection through operating transients end to end (issue 14): a short busy log of the simulator, a
loss that begins mid-way along a pump ramp, diagnosed in batch and streaming; and a washout begun there,
which the early verdict opens to the GLRTs in the ramp itself."""

from __future__ import annotations

import io
from dataclasses import replace

import numpy as np
import pytest
from stream_checks import assert_stream_equals_batch

from drilldiag import Diagnoser, load_well, read_log
from drilldiag.pipeline.account import monitored_fraction
from drilldiag.simulate import Incident, simulate
from drilldiag.simulate.busy import PUMP_STEP, BusyProfile, busy_schedule, with_incident

LOSS_LPM = 150.0


def _busy_with(kind: str, magnitude: float):
    """(log, onset s, diagnoser, calibration, diagnosis): pump steps every 60-120 s after a 300 s
    calibration; the incident (segment 2, 5 s onset ramp) from mid-way along the first pump step."""
    well = load_well()
    profile = BusyProfile(
        duration_s=700.0,
        calibration_s=300.0,
        hold_s=(60.0, 120.0),
        connections_per_hour=0.0,
        setpoint_share=0.0,
    )
    scenario, ops = busy_schedule(profile, seed=5)
    step = next(o for o in ops if o.kind == PUMP_STEP and o.end_s - o.start_s >= 10.0)
    onset = round(0.5 * (step.start_s + step.end_s), 1)
    incident = Incident(kind, onset, onset + 200.0, magnitude, position=2, ramp_s=5.0)
    scenario = replace(with_incident(scenario, incident), duration_s=min(700.0, onset + 200.0))
    buf = io.BytesIO()
    simulate(scenario, well).frame.to_parquet(buf, index=False)
    log = read_log(buf.getvalue(), well=well, name=f"busy_{kind}.parquet")
    diagnoser = Diagnoser(well)
    calibration = diagnoser.calibrate(log, (0.0, 300.0))
    return log, onset, diagnoser, calibration, diagnoser.run(log, calibration)


@pytest.fixture(scope="module")
def busy_loss():
    """(log, loss onset s, diagnoser, calibration, diagnosis): a 150 L/min loss (see _busy_with)."""
    return _busy_with("lost_circulation", LOSS_LPM)


def test_a_loss_begun_inside_a_pump_ramp_is_seen_within_30_s_and_typed(busy_loss):
    log, onset, _, _, diagnosis = busy_loss
    # The rig state at the onset is a transient: the GLRTs are off there, only the flow balance watches.
    assert diagnosis.rig_state[np.searchsorted(log.time_s, onset)] != "circulating"
    (event,) = diagnosis.events
    assert onset <= event.start_s <= onset + 30.0
    assert event.type == "lost_circulation"
    assert event.magnitude == pytest.approx(LOSS_LPM, rel=0.25)


def test_the_monitored_share_of_the_pumps_on_time_is_at_least_95_percent(busy_loss):
    _, _, _, _, diagnosis = busy_loss
    assert monitored_fraction(diagnosis.rig_state, diagnosis.monitoring) >= 0.95
    assert monitored_fraction(diagnosis.rig_state) < 0.8  # the GLRTs alone: blind in every transient


def test_the_stream_raises_the_same_alarms_through_the_transient(busy_loss):
    log, _, diagnoser, calibration, diagnosis = busy_loss
    assert_stream_equals_batch(diagnoser, calibration, log, diagnosis)


def test_a_washout_begun_inside_a_pump_ramp_is_seen_in_the_ramp_and_typed():
    """The early verdict watches the ramp once the observer adapts: the 100 L/min washout's event opens
    before the ramp's settling would have let a verdict window fill (the last stop's rule, 10 s after the
    ramp), typed a washout."""
    log, onset, _, _, diagnosis = _busy_with("washout", 100.0)
    assert diagnosis.rig_state[np.searchsorted(log.time_s, onset)] == "pump_ramp"
    settling = log.time_s[
        np.flatnonzero((log.time_s > onset) & (np.asarray(diagnosis.rig_state) == "settling"))[0]
    ]
    first = min((e for e in diagnosis.events if e.end_s >= onset), key=lambda e: e.start_s)
    assert first.type == "washout"
    assert onset <= first.start_s < settling + 10.0
    assert first.start_s - onset <= 20.0

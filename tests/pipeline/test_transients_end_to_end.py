"""Detection through operating transients end to end (issue 14): a short busy log of the simulator, a
loss that begins mid-way along a pump ramp, diagnosed in batch and streaming."""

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


@pytest.fixture(scope="module")
def busy_loss():
    """(log, loss onset s, diagnoser, calibration, diagnosis): pump steps every 60-120 s after a 300 s
    calibration; a 150 L/min loss from mid-way along the first pump step."""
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
    loss = Incident("lost_circulation", onset, onset + 200.0, LOSS_LPM, position=2, ramp_s=5.0)
    scenario = replace(with_incident(scenario, loss), duration_s=min(700.0, onset + 200.0))
    buf = io.BytesIO()
    simulate(scenario, well).frame.to_parquet(buf, index=False)
    log = read_log(buf.getvalue(), well=well, name="busy_loss.parquet")
    diagnoser = Diagnoser(well)
    calibration = diagnoser.calibrate(log, (0.0, 300.0))
    return log, onset, diagnoser, calibration, diagnoser.run(log, calibration)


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

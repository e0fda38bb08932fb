"""Connections end to end (issue 14): simulated logs with two connections (pumps off for 150 s), the
first incident-free, an influx or a loss during the second; batch and stream."""

from __future__ import annotations

import io

import pytest
from stream_checks import assert_stream_equals_batch

from drilldiag import Diagnoser, load_well, read_log
from drilldiag.simulate import Incident, simulate
from drilldiag.simulate.scenario import PlantSettings, Scenario

Q_LPM = 1300.0
#: Pump stops: ramp down in 20 s, off 150 s, back up in 40 s (the busy generator's connection).
STOPS_S = (320.0, 620.0)
ONSET_S = 700.0  # 60 s into the second stop


def _connection_log(incident: Incident):
    pump = [(0.0, Q_LPM)]
    for t in STOPS_S:
        pump += [(t, Q_LPM), (t + 20.0, 0.0), (t + 170.0, 0.0), (t + 210.0, Q_LPM)]
    pump.append((900.0, Q_LPM))
    scenario = Scenario(
        duration_s=900.0,
        pump_lpm=tuple(pump),
        choke_setpoint_bar=((0.0, 15.0), (900.0, 15.0)),
        plant=PlantSettings(temperature_swing_c=5.0),
        incidents=(incident,),
        seed=11,
        calibration_s=300.0,
        name=f"connection_{incident.type}",
    )
    well = load_well()
    buf = io.BytesIO()
    simulate(scenario, well).frame.to_parquet(buf, index=False)
    log = read_log(buf.getvalue(), well=well, name=f"{scenario.name}.parquet")
    diagnoser = Diagnoser(well)
    calibration = diagnoser.calibrate(log, (0.0, 300.0))
    return log, diagnoser, calibration, diagnoser.run(log, calibration)


@pytest.fixture(scope="module")
def influx():
    return _connection_log(Incident("gas_influx", ONSET_S, ONSET_S + 60.0, 60.0, None, 10.0))


@pytest.fixture(scope="module")
def loss():
    return _connection_log(Incident("lost_circulation", ONSET_S, ONSET_S + 60.0, 100.0, 2, 10.0))


@pytest.mark.parametrize(
    ("case", "kind", "size"), [("influx", "gas_influx", 60.0), ("loss", "lost_circulation", 100.0)]
)
def test_an_incident_during_a_connection_is_seen_within_15_s_typed_and_sized(case, kind, size, request):
    """The first connection (incident-free) raises nothing; the incident during the second is an event
    within 15 s of its onset (the 10 s ramp plus the 3 s window), of its type and of its size within 25 %
    (the influx is the gas rate at the injection point; the choke passes it as it expands)."""
    _, _, _, diagnosis = request.getfixturevalue(case)
    assert all(e.start_s >= ONSET_S for e in diagnosis.events)
    first = min(diagnosis.events, key=lambda e: e.start_s)
    assert first.start_s <= ONSET_S + 15.0
    assert first.type == kind
    assert first.magnitude == pytest.approx(size, rel=0.25)


def test_the_stream_raises_the_same_alarms_through_the_connections(loss):
    log, diagnoser, calibration, diagnosis = loss
    assert_stream_equals_batch(diagnoser, calibration, log, diagnosis)

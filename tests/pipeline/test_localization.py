"""Localization end to end (docs/method.md, "Localization at the size Θ_D gives"): on the flow-loop
simulator (Churchill friction, q^1.75-2, not the observer's model), a loss in the top segment and a
washout near the bit — the two ends issue 14 found unlocated — are placed in their segments, with a
position confidence of at least the reporting margin.

One 16-minute log at 1300 L/min and 15 bar: calibration 0-300 s, a 250 L/min loss in segment 4 at 1150 m
(330-570 s), a 120 L/min washout in segment 1 at 120 m from the bit (660-900 s).
"""

from __future__ import annotations

import io

import pytest

from drilldiag import Diagnoser, load_well, read_log
from drilldiag.pipeline.decision import LOCALIZATION_MARGIN_NATS
from drilldiag.simulate import Incident, Scenario, simulate

INCIDENTS = (
    Incident("lost_circulation", 330.0, 570.0, 250.0, position=4, ramp_s=30.0, distance_m=1150.0),
    Incident("washout", 660.0, 900.0, 120.0, position=1, ramp_s=30.0, distance_m=120.0),
)


@pytest.fixture(scope="module")
def events():
    well = load_well()
    scenario = Scenario(
        duration_s=960.0,
        pump_lpm=((0.0, 1300.0),),
        choke_setpoint_bar=((0.0, 15.0),),
        incidents=INCIDENTS,
        seed=14,
    )
    buffer = io.BytesIO()
    simulate(scenario, well).frame.to_parquet(buffer, index=False)
    log = read_log(buffer.getvalue(), well=well, name="ends.parquet")
    diagnoser = Diagnoser(well)
    return diagnoser.run(log, diagnoser.calibrate(log, (0.0, 300.0))).events


@pytest.mark.slow
@pytest.mark.parametrize("incident", INCIDENTS, ids=lambda i: i.type)
def test_an_incident_at_either_end_of_the_annulus_is_placed(events, incident):
    (event,) = [e for e in events if incident.start_s <= e.start_s <= incident.end_s]
    assert event.type == incident.type
    assert event.position == incident.position
    assert event.position_margin_nats >= LOCALIZATION_MARGIN_NATS
    assert event.to_dict()["position_margin_nats"] == event.position_margin_nats

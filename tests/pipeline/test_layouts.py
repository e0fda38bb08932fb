"""Reduced sensor layouts end to end on the shared model-(2) loss log: the observer's group estimates
against the log's known friction, detection, typing and size of the loss per layout (PWD by mud pulse
too), null positions without segments, batch equal to stream, and the layout recorded in the JSON."""

from __future__ import annotations

import io

import numpy as np
import pytest

from drilldiag.errors import CalibrationError
from drilldiag.estimation.observer import AdaptiveObserver
from drilldiag.evaluation.layouts import RigLayout
from drilldiag.hydraulics.model import nominal_theta
from drilldiag.logs.layout import SensorLayout, keep_first_sensors
from drilldiag.logs.reader import read_log
from drilldiag.pipeline.diagnoser import Diagnoser
from drilldiag.pipeline.report import diagnosis_json

LAYOUTS = {
    "no_bit_pressure": SensorLayout(bit_pressure=False, n_annulus=4),
    "pwd": SensorLayout(bit_pressure=False, n_annulus=1),
    "surface": SensorLayout(bit_pressure=False, n_annulus=0),
}


def _reduced(well, log, name):
    layout = LAYOUTS[name]
    return keep_first_sensors(well, layout.n_annulus), log.reduced(layout)


@pytest.fixture(scope="module")
def runs(well, loss_log, loss_case):
    _, _, settings = loss_case
    out = {}
    for name in LAYOUTS:
        rig_well, log = _reduced(well, loss_log, name)
        diagnoser = Diagnoser(rig_well, settings)
        calibration = diagnoser.calibrate(log, (0.0, 600.0))
        out[name] = (rig_well, log, diagnoser, calibration, diagnoser.run(log, calibration))
    return out


@pytest.mark.parametrize(
    ("name", "group", "parts"), [("no_bit_pressure", "theta_db", "db"), ("surface", "theta_dba", "dba")]
)
def test_a_group_estimate_is_the_sum_of_its_parts_friction(well, loss_log, name, group, parts):
    """The log is simulated with the nominal friction: the group converges to Σ θ_j (bar at 1000 L/min)."""
    rig_well, log = _reduced(well, loss_log, name)
    frame = AdaptiveObserver(rig_well, layout=log.layout).run(log).frame
    theta = nominal_theta(well)
    expected = sum({"d": theta.d, "b": theta.b, "a": theta.a}[p] for p in parts)
    steady = frame[(frame.time_s > 100) & (frame.time_s < 600)][group]
    assert steady.mean() == pytest.approx(expected, rel=0.02)
    # The members read κ θ⁰_j: in the rig well's physics split, whatever the data say of it.
    split = nominal_theta(rig_well)
    share_d = split.d / sum({"d": split.d, "b": split.b, "a": split.a}[p] for p in parts)
    after = frame.time_s > 100
    np.testing.assert_allclose(frame["theta_d"][after] / frame[group][after], share_d, rtol=1e-9)


@pytest.mark.parametrize("name", list(LAYOUTS))
def test_the_loss_is_detected_typed_and_sized_in_every_layout(runs, loss_case, name):
    start, size, _ = loss_case
    *_, diagnosis = runs[name]
    losses = [e for e in diagnosis.events if e.type == "lost_circulation"]
    assert len(losses) == 1
    (loss,) = losses
    assert start - 5 <= loss.start_s <= start + 30
    assert loss.magnitude == pytest.approx(size, rel=0.1)
    assert loss.alternatives == ()  # a loss is told apart in every layout
    if not LAYOUTS[name].has_positions:
        assert all(e.position is None for e in diagnosis.events)
        assert not np.any(diagnosis.position)


@pytest.mark.parametrize("name", ["pwd", "surface"])
def test_batch_equals_stream_in_a_reduced_layout(runs, name):
    _, log, diagnoser, calibration, diagnosis = runs[name]
    stream = diagnoser.stream(calibration)
    frame = log.frame
    k0 = int(np.searchsorted(log.time_s, 690.0))
    steps = [stream.push(row) for row in frame.to_dict("records")]
    alarms = np.array([s.alarm for s in steps])
    np.testing.assert_array_equal(alarms[k0:], diagnosis.alarm[k0:])
    assert [e.to_dict() for e in stream.events] == [e.to_dict() for e in diagnosis.events]


def test_the_json_records_the_layout(runs):
    _, log, _, calibration, diagnosis = runs["pwd"]
    layout = diagnosis_json(diagnosis, calibration, log)["settings"]["sensor_layout"]
    assert layout == {
        "name": "pwd",
        "bit_pressure": False,
        "n_annulus": 1,
        "detection_channels": ["theta_db", "theta_a", "dq_hat"],
        "positions": False,
    }


def test_a_calibration_diagnoses_only_its_own_layout(runs, loss_log):
    _, _, diagnoser, calibration, _ = runs["no_bit_pressure"]
    with pytest.raises(
        CalibrationError, match=r"sensor layout is full .* calibration was made on no_bit_pressure"
    ):
        diagnoser.run(loss_log, calibration)


def test_a_loss_is_detected_with_pwd_by_mud_pulse(runs, well, loss_log, loss_case):
    """p_a1 every 10 s, blank between: the held friction groups it would feed are one sample repeated a
    hundred times, which the GLRTs (independent samples) cannot read; detection runs on the channels
    sampled at the log's rate, so the loss is found as at 10 Hz, no sensor fault mutes it, and the
    events are exactly the surface layout's."""
    start, size, settings = loss_case
    rig = RigLayout("pwd_mud_pulse_10s", bit_pressure=False, n_annulus=1, pulse_s=10.0)
    buffer = io.BytesIO()
    rig.table(loss_log.frame, well.n_annulus).to_parquet(buffer, index=False)
    rig_well = rig.well(well)
    log = read_log(buffer.getvalue(), well=rig_well, name="mud_pulse.parquet")
    assert log.pulsed == ("p_a1_bar",)
    diagnoser = Diagnoser(rig_well, settings)
    calibration = diagnoser.calibrate(log, (0.0, 600.0))
    assert calibration.sensor_layout.detection_channels == ("theta_dba", "dq_hat")
    diagnosis = diagnoser.run(log, calibration)
    assert diagnosis.sensor_faults == ()
    (loss,) = [e for e in diagnosis.events if e.type == "lost_circulation"]
    assert start - 5 <= loss.start_s <= start + 30
    assert loss.magnitude == pytest.approx(size, rel=0.1)
    assert loss.position is None
    assert [e.to_dict() for e in diagnosis.events] == [e.to_dict() for e in runs["surface"][-1].events]


def _mud_pulse_case(kind: str, size: float):
    """A layouts-spec incident log (60 s incident after 240 s of calibration), with PWD every 10 s."""
    from drilldiag.evaluation.scenarios import all_runs
    from drilldiag.evaluation.spec import load_spec
    from drilldiag.evaluation.trial import scenario_for
    from drilldiag.simulate import simulate
    from drilldiag.well import load_well

    well = load_well()
    spec = load_spec("drilldiag/evaluation/specs/layouts.toml")
    (run,) = [
        r
        for r in all_runs(spec)
        if r["incident"] and r["incident"]["type"] == kind and r["incident"]["magnitude"] == size
    ]
    simulated = simulate(scenario_for(run), well=well)
    rig = RigLayout("pwd_mud_pulse_10s", bit_pressure=False, n_annulus=1, pulse_s=10.0)
    buffer = io.BytesIO()
    rig.table(simulated.frame, well.n_annulus).to_parquet(buffer, index=False)
    rig_well = rig.well(well)
    log = read_log(buffer.getvalue(), well=rig_well, name=f"{kind}.parquet")
    diagnoser = Diagnoser(rig_well)
    calibration = diagnoser.calibrate(log, tuple(run["calibration"]))
    return log, diagnoser, calibration, diagnoser.run(log, calibration)


@pytest.mark.parametrize(("kind", "size"), [("bit_plugging", 0.05), ("pack_off", 0.5)])
def test_mud_pulse_arrivals_tell_a_plugging_from_a_pack_off(kind, size):
    """The surface layout leaves each the other's alternative; p_a1 on its arrivals excludes the one
    whose pressure at the bit disagrees (a 5 % plugging, read as a 0.7 bar pack-off, leaves p_a1 as it
    was; a 0.5 bar pack-off raises it by 0.5 bar, 12 σ). Batch equals stream on the plugging (the
    stream's per-sample loop is the slow part; one case checks it)."""
    log, diagnoser, calibration, diagnosis = _mud_pulse_case(kind, size)
    assert calibration.arrivals is not None and calibration.arrivals.n_arrivals >= 15
    (event,) = [e for e in diagnosis.events if e.type in ("bit_plugging", "pack_off")]
    assert event.type == kind
    assert event.alternatives == ()
    assert event.magnitude == pytest.approx(size, rel=0.1)
    if kind != "bit_plugging":
        return
    stream = diagnoser.stream(calibration)
    steps = [stream.push(row) for row in log.frame.to_dict("records")]
    np.testing.assert_array_equal([s.incident for s in steps], diagnosis.isolated_type)
    np.testing.assert_array_equal([s.alarm for s in steps], diagnosis.alarm)
    # An event's median of per-sample magnitudes can differ in its last bits between the two (measured
    # on a pack-off of this spec without the arrival model too); everything else is equal.
    for s, b in zip(stream.events, diagnosis.events, strict=True):
        assert s.to_dict() | {"magnitude": 0} == b.to_dict() | {"magnitude": 0}
        assert s.magnitude == pytest.approx(b.magnitude, rel=1e-12)

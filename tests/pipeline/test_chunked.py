"""A batch run chunk by chunk (drilldiag.pipeline.chunked) gives the whole-log run's diagnosis bit for
bit, with chunk borders inside an alarm, a pump ramp and a gap of the log; and what it keeps of the
residual and whitened traces (front_end.KeptRows) is read only where a decision reads it."""

from dataclasses import replace

import numpy as np
import pytest
from model2 import Noise, Operation, simulate_model2

from drilldiag.errors import DrilldiagError
from drilldiag.friction_laws import physics_friction_model
from drilldiag.hydraulics.model import nominal_theta
from drilldiag.logs import columns
from drilldiag.masks import true_runs
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.diagnoser import Diagnoser
from drilldiag.pipeline.front_end import KeptRows
from drilldiag.pipeline.settings import DiagnoserSettings

SETTINGS = DiagnoserSettings(window_localization=200)
#: A few hundred rows: shorter than N_I = 200 plus the decisions' tail, so that the history carried
#: over spans several chunks.
CHUNK = 300
GAP_S = (880.0, 915.0)  # a gap of the log (no row of any channel), as the reader splits a long one


def _pump(t: float) -> float:
    # A ramp down from 1200 to 900 L/min in 30 s, after the loss has been found.
    return 1200.0 - 300.0 * min(max((t - 1000.0) / 30.0, 0.0), 1.0)


def _loss(t: float) -> float:
    return 0.0 if t < 700.0 else min(1.0, (t - 700.0) / 20.0) * 150.0


@pytest.fixture(scope="module")
def busy(well):
    op = Operation(pump_lpm=_pump, choke_setpoint_bar=lambda t: 15.0, loss_lpm=_loss)
    log = simulate_model2(
        well, physics_friction_model(well), nominal_theta(well), op, 1200.0, noise=Noise(0.03, 3.0), seed=3
    )
    t = log.time_s
    gap = (t >= GAP_S[0]) & (t < GAP_S[1])
    frame = log.frame.copy()
    frame.loc[gap, [c for c in frame.columns if c != columns.TIME]] = np.nan
    log = replace(log, frame=frame, segments=tuple(true_runs(~gap)))
    diagnoser = Diagnoser(well, SETTINGS)
    return diagnoser, log, diagnoser.calibrate(log, (0.0, 600.0))


def _assert_same(a, b):
    assert a.events == b.events
    assert a.estimates.equals(b.estimates)
    assert list(a.statistics.columns) == list(b.statistics.columns)
    for name in a.statistics.columns:
        assert np.array_equal(a.statistics[name].to_numpy(), b.statistics[name].to_numpy(), equal_nan=True)
    for name in ("time_s", "alarm", "position", "monitoring"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(np.asarray(a.isolated_type), np.asarray(b.isolated_type))
    assert np.array_equal(np.asarray(a.rig_state), np.asarray(b.rig_state))
    assert (a.thresholds, a.notes, a.warnings, a.sensor_faults) == (
        b.thresholds,
        b.notes,
        b.warnings,
        b.sensor_faults,
    )


def test_chunks_of_a_few_hundred_rows_give_the_whole_log_run_bit_for_bit(busy, well):
    _, log, calibration = busy
    whole = Diagnoser(well, SETTINGS, chunk_rows=len(log)).run(log, calibration)
    chunked = Diagnoser(well, SETTINGS, chunk_rows=CHUNK).run(log, calibration)
    _assert_same(chunked, whole)

    # The borders fall where the carried state matters: inside an alarm, a ramp and the gap.
    borders = np.arange(CHUNK, len(log), CHUNK)
    state = np.asarray(whole.rig_state)
    missing = np.isnan(whole.estimates["theta_d"].to_numpy())
    assert any(e.type == "lost_circulation" for e in whole.events)
    assert np.any(whole.alarm[borders - 1] & whole.alarm[borders])
    assert np.any((state[borders - 1] == rigstate.PUMP_RAMP) & (state[borders] == rigstate.PUMP_RAMP))
    assert np.any(missing[borders - 1] & missing[borders])
    # ... and the localization GLRT was computed across a border (its N_I - 1 rows of history).
    g_loc = whole.statistics["g_loc_t"].to_numpy()
    assert np.any(np.isfinite(g_loc[borders - 1]) & np.isfinite(g_loc[borders]))


def test_runs_sharing_one_front_end_give_their_own_numbers_in_chunks(busy, well):
    diagnoser, log, _ = busy
    # Two detection windows: two alarm sets, one localization trace over their union.
    shared = diagnoser.calibrate_windows(log, (0.0, 600.0), (60, SETTINGS.window_detection))
    pairs = [(cal, cal.settings) for cal in shared]
    whole = Diagnoser(well, SETTINGS, chunk_rows=len(log)).run_many(log, pairs)
    chunked = Diagnoser(well, SETTINGS, chunk_rows=CHUNK + 7).run_many(log, pairs)
    assert not np.array_equal(whole[0].alarm, whole[1].alarm)
    for a, b in zip(chunked, whole, strict=True):
        _assert_same(a, b)


def test_kept_rows_are_read_inside_a_kept_stretch_only():
    rows = np.arange(20.0).reshape(10, 2)
    kept = KeptRows((2, 7), (rows[2:5], rows[7:9]), (10, 2))
    assert np.array_equal(kept[3:5], rows[3:5])
    assert np.array_equal(kept[7:9], rows[7:9])
    assert kept[4:4].shape == (0, 2)
    with pytest.raises(IndexError, match=r"rows 4\.\.7 of the trace were not kept"):
        kept[4:8]
    with pytest.raises(IndexError, match=r"rows 0\.\.1 "):
        kept[0:2]
    with pytest.raises(TypeError, match="slices of rows"):
        kept[3]


def test_a_chunk_size_that_is_not_a_positive_number_of_rows_is_named(busy, well):
    _, log, calibration = busy
    with pytest.raises(DrilldiagError, match="chunk_rows must be a positive integer, got 0"):
        Diagnoser(well, SETTINGS, chunk_rows=0).run(log, calibration)

"""The batch run's progress hook (drilldiag.pipeline.progress): what it reports, and that it changes no
number of the diagnosis."""

import numpy as np
import pandas as pd

from drilldiag.pipeline import statistics
from drilldiag.pipeline.progress import DONE, STAGE_SHARES

#: Rows between reports in this test: the shared log (8,200 rows) then reports from inside the GLRTs.
ROWS = 1000


def test_a_run_reports_rising_fractions_up_to_one_and_the_same_diagnosis(
    calibrated, loss_log, diagnosis, monkeypatch
):
    monkeypatch.setattr(statistics, "ROWS_PER_REPORT", ROWS)
    diagnoser, calibration = calibrated
    told: list[tuple[float, str]] = []
    reported = diagnoser.run(loss_log, calibration, progress=lambda f, stage: told.append((f, stage)))

    fractions = np.array([f for f, _ in told])
    assert np.all(np.diff(fractions) >= 0.0)
    assert fractions[0] <= STAGE_SHARES[0][1] and told[-1] == (1.0, DONE)
    stages = [stage for _, stage in told]
    names = [name for name, _ in STAGE_SHARES]
    assert sorted(set(stages) - {DONE}, key=names.index) == names  # every stage, in its order
    # The detection t-GLRT reads every row: one report per ROWS rows of the log, inside its share.
    assert stages.count("detection GLRTs") >= len(loss_log) // ROWS
    inside = [f for f, stage in told if stage == "detection GLRTs"]
    assert len(set(inside)) >= len(loss_log) // ROWS

    # Cut into pieces, each with its window's history, the GLRTs give the very same numbers.
    pd.testing.assert_frame_equal(reported.statistics, diagnosis.statistics)
    pd.testing.assert_frame_equal(reported.estimates, diagnosis.estimates)
    assert reported.events == diagnosis.events
    np.testing.assert_array_equal(reported.alarm, diagnosis.alarm)
    np.testing.assert_array_equal(reported.position, diagnosis.position)

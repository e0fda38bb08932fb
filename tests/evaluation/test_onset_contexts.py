"""The evaluation's delay-by-onset-context table and report section (issue 14), on known outcomes."""

from __future__ import annotations

import pandas as pd
import pytest

from drilldiag.evaluation.aggregate import context_delay_table
from drilldiag.evaluation.report import _onset_contexts


def _row(context, magnitude, detected, delay, typed):
    row = {"variant": "t/likelihood", "type": "lost_circulation", "magnitude": magnitude}
    row.update(detected=detected, delay_s=delay, type_correct=typed)
    return row if context is None else {**row, "onset_context": context}


def test_context_delays_compare_each_context_with_the_same_incidents_in_steady_operation():
    transient = pd.DataFrame(
        [
            _row("ramp_up", 100.0, True, 5.0, True),
            _row("ramp_up", 100.0, False, None, False),
            _row("restart", 100.0, True, 9.0, False),
        ]
    )
    steady = pd.DataFrame(
        [
            _row(None, 100.0, True, 3.0, True),
            _row(None, 100.0, True, 4.0, True),
            _row(None, 50.0, True, 30.0, True),
        ]
    )
    table = context_delay_table(transient, steady).set_index("onset_context")
    assert table.loc["ramp_up", "logs"] == 2 and table.loc["ramp_up", "detected"] == 0.5
    assert table.loc["ramp_up", "median_delay_s"] == 5.0 and table.loc["ramp_up", "typed"] == 1.0
    assert table.loc["restart", "typed"] == 0.0
    # steady: only the magnitude that the transient logs have (the 50 L/min log is left out).
    assert table.loc["steady", "logs"] == 2
    assert table.loc["steady", "median_delay_s"] == pytest.approx(3.5)
    assert table.loc["steady", "max_delay_s"] == 4.0
    lines = _onset_contexts({"context_delays": table.reset_index()}, None)
    assert lines[0] == "## Detection delay by onset context"
    assert _onset_contexts({}, None) == []

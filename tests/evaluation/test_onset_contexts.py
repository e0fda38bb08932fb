"""The evaluation's delay-by-onset-context and blind-time tables and report sections (issue 14), on known
outcomes."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest

from drilldiag.evaluation.aggregate import blind_time_table, context_delay_table
from drilldiag.evaluation.records import FullRun
from drilldiag.evaluation.report import _blind_time, _Images, _onset_contexts


def _row(context, magnitude, detected, delay, typed):
    row = {"variant": "t/likelihood", "type": "lost_circulation", "magnitude": magnitude}
    row.update(detected=detected, delay_s=delay, type_correct=typed)
    return row if context is None else {**row, "onset_context": context}


def test_context_delays_compare_each_context_with_the_same_incidents_in_steady_operation(tmp_path):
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
    images = _Images(tmp_path, Path("img"), [])
    lines = _onset_contexts({"context_delays": table.reset_index()}, images)
    assert lines[0] == "## Detection delay by onset context"
    assert [p.name for p in images.written] == ["eval_context_delays_t_likelihood.png"]
    assert _onset_contexts({}, images) == []


def _trial(kind: str, monitored: float | None, circulating: float, context: str | None = None, changes=0):
    run = {"kind": kind, "pump_changes": [{}] * changes, "choke_changes": [], "onset_context": context}
    full = SimpleNamespace(run=FullRun.parse("t/likelihood"), monitored=monitored, circulating=circulating)
    return SimpleNamespace(run=run, result=SimpleNamespace(runs=[full]))


def test_blind_time_is_the_mean_unmonitored_share_per_operating_profile(tmp_path):
    trials = [
        _trial("h0", 0.96, 0.80, changes=3),
        _trial("h0", 0.98, 0.90, changes=3),
        _trial("transient", 0.90, 0.70, context="ramp_up"),
        _trial("incident", 1.0, 1.0),
        _trial("incident", None, 1.0),  # a result file written before the shares: left out
    ]
    table = blind_time_table(trials).set_index("profile")
    assert table.loc["incident-free, 3 changes", "logs"] == 2
    assert table.loc["incident-free, 3 changes", "blind_share"] == pytest.approx(0.03)
    assert table.loc["incident-free, 3 changes", "glrt_blind_share"] == pytest.approx(0.15)
    assert table.loc["onset ramp_up", "blind_share"] == pytest.approx(0.1)
    assert table.loc["incident, steady", "logs"] == 1
    images = _Images(tmp_path, Path("img"), [])
    lines = _blind_time({"blind_time": table.reset_index()}, images)
    assert lines[0] == "## Blind time per operating profile"
    assert [p.name for p in images.written] == ["eval_blind_time_t_likelihood.png"]
    assert blind_time_table([_trial("incident", None, 1.0)]).empty and _blind_time({}, images) == []

"""--calibration auto: the first stretch of steady circulation long enough to calibrate, its first 10
minutes (drilldiag/pipeline/auto_interval.py states the rule)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from drilldiag import DiagnoserSettings, cli, read_log
from drilldiag.errors import CalibrationError
from drilldiag.logs import columns
from drilldiag.pipeline.auto_interval import choose_calibration_interval

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"
SETTLE_AND_REFERENCE_S = 60.0  # method.md: 30 s settling + 30 s re-referencing after a pump change


def test_a_log_that_starts_circulating_calibrates_after_its_first_settling():
    """The bundled washout log circulates at 1300 L/min from its first row: steady from 60 s."""
    chosen = choose_calibration_interval(read_log(SAMPLES / "washout.csv"), DiagnoserSettings())
    assert (chosen.start_s, chosen.end_s) == pytest.approx(
        (SETTLE_AND_REFERENCE_S, SETTLE_AND_REFERENCE_S + 600)
    )
    assert "first 600 s of steady circulation" in chosen.reason


def _pumps_off_then_on(log_frame, tmp_log, off_s: float, ramp_s: float, total_s: float):
    frame = log_frame(n=int(total_s * 10), period_s=0.1)
    t = frame[columns.TIME].to_numpy()
    q = np.clip((t - off_s) / ramp_s, 0.0, 1.0) * 1200.0
    frame[columns.PUMP_FLOW] = q
    frame[columns.CHOKE_FLOW] = q
    return read_log(tmp_log(frame))


def test_a_pump_start_is_waited_out(log_frame, tmp_log):
    log = _pumps_off_then_on(log_frame, tmp_log, off_s=100.0, ramp_s=30.0, total_s=1000.0)
    chosen = choose_calibration_interval(log, DiagnoserSettings())
    ramp_end = 130.0
    assert ramp_end + SETTLE_AND_REFERENCE_S <= chosen.start_s <= ramp_end + SETTLE_AND_REFERENCE_S + 5.0
    assert chosen.end_s == pytest.approx(chosen.start_s + 600.0)


def test_a_steady_stretch_shorter_than_ten_minutes_is_taken_whole(log_frame, tmp_log):
    log = _pumps_off_then_on(log_frame, tmp_log, off_s=100.0, ramp_s=30.0, total_s=500.0)
    chosen = choose_calibration_interval(log, DiagnoserSettings())
    assert chosen.end_s == pytest.approx(500.0)  # to the end of the log (one period past its last row)


def test_too_short_a_stretch_is_a_plain_error(log_frame, tmp_log):
    """1200 samples (120 s at 10 Hz) at least: 100 s of steady circulation is not enough."""
    log = _pumps_off_then_on(log_frame, tmp_log, off_s=100.0, ramp_s=30.0, total_s=290.0)
    with pytest.raises(
        CalibrationError, match=r"no stretch of steady circulation is long enough .*1200 samples"
    ):
        choose_calibration_interval(log, DiagnoserSettings())


def test_the_cli_says_which_interval_it_chose(tmp_path, capsys):
    out = tmp_path / "out.json"
    code = cli.main(
        ["diagnose", str(SAMPLES / "pump_stop_restart.csv"), "--calibration", "auto", "--json", str(out)]
    )
    assert code == 0
    err = capsys.readouterr().err
    assert "note: calibration interval 60:660 s, the first 600 s of steady circulation" in err
    payload = json.loads(out.read_text())
    assert payload["settings"]["calibration"] == [60.0, 660.0]
    assert payload["settings"]["calibration_chosen"].startswith("auto: the first 600 s")
    assert payload["events"] == []


def test_a_malformed_interval_mentions_auto(capsys):
    assert cli.main(["diagnose", "x.csv", "--calibration", "soon"]) == 2
    assert "START:END in seconds (e.g. 0:600) or auto" in capsys.readouterr().err

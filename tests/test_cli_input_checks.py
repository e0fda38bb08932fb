"""Careless input caught before any work: an output path into a missing folder or onto a folder, a window
longer than the calibration data or than the exact GLRT can afford, a well in the wrong units."""

from __future__ import annotations

import pytest

from drilldiag import Diagnoser, DiagnoserSettings, cli, load_well, read_log
from drilldiag.errors import CalibrationError, ConfigError


def _error(capsys, argv) -> str:
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


def test_json_into_a_missing_folder_is_refused_before_the_log_is_read(tmp_path, capsys):
    err = _error(capsys, ["diagnose", "no-such-log.csv", "--calibration", "0:600", "--json", "gone/out.json"])
    assert "error: --json gone/out.json: the folder gone does not exist" in err


def test_json_onto_a_folder_is_refused(tmp_path, capsys):
    err = _error(capsys, ["diagnose", "no-such-log.csv", "--calibration", "0:600", "--json", str(tmp_path)])
    assert f"error: --json {tmp_path}: is a folder" in err


def test_simulate_into_a_missing_folder_is_refused_before_simulating(tmp_path, capsys):
    err = _error(capsys, ["simulate", "no-such-scenario.toml", "-o", str(tmp_path / "x" / "log.csv")])
    assert "the folder" in err and "does not exist" in err


def test_a_window_beyond_what_the_exact_glrt_affords_is_a_setting_error(capsys):
    """2000 samples at most (docs: N(N+1)/2 window terms per sample)."""
    err = _error(capsys, ["diagnose", "x.csv", "--calibration", "0:600", "--window-detection", "100000"])
    assert "setting 'window_detection' must be a whole number of samples from 2 to 2000, got 100000" in err
    assert DiagnoserSettings(window_detection=2000).window_detection == 2000
    with pytest.raises(ConfigError):
        DiagnoserSettings(window_localization=2001)


def test_a_window_longer_than_the_calibration_interval_is_refused_up_front(tmp_log):
    log = read_log(tmp_log(n=400, period_s=0.1))  # 40 s of log
    diagnoser = Diagnoser(load_well(), DiagnoserSettings(window_detection=150, window_localization=200))
    with pytest.raises(
        CalibrationError, match=r"setting 'window_localization' = 200 samples \(20 s\) is longer "
    ):
        diagnoser.calibrate(log, (0.0, 15.0))  # 151 rows: N_D = 150 fits, N_I = 200 does not

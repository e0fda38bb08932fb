"""Implausible inputs of issue 16 that the reader's range checks cannot see, caught with an error or a
`warning:` that names file and column: units against the physics, a calibration interval that is not one
steady condition, a time axis that overflows, windows longer than the log, a time column in ms.

(Already covered elsewhere, one test each: wrapped and cut-off LAS in tests/logs/test_log_las_time.py,
a truncated CSV in tests/logs/test_log_validation.py, --json into a missing folder or onto a folder and
windows beyond the exact GLRT in tests/test_cli_input_checks.py, a well in mm in tests/test_well.py.)"""

from __future__ import annotations

import pytest

from drilldiag import Diagnoser, DiagnoserSettings, cli, load_well, read_log
from drilldiag.errors import CalibrationError
from drilldiag.logs import columns
from drilldiag.pipeline.plausibility import BAR_PER_PSI, LPM_PER_GPM, expected_over_choke_bar

N = 7000  # 700 s at 10 Hz


def _error(capsys, argv) -> str:
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


def _physical_frame(log_frame):
    """A canonical frame whose pressures are what the bundled loop's physics gives at 1200 L/min."""
    frame = log_frame(n=N, seed=5)
    p_c = frame[columns.CHOKE_PRESSURE]
    for column, bar in expected_over_choke_bar(load_well(), 1200.0).items():
        frame[column] = p_c + bar + (frame[column] - frame[column].mean())  # keep the noise
    return frame


def _calibrate(tmp_log, frame):
    log = read_log(tmp_log(frame))
    return Diagnoser(load_well(), DiagnoserSettings()).calibrate(log, (0.0, 600.0))


def test_a_pump_flow_in_gpm_declared_as_lpm_is_refused_by_the_flow_balance(tmp_log, log_frame):
    frame = _physical_frame(log_frame)
    frame[columns.PUMP_FLOW] = frame[columns.PUMP_FLOW] / LPM_PER_GPM  # the stroke counter's gpm
    with pytest.raises(CalibrationError, match=r"log.csv: .*q_c_lpm is 3.7\d times the pumped flow") as err:
        _calibrate(tmp_log, frame)
    assert "column q_p_lpm looks like US gal/min" in str(err.value)


def test_pressures_in_psi_taken_for_bar_are_refused_by_the_hydrostatics_and_friction(tmp_log, log_frame):
    frame = _physical_frame(log_frame)
    for column in columns.pressures(4):
        frame[column] = frame[column] / BAR_PER_PSI  # all below 1035, so the reader's range check passes
    assert frame[columns.PUMP_PRESSURE].max() < 1035.0
    with pytest.raises(CalibrationError, match=r"log.csv: .*column p_a1_bar reads .* psi taken for bar"):
        _calibrate(tmp_log, frame)


def test_the_same_log_in_bar_passes_the_unit_checks(tmp_log, log_frame):
    from drilldiag.pipeline.plausibility import check_units_against_physics

    log = read_log(tmp_log(_physical_frame(log_frame)))
    check_units_against_physics(load_well(), log, (0.0, 600.0), 150.0)  # no error


def test_a_last_time_stamp_of_1e308_is_an_error_naming_the_file(tmp_log, log_frame, capsys):
    frame = log_frame(n=300)
    frame.loc[len(frame) - 1, columns.TIME] = 1e308
    err = _error(capsys, ["diagnose", str(tmp_log(frame, name="wild.csv")), "--calibration", "0:20"])
    assert "wild.csv: sampling is too irregular" in err and "1e+308" in err


def test_a_window_longer_than_the_log_is_refused_before_any_stage(tmp_log, log_frame, capsys):
    path = tmp_log(log_frame(n=1000))  # 100 s of log
    err = _error(capsys, ["diagnose", str(path), "--calibration", "0:99.9", "--window-detection", "1500"])
    assert "setting 'window_detection' = 1500 samples (150 s) is longer than the calibration interval" in err


def test_a_time_column_in_milliseconds_is_refused_against_the_hydraulics(tmp_log, log_frame, capsys):
    frame = log_frame(n=300)
    frame[columns.TIME] = frame[columns.TIME] * 1000.0  # 10 Hz stamped in ms, read as s
    err = _error(capsys, ["diagnose", str(tmp_log(frame, name="ms.csv")), "--calibration", "0:20000"])
    assert "ms.csv: rows are 100 s apart; the hydraulics change within seconds" in err
    assert 'unit = "ms"' in err


@pytest.mark.slow
def test_an_incident_inside_the_calibration_interval_gives_a_warning_in_the_cli_and_the_json(
    tmp_path, capsys
):
    """A 150 L/min washout from 350 s inside a 0-600 s calibration interval: the interval's halves differ
    (the case the issue found missed as a washout and reported as a plugging)."""
    import json

    from drilldiag.simulate import Incident, NoiseSettings, Scenario, simulate, write_log

    scenario = Scenario(
        duration_s=700.0,
        pump_lpm=((0.0, 1500.0),),
        choke_setpoint_bar=((0.0, 15.0),),
        incidents=(
            Incident("washout", start_s=350.0, end_s=700.0, magnitude=150.0, position=2, ramp_s=10.0),
        ),
        noise=NoiseSettings(scale=1.0),
        seed=4,
    )
    path = write_log(simulate(scenario), tmp_path / "washout_in_h0.csv")
    out = tmp_path / "out.json"
    assert cli.main(["diagnose", str(path), "--calibration", "0:600", "--json", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"warning: {path}: calibration interval 0:600 s is not one steady condition" in err
    notices = json.loads(out.read_text())["notices"]
    assert any(
        n.startswith(f"warning: {path}: calibration interval 0:600 s is not one steady condition")
        for n in notices
    )

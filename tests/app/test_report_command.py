"""`drilldiag report`: bad input is one `error:` line (exit 2) naming the option or file, never a
traceback, and the output path is checked before any diagnosing (a missing log is not even read)."""

from __future__ import annotations

import sys

import pytest

from drilldiag import cli


def _fails(capsys, argv: list[str]) -> str:
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "Traceback" not in err
    return err


def test_the_output_path_is_checked_before_the_log_is_read(tmp_path, capsys):
    missing_log = str(tmp_path / "no_such_log.csv")
    err = _fails(
        capsys, ["report", missing_log, "--calibration", "0:600", "-o", str(tmp_path / "nope" / "r.html")]
    )
    assert "-o" in err and "does not exist" in err and "no_such_log" not in err
    err = _fails(capsys, ["report", missing_log, "--calibration", "0:600", "-o", str(tmp_path)])
    assert "is a folder" in err


def test_bad_calibration_missing_or_unreadable_logs_are_plain_errors(tmp_path, tmp_log, capsys):
    out = tmp_path / "r.html"
    log = str(tmp_log())
    assert "START:END" in _fails(capsys, ["report", log, "--calibration", "0-600", "-o", str(out)])
    assert "END must be after START" in _fails(
        capsys, ["report", log, "--calibration", "60:10", "-o", str(out)]
    )
    assert "outside the log" in _fails(capsys, ["report", log, "--calibration", "0:600", "-o", str(out)])
    missing = str(tmp_path / "no_such_log.csv")
    assert "no_such_log.csv" in _fails(capsys, ["report", missing, "--calibration", "0:600", "-o", str(out)])
    garbage = tmp_path / "garbage.csv"
    garbage.write_text("this,is\nnot,a log\n")
    assert "garbage.csv" in _fails(capsys, ["report", str(garbage), "--calibration", "0:600", "-o", str(out)])
    assert not out.exists(), "no report is written for bad input"


def test_the_output_option_is_required(capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["report", "log.csv", "--calibration", "0:600"])
    assert exit_.value.code == 2 and "-o/--output" in capsys.readouterr().err


def test_without_the_app_extra_the_report_command_says_what_to_install(
    monkeypatch, tmp_path, tmp_log, capsys
):
    for name in [m for m in sys.modules if m.startswith("drilldiag_app")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "drilldiag_app", None)
    err = _fails(capsys, ["report", str(tmp_log()), "--calibration", "0:10", "-o", str(tmp_path / "r.html")])
    assert "drilldiag report needs packages that are not installed (no module named 'drilldiag_app')" in err
    assert "pip install 'drilldiag[app]'" in err

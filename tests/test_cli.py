"""The drilldiag command: subcommands listed, user errors are one line, exit 2."""

from __future__ import annotations

import subprocess
import sys
import types

import pytest

from drilldiag import cli
from drilldiag.errors import LogError


def test_help_lists_every_subcommand(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for name in ("simulate", "diagnose", "evaluate", "app", "validate"):
        assert name in out


def test_console_script_help_runs_in_a_fresh_interpreter():
    done = subprocess.run([sys.executable, "-m", "drilldiag.cli", "--help"], capture_output=True, text=True)
    assert done.returncode == 0 and "validate" in done.stdout and not done.stderr


def _fake_module(run):
    return types.SimpleNamespace(add_arguments=lambda parser: parser.add_argument("--x"), run=run)


def test_project_errors_become_one_line_and_exit_2(monkeypatch, capsys):
    def run(args):
        raise LogError("log.csv: column p_p_bar holds cells that are not numbers: row 3")

    monkeypatch.setattr(cli, "_command_module", lambda name: _fake_module(run))
    assert cli.main(["diagnose", "--x", "1"]) == 2
    err = capsys.readouterr().err
    assert err == "error: log.csv: column p_p_bar holds cells that are not numbers: row 3\n"


def test_interrupt_exits_130(monkeypatch):
    def run(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_command_module", lambda name: _fake_module(run))
    assert cli.main(["evaluate"]) == 130


def test_arguments_reach_the_module(monkeypatch):
    seen = {}
    monkeypatch.setattr(
        cli, "_command_module", lambda name: _fake_module(lambda args: seen.update(vars(args)))
    )
    assert cli.main(["app", "--x", "7"]) == 0
    assert seen == {"command": "app", "x": "7"}


def test_a_broken_command_module_is_not_hidden(monkeypatch):
    def broken(name):
        raise ModuleNotFoundError("No module named 'missing_dependency'", name="missing_dependency")

    monkeypatch.setattr(cli.importlib, "import_module", broken)
    with pytest.raises(ModuleNotFoundError):
        cli._command_module("app")


def test_validate_prints_notices_and_summary(tmp_log, log_frame, capsys):
    frame = log_frame().drop(columns="q_bpp_lpm")
    frame.loc[30:32, "p_a2_bar"] = float("nan")
    assert cli.main(["validate", str(tmp_log(frame))]) == 0
    out = capsys.readouterr().out
    assert "notice:" in out and "q_bpp_lpm" in out and "bridged" in out
    assert "rows      200 at 0.1 s (10 Hz)" in out
    assert "segments  1: 0-19.9 s" in out


def test_validate_a_bad_log_exits_2_with_the_reason(tmp_path, capsys):
    path = tmp_path / "bad.csv"
    path.write_text("time_s;q_p_lpm\n0;1\n")
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "bad.csv" in err and "semicolon" in err and "Traceback" not in err


def test_validate_a_bad_mapping_file_exits_2(tmp_log, log_frame, tmp_path, capsys):
    (tmp_path / "m.toml").write_text("[columns]\np_p_bar = 3\n")
    assert cli.main(["validate", str(tmp_log(log_frame())), "--mapping", str(tmp_path / "m.toml")]) == 2
    assert "m.toml" in capsys.readouterr().err

"""`drilldiag app` without the dashboard's extra says what to install (exit 2), never a traceback."""

from __future__ import annotations

import sys

from drilldiag import cli


def test_without_dash_the_app_command_says_what_to_install(monkeypatch, capsys):
    # As on a machine with the core only: the dashboard package is not loaded yet and dash is absent.
    for name in [m for m in sys.modules if m == "drilldiag_app" or m.startswith("drilldiag_app.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "dash", None)
    assert cli.main(["app", "--no-warm"]) == 2
    err = capsys.readouterr().err
    assert "no module named 'dash'" in err and "pip install 'drilldiag[app]'" in err
    assert "Traceback" not in err

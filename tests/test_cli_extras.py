"""A core-only install: `drilldiag evaluate` without matplotlib says what to install (exit 2, no
traceback); another command's missing module is a real error, not hidden behind an install hint."""

from __future__ import annotations

import sys

import pytest

from drilldiag import cli
from drilldiag.commands.extras import needs_extra


def test_without_matplotlib_the_evaluate_command_says_what_to_install(monkeypatch, capsys):
    for name in [
        m for m in sys.modules if m.startswith(("drilldiag.evaluation", "drilldiag.commands.evaluate"))
    ]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    assert cli.main(["evaluate", "small"]) == 2
    err = capsys.readouterr().err
    assert "drilldiag evaluate needs packages that are not installed (no module named 'matplotlib')" in err
    assert "pip install 'drilldiag[evaluate]'" in err and "Traceback" not in err


def test_a_missing_module_outside_the_extra_is_not_disguised():
    with pytest.raises(ModuleNotFoundError), needs_extra("evaluate"):
        import drilldiag_no_such_module  # noqa: F401

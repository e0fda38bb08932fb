"""The alternatives a reduced layout leaves, as the CLI table and the dashboard's events table show them
(a column only when some event has them, so the full layout's tables read as before); the dashboard's
table is tested in tests/app/test_alternatives_column.py."""

from drilldiag.pipeline.report import events_table
from drilldiag.pipeline.results import Event
from drilldiag.vocabulary import type_label

PACK_OFF = Event("pack_off", None, 810.0, 1300.0, 2.9, "bar", ("bit_plugging",))
LOSS = Event("lost_circulation", None, 100.0, 200.0, 300.0, "lpm")


def test_the_cli_table_lists_the_alternatives():
    lines = events_table((PACK_OFF, LOSS)).splitlines()
    assert lines[0].split()[-1] == "or"
    assert lines[2].endswith(type_label("bit_plugging"))
    assert lines[3].rstrip().endswith("-")


def test_the_cli_table_has_no_alternatives_column_without_them():
    assert "or" not in events_table((LOSS,)).splitlines()[0].split()

"""The dashboard's events table shows a reduced layout's alternatives (a column only when some event
has them)."""

from drilldiag_app.views.review.layout import events_table as dashboard_table

from drilldiag.pipeline.results import Event

PACK_OFF = Event("pack_off", None, 810.0, 1300.0, 2.9, "bar", ("bit_plugging",))
LOSS = Event("lost_circulation", None, 100.0, 200.0, 300.0, "lpm")


def test_the_dashboard_table_shows_the_alternatives():
    table = dashboard_table((PACK_OFF, LOSS), ())
    header = [th.children for th in table.children[0].children.children]
    assert header[-3:] == ["Or", "Label", "Note"]  # the review's label and note follow the event's cells
    first_row = table.children[1].children[0].children
    assert "plugging" in first_row[header.index("Or")].children.lower()
    plain = dashboard_table((LOSS,), ())
    assert "Or" not in [th.children for th in plain.children[0].children.children]

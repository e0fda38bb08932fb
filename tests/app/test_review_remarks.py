"""The review view says what the diagnosis says besides its events: the well, its warnings, its notes."""

from __future__ import annotations

from drilldiag_app.views.review.layout import events_table, notices_block


class _Said:
    warnings = ("well file a.toml (a) does not fit this log: the bit pressure loss θ_b is 8.75 bar",)
    notes = ("monitoring was off for 4.0 % of the log (1 min of 25 min): re-referencing 30 s",)


def test_the_well_then_warnings_marked_then_notes_read_as_sentences():
    lines = [(p.children, p.className) for p in notices_block(_Said(), "Well: loop.")]
    assert lines == [
        ("Well: loop.", "hint"),
        (f"Warning: {_Said.warnings[0]}", "message warning"),
        ("Monitoring was off for 4.0 % of the log (1 min of 25 min): re-referencing 30 s.", "hint"),
    ]
    assert events_table((), ()).children == "No events."

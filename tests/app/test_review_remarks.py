"""The review view says what the diagnosis says besides its events: warnings first, then notes."""

from __future__ import annotations

from drilldiag_app.views.review.layout import diagnosis_remarks, events_table


def test_warnings_are_marked_and_notes_read_as_sentences_beside_an_empty_table():
    warning = "well file a.toml (a) does not fit this log: the bit pressure loss θ_b is 8.75 bar"
    note = "monitoring was off for 4.0 % of the log (1 min of 25 min): re-referencing 30 s"
    remarks = diagnosis_remarks((warning,), (note,))
    assert [(p.className, p.children) for p in remarks] == [
        ("message warning", f"Warning: {warning}"),
        ("hint", "Monitoring was off for 4.0 % of the log (1 min of 25 min): re-referencing 30 s."),
    ]
    assert events_table((), ()).children == "No events."
    assert diagnosis_remarks((), ()) == []

"""`drilldiag review list [--db URL] [--json]` and `drilldiag review label ID LABEL [--note TEXT]
[--by NAME] [--db URL]`: the incident review log (docs/contracts.md §5, Reviews)."""

from __future__ import annotations

import argparse
import json

from drilldiag.pipeline.report import text_table
from drilldiag.reviews import LABELS, EventReview, ReviewStore
from drilldiag.reviews.store import os_user_name
from drilldiag.vocabulary import format_clock, format_magnitude, type_label

DEFAULT_DB = "the review log (default: reviews.sqlite in the user's data folder)"


def add_db_argument(parser: argparse.ArgumentParser, purpose: str) -> None:
    parser.add_argument("--db", metavar="URL", help=f"{purpose}: an SQLAlchemy URL or a SQLite file")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    listing = actions.add_parser("list", help="every recorded event with its review")
    add_db_argument(listing, DEFAULT_DB)
    listing.add_argument("--json", action="store_true", help="a JSON list of objects instead of a table")
    labelling = actions.add_parser("label", help="review an event: confirmed, false_alarm or unsure")
    labelling.add_argument("id", type=int, help="event id (from `drilldiag review list`)")
    labelling.add_argument("label", choices=LABELS)
    labelling.add_argument("--note", default="", help="free text kept with the label")
    labelling.add_argument("--by", default=None, help="who reviews (default: the logged-in user)")
    add_db_argument(labelling, DEFAULT_DB)


def review_table(events: list[EventReview]) -> str:
    """Plain-text table of recorded events: id, log, type, position, start, end, magnitude, review."""
    if not events:
        return "no recorded events"
    header = ("id", "log", "type", "position", "start", "end", "magnitude", "label", "by", "note")
    rows = [
        (
            str(e.id),
            e.log,
            type_label(e.type),
            str(e.position) if e.position is not None else "-",
            format_clock(e.start_s),
            format_clock(e.end_s),
            format_magnitude(e.magnitude, e.magnitude_unit),
            "-" if e.label is None else e.label + (" (inherited)" if e.inherited else ""),
            e.by or "",
            e.note,
        )
        for e in events
    ]
    return text_table(header, rows)


def run(args: argparse.Namespace) -> int:
    store = ReviewStore(args.db)
    if args.action == "list":
        events = store.events()
        print(json.dumps([e.to_dict() for e in events], indent=2) if args.json else review_table(events))
        return 0
    e = store.label(args.id, args.label, note=args.note, by=args.by or os_user_name())
    print(f"event {e.id} ({type_label(e.type)} at {format_clock(e.start_s)} in {e.log}): {e.label} by {e.by}")
    return 0

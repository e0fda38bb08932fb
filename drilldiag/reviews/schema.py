"""The review log's tables (SQLAlchemy Core), at the schema version of :mod:`.migrations`.

One ``logs`` row per log content (hash and name); one ``runs`` row per diagnosis of it (well, settings,
calibration interval), unique by a fingerprint of all of them, so a re-run finds its row; one ``events``
row per event of a run (docs/contracts.md §3 fields, in the run's order); at most one ``reviews`` row per
event, either given by a person or ``inherited`` from an overlapping reviewed event of another run.
"""

from __future__ import annotations

from sqlalchemy import (
    Boolean,
    Column,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    MetaData,
    String,
    Table,
    Text,
    UniqueConstraint,
)

#: What an operator can say about an event.
LABELS = ("confirmed", "false_alarm", "unsure")

metadata = MetaData()

schema_version = Table("schema_version", metadata, Column("version", Integer, nullable=False))

logs = Table(
    "logs",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("content_hash", String(64), nullable=False),
    Column("name", String(500), nullable=False),
    Column("duration_s", Float, nullable=False),
    UniqueConstraint("content_hash", "name"),
)

runs = Table(
    "runs",
    metadata,
    Column("id", Integer, primary_key=True),
    #: sha256 of log, well, settings and interval: a unique index that long settings JSON cannot give.
    Column("fingerprint", String(64), nullable=False, unique=True),
    Column("log_id", Integer, ForeignKey("logs.id"), nullable=False, index=True),
    Column("well_name", String(500), nullable=False),
    Column("well_file", String(1000), nullable=False),
    Column("settings_json", Text, nullable=False),
    Column("calibration_start_s", Float, nullable=False),
    Column("calibration_end_s", Float, nullable=False),
    Column("recorded_at", DateTime(timezone=True), nullable=False),
)

events = Table(
    "events",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("run_id", Integer, ForeignKey("runs.id"), nullable=False, index=True),
    Column("event_index", Integer, nullable=False),
    Column("type", String(40), nullable=False),
    Column("position", Integer, nullable=True),
    Column("start_s", Float, nullable=False),
    Column("end_s", Float, nullable=False),
    Column("magnitude", Float, nullable=True),
    Column("magnitude_unit", String(20), nullable=False),
    UniqueConstraint("run_id", "event_index"),
)

reviews = Table(
    "reviews",
    metadata,
    Column("event_id", Integer, ForeignKey("events.id"), primary_key=True),
    Column("label", String(20), nullable=False),
    Column("note", Text, nullable=False, default=""),
    Column("reviewed_by", String(200), nullable=False),
    Column("reviewed_at", DateTime(timezone=True), nullable=False),
    #: True when the label was taken from another run's event (``source_event_id``), not given here.
    Column("inherited", Boolean, nullable=False, default=False),
    Column("source_event_id", Integer, ForeignKey("events.id"), nullable=True),
)

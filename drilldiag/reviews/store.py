"""The review store: record diagnoses (idempotently), list their events with their reviews, label them.

Open it with any SQLAlchemy URL (None: the SQLite file of :func:`.database.default_url`); the schema is
brought up to date on first use. Safe to use from several processes at once and across ``fork`` (each
process opens its own connections).
"""

from __future__ import annotations

import getpass
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from typing import Any, TypeVar

from sqlalchemy import Connection, Engine, delete, insert, select
from sqlalchemy.engine import make_url
from sqlalchemy.exc import ArgumentError, IntegrityError

from drilldiag.errors import ConfigError, DrilldiagError
from drilldiag.reviews import schema
from drilldiag.reviews.database import normalise_url, open_engine, retrying
from drilldiag.reviews.migrations import migrate
from drilldiag.reviews.record import DiagnosisRecord, as_utc
from drilldiag.reviews.recording import pass_label_on, record_diagnosis

T = TypeVar("T")


def os_user_name() -> str:
    """Who is logged in on this machine ("unknown" where the system cannot say)."""
    try:
        return getpass.getuser()
    except (KeyError, OSError):
        return "unknown"


@dataclass(frozen=True)
class EventReview:
    """A recorded event with its log, run and review (label None: not reviewed yet)."""

    id: int
    run_id: int
    event_index: int
    log: str
    log_hash: str
    log_duration_s: float
    well: str
    recorded_at: datetime
    type: str
    position: int | None
    start_s: float
    end_s: float
    magnitude: float | None
    magnitude_unit: str
    label: str | None
    note: str
    inherited: bool
    by: str | None
    at: datetime | None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON values (times as ISO 8601 text)."""
        out = asdict(self)
        for key in ("recorded_at", "at"):
            out[key] = out[key].isoformat() if out[key] is not None else None
        return out


class ReviewStore:
    def __init__(self, url: str | None = None) -> None:
        self.url = normalise_url(url)
        #: The URL with any password hidden, for messages.
        try:
            self.where = make_url(self.url).render_as_string(hide_password=True)
        except ArgumentError:
            raise ConfigError(f"--db {url}: not an SQLAlchemy URL (e.g. sqlite:///reviews.sqlite)") from None
        self._engine: Engine | None = None
        self._pid: int | None = None

    def __getstate__(self) -> dict:
        # Connections never travel to another process; the receiver opens its own.
        return {**self.__dict__, "_engine": None, "_pid": None}

    def _database(self) -> Engine:
        if self._engine is None or self._pid != os.getpid():
            engine = open_engine(self.url)

            def bring_up_to_date() -> None:
                with engine.begin() as conn:
                    migrate(conn, self.where)

            retrying(bring_up_to_date, self.where)
            self._engine, self._pid = engine, os.getpid()
        return self._engine

    def _transaction(self, work: Callable[[Connection], T]) -> T:
        def attempt() -> T:
            with self._database().begin() as conn:
                return work(conn)

        return retrying(attempt, self.where)

    # -- recording -------------------------------------------------------------------------------------
    def record(self, record: DiagnosisRecord) -> int:
        """Record a diagnosis and its events (nothing new when it is already recorded); its events without
        a review inherit one from overlapping reviewed events of other runs. Returns the run id."""
        try:
            return self._transaction(lambda conn: record_diagnosis(conn, record))
        except IntegrityError:
            # Another writer (another database server's client) recorded the same log or run meanwhile.
            return self._transaction(lambda conn: record_diagnosis(conn, record))

    def run_id(self, record: DiagnosisRecord) -> int | None:
        """The id of the recorded run of ``record`` (None: never recorded)."""
        query = select(schema.runs.c.id).where(schema.runs.c.fingerprint == record.fingerprint)
        return self._transaction(lambda conn: conn.execute(query).scalar_one_or_none())

    # -- reading ---------------------------------------------------------------------------------------
    def events(self, run_id: int | None = None) -> list[EventReview]:
        """Every recorded event (of one run, in its order), oldest record first."""
        query = _event_query()
        if run_id is not None:
            query = query.where(schema.events.c.run_id == run_id)
        query = query.order_by(schema.events.c.run_id, schema.events.c.event_index)
        return self._transaction(lambda conn: [_event_review(row) for row in conn.execute(query)])

    def event(self, event_id: int) -> EventReview:
        query = _event_query().where(schema.events.c.id == event_id)
        row = self._transaction(lambda conn: conn.execute(query).first())
        if row is None:
            raise DrilldiagError(f"there is no event with id {event_id} in the review database {self.where}")
        return _event_review(row)

    def reviews_for(self, record: DiagnosisRecord) -> list[dict[str, Any]]:
        """The reviews of a diagnosis, for its report: ``[{event_index, label, note, by, at, inherited}]``
        for its reviewed events (``at`` as ISO 8601 text); [] when it was never recorded."""
        run_id = self.run_id(record)
        if run_id is None:
            return []
        return [
            {k: e.to_dict()[k] for k in ("event_index", "label", "note", "by", "at", "inherited")}
            for e in self.events(run_id)
            if e.label is not None
        ]

    # -- reviewing -------------------------------------------------------------------------------------
    def label(
        self, event_id: int, label: str, note: str = "", by: str | None = None, at: datetime | None = None
    ) -> EventReview:
        """A person's review of an event (replacing any earlier or inherited one); the unreviewed events of
        the log's other runs that overlap it inherit it at once."""
        if label not in schema.LABELS:
            raise ConfigError(f"label must be one of {', '.join(schema.LABELS)}, got {label!r}")
        self.event(event_id)  # an unknown id is an error naming it

        def write(conn: Connection) -> None:
            conn.execute(delete(schema.reviews).where(schema.reviews.c.event_id == event_id))
            conn.execute(
                insert(schema.reviews).values(
                    event_id=event_id,
                    label=label,
                    note=note,
                    reviewed_by=by or os_user_name(),
                    reviewed_at=at or datetime.now(UTC),
                    inherited=False,
                    source_event_id=None,
                )
            )
            pass_label_on(conn, event_id)

        self._transaction(write)
        return self.event(event_id)


def _event_query():
    e, r, run, log = schema.events, schema.reviews, schema.runs, schema.logs
    return (
        select(
            e,
            log.c.name.label("log"),
            log.c.content_hash.label("log_hash"),
            log.c.duration_s.label("log_duration_s"),
            run.c.well_name.label("well"),
            run.c.recorded_at,
            r.c.label,
            r.c.note,
            r.c.inherited,
            r.c.reviewed_by,
            r.c.reviewed_at,
        )
        .join(run, run.c.id == e.c.run_id)
        .join(log, log.c.id == run.c.log_id)
        .outerjoin(r, r.c.event_id == e.c.id)
    )


def _event_review(row) -> EventReview:
    m = row._mapping
    return EventReview(
        id=m["id"],
        run_id=m["run_id"],
        event_index=m["event_index"],
        log=m["log"],
        log_hash=m["log_hash"],
        log_duration_s=m["log_duration_s"],
        well=m["well"],
        recorded_at=as_utc(m["recorded_at"]),
        type=m["type"],
        position=m["position"],
        start_s=m["start_s"],
        end_s=m["end_s"],
        magnitude=m["magnitude"],
        magnitude_unit=m["magnitude_unit"],
        label=m["label"],
        note=m["note"] or "",
        inherited=bool(m["inherited"]),
        by=m["reviewed_by"],
        at=as_utc(m["reviewed_at"]),
    )

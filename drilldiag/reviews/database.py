"""Where the review log lives and how it is reached: SQLite in the user's data folder by default, any
SQLAlchemy URL (PostgreSQL for a team) with ``--db``.

SQLite is opened in WAL mode (readers never block the writer) with a busy timeout, and every write
transaction starts with ``BEGIN IMMEDIATE`` so two writers queue for the lock instead of failing when a
read transaction tries to become a write one. A "database is locked" that outlasts the busy timeout is
retried a few times (:func:`retrying`) before it becomes a plain error naming the database.
"""

from __future__ import annotations

import itertools
import os
import time
import weakref
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import platformdirs
from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.exc import ArgumentError, NoSuchModuleError, OperationalError

from drilldiag.errors import ConfigError, DrilldiagError

BUSY_TIMEOUT_S = 15.0
RETRIES = 5
RETRY_PAUSE_S = 0.2

T = TypeVar("T")


def default_url() -> str:
    """``sqlite:///<user data dir>/drilldiag/reviews.sqlite`` (the folder is made when missing)."""
    folder = Path(platformdirs.user_data_dir("drilldiag"))
    folder.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{folder / 'reviews.sqlite'}"


def normalise_url(text: str | None) -> str:
    """An SQLAlchemy URL; a plain file path is taken as a SQLite file; None is the default."""
    if not text:
        return default_url()
    if "://" not in text:
        return f"sqlite:///{Path(text).expanduser().resolve()}"
    return text


def open_engine(url: str) -> Engine:
    """The SQLAlchemy engine of ``url``; a malformed URL or a missing driver is a ConfigError."""
    try:
        parsed = make_url(url)
        sqlite = parsed.get_backend_name() == "sqlite"
        engine = create_engine(parsed, **({"connect_args": {"timeout": BUSY_TIMEOUT_S}} if sqlite else {}))
    except (ArgumentError, NoSuchModuleError, ImportError, ValueError) as exc:
        where = make_url(url).render_as_string(hide_password=True)
        raise ConfigError(f"--db {where}: not a usable database URL ({exc})") from None
    if engine.dialect.name == "sqlite":
        _sqlite_wal_and_immediate(engine)
    _engines.add(engine)
    return engine


#: Every engine this process opened, so that a forked copy of the process can leave their pools alone.
_engines: weakref.WeakSet[Engine] = weakref.WeakSet()


def _fresh_pools_in_child() -> None:
    """A background diagnosis runs in a fork of the dashboard's server and records its run. A pooled
    connection (or the pool's lock, held by another server thread at the fork) must not be shared with
    the parent: the copy starts with empty pools and leaves the parent's connections open (SQLAlchemy's
    rule for ``os.fork``: ``Engine.dispose(close=False)`` in the child)."""
    for engine in list(_engines):
        engine.dispose(close=False)


if hasattr(os, "register_at_fork"):  # no fork on Windows
    os.register_at_fork(after_in_child=_fresh_pools_in_child)


def _sqlite_wal_and_immediate(engine: Engine) -> None:
    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection, _record) -> None:
        # pysqlite's own implicit BEGIN is turned off so that the "begin" hook below decides the kind.
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute(f"PRAGMA busy_timeout={int(BUSY_TIMEOUT_S * 1000)}")
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.close()

    @event.listens_for(engine, "begin")
    def _on_begin(conn) -> None:
        conn.exec_driver_sql("BEGIN IMMEDIATE")


def is_locked(exc: OperationalError) -> bool:
    text = str(exc.orig).lower()
    return "database is locked" in text or "database is busy" in text


def retrying(work: Callable[[], T], where: str) -> T:
    """``work()``, again after a short pause while SQLite says the database is locked; other database
    failures (unreachable server, unreadable file) are a DrilldiagError naming ``where``."""
    for attempt in itertools.count(1):
        try:
            return work()
        except OperationalError as exc:
            if not (is_locked(exc) and attempt < RETRIES):
                raise DrilldiagError(f"review database {where}: {exc.orig}") from None
            time.sleep(RETRY_PAUSE_S * attempt)

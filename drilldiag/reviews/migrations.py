"""The schema version and the ordered steps that bring a database to it.

A hand-kept version table and a list of steps rather than Alembic: the schema is four tables, every
user's database (a SQLite file in their data folder, or the team's server) must be brought up to date by
the installed package itself when it is opened, with no migration scripts folder or ini file to ship and
no command to run first. Step ``n`` turns a version ``n - 1`` database into version ``n``; each runs in
the same transaction as the version update, so a failed step leaves the database as it was.

Step 1 creates the tables of :mod:`.schema` as they are now; when a later step changes one of them, step
1 keeps a frozen copy of the version-1 tables instead, so that old databases and new ones meet at the
same schema.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from sqlalchemy import Connection, insert, inspect, select, update

from drilldiag.errors import DrilldiagError
from drilldiag.reviews import schema

Step = Callable[[Connection], None]


def _create_tables(conn: Connection) -> None:
    tables = [t for t in schema.metadata.sorted_tables if t is not schema.schema_version]
    schema.metadata.create_all(conn, tables=tables)


#: MIGRATIONS[n - 1] makes version n.
MIGRATIONS: tuple[Step, ...] = (_create_tables,)
SCHEMA_VERSION = len(MIGRATIONS)


def current_version(conn: Connection) -> int:
    """0 for a database without the review log's tables."""
    if not inspect(conn).has_table(schema.schema_version.name):
        return 0
    return conn.execute(select(schema.schema_version.c.version)).scalar_one_or_none() or 0


def migrate(conn: Connection, where: str, steps: Sequence[Step] = MIGRATIONS) -> int:
    """Bring the database on ``conn`` (inside a transaction) to version ``len(steps)``; returns it.

    A database newer than this drilldiag is an error naming ``where``, never written to."""
    found = current_version(conn)
    if found > len(steps):
        raise DrilldiagError(
            f"{where}: the review database has schema version {found}, newer than this drilldiag "
            f"understands ({len(steps)}); upgrade drilldiag"
        )
    if found == len(steps):
        return found
    if found == 0:
        schema.schema_version.create(conn, checkfirst=True)
        conn.execute(insert(schema.schema_version).values(version=0))
    for version, step in enumerate(steps[found:], start=found + 1):
        step(conn)
        conn.execute(update(schema.schema_version).values(version=version))
    return len(steps)

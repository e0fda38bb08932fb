"""A forked copy of the process (the dashboard's background diagnosis) gets empty database pools: it never
shares the parent's pooled SQLite connection, and both go on working (drilldiag/reviews/database.py)."""

from __future__ import annotations

import os

import pytest
from sqlalchemy import text

from drilldiag.reviews.database import open_engine


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork on this platform")
def test_a_forked_child_gets_its_own_pool_and_the_parent_keeps_its_own(tmp_path):
    engine = open_engine(f"sqlite:///{tmp_path / 'r.sqlite'}")
    with engine.connect() as conn:
        conn.execute(text("CREATE TABLE t (x INTEGER)"))
        conn.commit()
    parent_pool = engine.pool
    pid = os.fork()
    if pid == 0:  # the child: exit status 0 only if its pool is new and it can write
        code = 1
        try:
            if engine.pool is not parent_pool:
                with engine.begin() as conn:
                    conn.execute(text("INSERT INTO t VALUES (1)"))
                code = 0
        finally:
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    assert engine.pool is parent_pool
    with engine.connect() as conn:
        assert conn.execute(text("SELECT count(*) FROM t")).scalar() == 1

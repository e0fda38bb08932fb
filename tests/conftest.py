"""Shared fixtures for every test folder (kept minimal; browser fixtures live in tests/app/conftest.py)."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from slowest_first import slowest_first

from drilldiag.logs import columns

# The review log's default file (platformdirs' user data folder, under XDG_DATA_HOME) goes to a temporary
# folder for the whole run, subprocesses included: no test writes into the user's own review log.
_DATA_HOME = tempfile.mkdtemp(prefix="drilldiag-test-data-")
os.environ["XDG_DATA_HOME"] = _DATA_HOME
atexit.register(shutil.rmtree, _DATA_HOME, ignore_errors=True)


#: Session fixtures that cost a simulation or a diagnosis (tests/pipeline/ and tests/live/ conftest.py),
#: named by the one the others build on (``diagnosis`` and ``calibrated`` read ``loss_log``).
SHARED_SESSION_WORK = ("loss_log", "incident_batch")


#: The slowest setups and calls of a whole-suite run (``make test`` prints them: ``--durations=80``),
#: pasted as printed; refresh it when the slow tests change. Only their order is used.
DURATIONS = Path(__file__).with_name("durations.txt")


def pytest_configure(config: pytest.Config) -> None:
    """xdist's own order (scopes with the most tests first) gives way to the slowest-first one below."""
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Tests that share costly work run on one xdist worker (``--dist loadgroup``).

    xdist hands tests out one by one, so a module-scoped fixture (a simulated log, a diagnosis) was built
    once on each worker, and so was every costly session fixture: each test of a module with module-scoped
    fixtures joins its module's group, and each other test that reads a costly session fixture joins that
    fixture's group (fixture names include what a fixture builds on). A test with its own
    ``xdist_group`` keeps it. Then the slowest groups and tests go first (tests/slowest_first.py).
    """
    for item in items:
        if item.get_closest_marker("xdist_group") is None and (group := _shared_work(item)):
            item.add_marker(pytest.mark.xdist_group(group))
    slowest_first(items, DURATIONS)


def _shared_work(item: pytest.Item) -> str | None:
    info = getattr(item, "_fixtureinfo", None)
    if info is None:  # not a python test function (none in this suite)
        return None
    if any(defs[-1].scope == "module" for defs in info.name2fixturedefs.values()):
        return f"module:{item.nodeid.split('::')[0]}"
    return next((f"session:{name}" for name in SHARED_SESSION_WORK if name in item.fixturenames), None)


def canonical_frame(n: int = 200, period_s: float = 0.1, n_annulus: int = 4, seed: int = 0) -> pd.DataFrame:
    """A small, valid, incident-free canonical log: pumps at ~1200 L/min, choke ~30 %, plausible bar."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * period_s
    noise = lambda scale: scale * rng.standard_normal(n)  # noqa: E731
    frame = {
        columns.TIME: t,
        columns.PUMP_FLOW: 1200 + noise(2.0),
        columns.BACKPRESSURE_PUMP_FLOW: np.zeros(n),
        columns.CHOKE_OPENING: 30 + noise(0.1),
        columns.PUMP_PRESSURE: 40 + noise(0.05),
        columns.CHOKE_PRESSURE: 10 + noise(0.05),
        columns.CHOKE_FLOW: 1200 + noise(2.0),
        columns.BIT_PRESSURE: 35 + noise(0.05),
    }
    for i in range(1, n_annulus + 1):
        frame[columns.annulus_pressure(i)] = 20 - 2 * i + noise(0.05)
    return pd.DataFrame(frame)


@pytest.fixture
def tmp_log(tmp_path: Path) -> Callable[..., Path]:
    """Factory: ``tmp_log(frame=None, name="log.csv", **canonical_frame_kwargs)`` writes a log file."""

    def make(frame: pd.DataFrame | None = None, name: str = "log.csv", **kwargs) -> Path:
        frame = canonical_frame(**kwargs) if frame is None else frame
        path = tmp_path / name
        if path.suffix == ".parquet":
            frame.to_parquet(path, index=False)
        else:
            frame.to_csv(path, index=False)
        return path

    return make


@pytest.fixture
def log_frame() -> Callable[..., pd.DataFrame]:
    """Factory of valid canonical frames: ``log_frame(n=200, period_s=0.1, n_annulus=4, seed=0)``."""
    return canonical_frame

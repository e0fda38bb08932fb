"""The order xdist hands out work in (tests/conftest.py): the slowest work units first.

A plain module, so that tests/test_slowest_first.py imports it (never ``from conftest import``)."""

from __future__ import annotations

from pathlib import Path

import pytest


def slowest_first(items: list[pytest.Item], durations: Path) -> None:
    """The slowest work units first: xdist hands out whole groups, in collection order.

    Two workers take units off one queue; with the longest first, the run does not end on one long test
    alone while the other worker idles (the longest-processing-time-first rule of scheduling). A unit is
    an ``xdist_group`` or, without one, a single test; its weight is the sum of its tests' seconds in
    ``durations`` (pytest's ``--durations`` lines); units not recorded there keep their collection order,
    after the recorded ones.
    """
    seconds = recorded_seconds(durations)
    weight: dict[str, float] = {}
    for item in items:
        unit = work_unit(item)
        weight[unit] = weight.get(unit, 0.0) + seconds.get(item.nodeid, 0.0)
    items.sort(key=lambda item: -weight[work_unit(item)])  # stable: each unit's tests keep their order


def recorded_seconds(durations: Path) -> dict[str, float]:
    """Seconds per node id (setup, call and teardown summed) in pytest's ``--durations`` lines."""
    seconds: dict[str, float] = {}
    for line in durations.read_text().splitlines() if durations.exists() else []:
        parts = line.split(maxsplit=2)  # a node id may hold spaces (parameter ids)
        if len(parts) == 3 and parts[0].endswith("s") and parts[1] in ("setup", "call", "teardown"):
            seconds[parts[2]] = seconds.get(parts[2], 0.0) + float(parts[0][:-1])
    return seconds


def work_unit(item: pytest.Item) -> str:
    """xdist's unit of a test: its group names joined as xdist joins them, else the test itself."""
    names = {
        str(m.args[0] if m.args else m.kwargs.get("name", "default"))
        for m in item.iter_markers("xdist_group")
    }
    return "_".join(sorted(names)) if names else item.nodeid

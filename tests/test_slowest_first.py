"""The order xdist hands out work in (tests/slowest_first.py): whole groups, the slowest first."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest
from slowest_first import recorded_seconds, slowest_first, work_unit


@dataclass
class _Item:
    """What the ordering reads of a pytest item: its node id and its xdist_group marks."""

    nodeid: str
    groups: tuple[str, ...] = field(default=())

    def iter_markers(self, name: str):
        return [pytest.mark.xdist_group(g).mark for g in self.groups] if name == "xdist_group" else []


def test_recorded_seconds_sum_setup_call_and_teardown_and_skip_other_lines(tmp_path):
    durations = tmp_path / "durations.txt"
    durations.write_text(
        "============ slowest 80 durations ============\n"
        "12.50s call     tests/a.py::test_one\n"
        "2.25s setup    tests/a.py::test_one\n"
        "0.25s teardown tests/a.py::test_one\n"
        "3.00s call     tests/b.py::test_case[a b]\n"
        "(22 durations < 0.005s hidden.  Use -vv to show these durations.)\n"
    )
    assert recorded_seconds(durations) == {"tests/a.py::test_one": 15.0, "tests/b.py::test_case[a b]": 3.0}
    assert recorded_seconds(tmp_path / "none.txt") == {}


def test_units_are_ordered_by_their_summed_seconds_and_keep_their_tests_together(tmp_path):
    durations = tmp_path / "durations.txt"
    durations.write_text(
        "5.00s call     m.py::alone\n"
        "4.00s call     m.py::g1\n"
        "3.00s setup    m.py::g2\n"  # the group g: 4 + 3 = 7 s, more than the slowest test alone
        "1.00s call     m.py::small\n"
    )
    items = [
        _Item("m.py::unrecorded_first"),
        _Item("m.py::small"),
        _Item("m.py::g1", ("g",)),
        _Item("m.py::alone"),
        _Item("m.py::unrecorded_second"),
        _Item("m.py::g2", ("g",)),
    ]
    slowest_first(items, durations)
    assert [i.nodeid for i in items] == [
        "m.py::g1",
        "m.py::g2",
        "m.py::alone",
        "m.py::small",
        "m.py::unrecorded_first",
        "m.py::unrecorded_second",
    ]


def test_a_unit_is_named_as_xdist_names_it():
    assert work_unit(_Item("m.py::t")) == "m.py::t"
    assert work_unit(_Item("m.py::t", ("b", "a"))) == "a_b"  # xdist joins several groups, sorted, by "_"

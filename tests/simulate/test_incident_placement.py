"""Where the simulator puts an incident: the grid node (a pack-off: face) nearest its wanted point inside
its segment (``simulate/incidents.py``), and what the grid spacing does to the positions a trial draws."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag.simulate import Incident
from drilldiag.simulate.grid import build_grid
from drilldiag.simulate.incidents import place, segment_of
from drilldiag.well import load_well

WELL = load_well()  # sensors at 2 / 350 / 600 / 900 m, choke at 1400 m


def _placed(kind: str, distances: np.ndarray, cells: int) -> np.ndarray:
    grid = build_grid(WELL, cells, 5.0)
    out = []
    for d in distances:
        incident = Incident(kind, 10.0, 20.0, 1.0, segment_of(WELL, d), 0.0, float(d))
        out.append(place(incident, WELL, grid, 0).distance_m)
    return np.array(out)


@pytest.mark.parametrize("kind", ["lost_circulation", "washout", "pack_off"])
def test_on_the_default_grid_a_segment_holds_two_or_three_points(kind):
    """14 cells (100 m): every point of segment 2's middle 80 % (375-575 m) lands on one of two
    points, 50 or 150 m above its lower sensor (pack-offs: faces centred at 450 and 550 m), so the
    trials' draws are a biased sample of where an incident lies between the sensors."""
    drawn = np.linspace(375.0, 575.0, 41)
    got = set(_placed(kind, drawn, 14).tolist())
    assert got == ({450.0, 550.0} if kind == "pack_off" else {400.0, 500.0})


@pytest.mark.parametrize("kind", ["lost_circulation", "washout", "pack_off"])
def test_on_a_20_m_grid_an_incident_lies_within_10_m_of_its_drawn_point(kind):
    """70 cells (20 m, the localization trials' grid): half a cell from the drawn point at most, and
    always inside the drawn point's segment."""
    drawn = np.random.default_rng(3).uniform(40.0, 1360.0, 200)
    drawn = drawn[np.abs(drawn[:, None] - np.array([350.0, 600.0, 900.0])).min(axis=1) > 10.0]
    got = _placed(kind, drawn, 70)
    assert np.max(np.abs(got - drawn)) <= 10.0 + 1e-9
    assert [segment_of(WELL, g) for g in got] == [segment_of(WELL, d) for d in drawn]

"""The identifiability table (layout → parameters → distinguishable types → positions): computed from the
signatures, equal to the one docs/method.md prints, with its projections checked by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from drilldiag.detection import identifiability as ident
from drilldiag.detection.events import Event, EventRules, build_events
from drilldiag.detection.signatures import FrictionShares, physics_signatures
from drilldiag.logs.layout import SensorLayout
from drilldiag.vocabulary import INCIDENT_TYPES
from drilldiag.well import load_well

METHOD = Path(__file__).parents[2] / "docs" / "method.md"


def test_the_documented_table_is_the_one_the_signatures_give():
    assert ident.markdown(ident.table(load_well())) in METHOD.read_text()


def test_the_goals_of_the_issue_hold_in_the_table():
    rows = {r.layout: r for r in ident.table(load_well())}
    assert set(rows["full"].distinguishable) == set(INCIDENT_TYPES) and rows["full"].positions
    assert set(rows["pwd"].distinguishable) == set(INCIDENT_TYPES) and not rows["pwd"].positions
    assert rows["surface"].distinguishable == ("lost_circulation", "washout", "gas_influx")
    assert rows["surface"].confused == (("bit_plugging", "pack_off"),)


def test_shares_weigh_each_part_within_its_group():
    surface = SensorLayout(bit_pressure=False, n_annulus=0)
    shares = ident.part_shares(surface, (6.0, 3.0, 1.0))
    assert shares == pytest.approx((0.6, 0.3, 0.1))
    no_pd = SensorLayout(bit_pressure=False, n_annulus=4)
    assert ident.part_shares(no_pd, (6.0, 3.0, 1.0)) == pytest.approx((2 / 3, 1 / 3, 1.0))
    p = ident.projection(no_pd, ident.part_shares(no_pd, (6.0, 3.0, 1.0)))
    np.testing.assert_allclose(p, [[2 / 3, 1 / 3, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def test_the_full_layout_keeps_its_signatures_unchanged():
    well = load_well()
    sig = physics_signatures(well, FrictionShares((1.0, 2.0, 3.0, 4.0)))
    full = SensorLayout(bit_pressure=True, n_annulus=4)
    assert ident.project(sig, full, (1.0, 1.0, 1.0)) is sig
    assert all(not v for v in ident.confusable(sig).values())


def test_surface_plugging_and_pack_off_project_onto_the_same_direction():
    well = load_well()
    sig = physics_signatures(well, FrictionShares((1.0, 2.0, 3.0, 4.0)))
    surface = SensorLayout(bit_pressure=False, n_annulus=0)
    shares = ident.part_shares(surface, (5.0, 3.0, 2.0))
    projected = ident.project(sig, surface, shares)
    # Plugging raises θ_b by ε: the whole friction by w_b ε; pack-off raises it by w_a ε; neither moves Δq.
    np.testing.assert_allclose(projected.detection["bit_plugging"], [[0.3, 0.0]])
    np.testing.assert_allclose(projected.detection["pack_off"], [[0.2, 0.0]])
    assert ident.confusable(projected)["bit_plugging"] == ("pack_off",)
    assert ident.confusable(projected)["washout"] == ()


def _events(alternatives):
    n = len(alternatives)
    alarm = np.ones(n, dtype=bool)
    t = np.arange(n) * 0.1
    kinds = np.array(["pack_off"] * n, dtype=object)
    return build_events(alarm, t, kinds, np.zeros(n, dtype=int), np.ones(n), EventRules(), alternatives)


def test_an_event_lists_its_alternatives_most_often_listed_first():
    per_sample = [("washout",)] * 5 + [("bit_plugging",)] * 15 + [("washout", "bit_plugging")] * 10
    (event,) = _events(per_sample)
    assert event.alternatives == ("bit_plugging", "washout")
    assert event.to_dict()["alternatives"] == ["bit_plugging", "washout"]


def test_a_type_the_last_sample_excludes_is_no_alternative():
    """Evidence grows while the alarm lasts (a mud-pulse value arriving): the last sample's word holds."""
    (event,) = _events([("bit_plugging", "washout")] * 20 + [("washout",)] * 10)
    assert event.alternatives == ("washout",)
    (event,) = _events([("bit_plugging",)] * 20 + [()] * 10)
    assert event.alternatives == ()


def test_an_event_without_alternatives_keeps_the_contract_fields_only():
    (event,) = _events([()] * 30)
    assert "alternatives" not in event.to_dict()
    assert list(event.to_dict()) == ["type", "position", "start_s", "end_s", "magnitude", "magnitude_unit"]
    assert Event("washout", 3, 0.0, 1.0, 200.0, "lpm").to_dict() == {
        "type": "washout",
        "position": 3,
        "start_s": 0.0,
        "end_s": 1.0,
        "magnitude": 200.0,
        "magnitude_unit": "lpm",
    }

"""Unit conversions against hand values (definitions of the psi, the US gallon and the barrel)."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag.logs import units


@pytest.mark.parametrize(
    ("column", "unit", "value", "expected"),
    [
        ("p_p_bar", "bar", 12.5, 12.5),
        ("p_p_bar", "psi", 1000.0, 68.9475729316836),  # 1000 × 6894.757293168 Pa
        ("p_p_bar", "PSI", 14.503773773, 1.0),  # 1 bar = 14.503773773 psi
        ("p_p_bar", "kPa", 250.0, 2.5),
        ("p_p_bar", "MPa", 3.1, 31.0),
        ("p_p_bar", "Pa", 2.0e5, 2.0),
        ("p_p_bar", "bara", 11.01325, 10.0),  # absolute -> gauge
        ("p_p_bar", "psia", 14.695948775, 0.0),  # one standard atmosphere, absolute
        ("q_p_lpm", "L/min", 1500.0, 1500.0),
        ("q_p_lpm", "gpm", 100.0, 378.5411784),  # US gallon = 3.785411784 L
        ("q_p_lpm", "L/s", 25.0, 1500.0),
        ("q_p_lpm", "m³/s", 0.025, 1500.0),
        ("q_c_lpm", "m3/min", 1.5, 1500.0),
        ("q_c_lpm", "M3/MIN", 1.5, 1500.0),
        ("q_c_lpm", "m3/h", 90.0, 1500.0),
        ("q_c_lpm", "bbl/min", 10.0, 1589.87294928),  # 42 US gallons
        ("u_c_pct", "%", 40.0, 40.0),
        ("u_c_pct", "fraction", 0.4, 40.0),
        ("time_s", "ms", 2500.0, 2.5),
        ("time_s", "min", 1.5, 90.0),
        ("time_s", "h", 0.5, 1800.0),
    ],
)
def test_conversion_matches_hand_value(column, unit, value, expected):
    assert units.conversion(column, unit).apply(np.array([value]))[0] == pytest.approx(
        expected, rel=1e-9, abs=1e-7
    )  # hand values to 8-9 digits


def test_unknown_unit_or_quantity_gives_none():
    assert units.conversion("p_p_bar", "gpm") is None  # a flow unit for a pressure
    assert units.conversion("comment", "bar") is None  # no unit suffix
    assert units.is_timestamp("ISO8601") and not units.is_timestamp("s")
    assert "psi" in units.known_units("p_c_bar") and "iso8601" in units.known_units("time_s")

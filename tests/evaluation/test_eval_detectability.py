"""The smallest-detectable-magnitude rule on hand-made P_D curves."""

import math

import pytest

from drilldiag.evaluation.detectability import smallest_detectable


def test_linear_interpolation_at_the_crossing():
    d = smallest_detectable([10, 20, 40, 80], [0.1, 0.5, 0.95, 1.0], target=0.9)
    assert d.bound == "interpolated"
    assert d.magnitude == pytest.approx(20 + (0.9 - 0.5) / (0.95 - 0.5) * 20)


def test_a_lucky_small_magnitude_does_not_count_when_a_larger_one_fails():
    d = smallest_detectable([80, 10, 20, 40], [1.0, 0.95, 0.6, 0.9])
    assert d.bound == "interpolated"
    assert d.magnitude == pytest.approx(20 + (0.9 - 0.6) / (0.9 - 0.6) * 20)  # = 40, P_D(40) = 0.9 exactly


def test_bounds_when_the_grid_is_too_coarse():
    low = smallest_detectable([10, 20], [0.92, 1.0])
    assert low.bound == "at or below" and low.magnitude == 10 and low.label("lpm") == "≤ 10 lpm"
    high = smallest_detectable([10, 20], [0.2, 0.85])
    assert high.bound == "above" and math.isnan(high.magnitude) and high.label() == "not reached"

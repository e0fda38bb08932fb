"""The pumps-off volume balance (pipeline/connections.py) on synthetic samples with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag import load_well
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.connections import ConnectionCheck, ConnectionSettings, WellCompliance

DT = 0.1
OFF, ON = rigstate.PUMPS_OFF, rigstate.CIRCULATING


@pytest.fixture(scope="module")
def compliance():
    return WellCompliance.of(load_well(), bit_pressure=True, n_annulus=4)


def _sample(p_bar: float, q_c: float, q_p: float = 0.0) -> dict[str, float]:
    names = ("p_p_bar", "p_d_bar", "p_a1_bar", "p_a2_bar", "p_a3_bar", "p_a4_bar", "p_c_bar")
    return {"q_p_lpm": q_p, "q_c_lpm": q_c, "q_bpp_lpm": 0.0, **dict.fromkeys(names, p_bar)}


def _run(check, pressures, returns, state=OFF):
    return [check.push(_sample(p, q), state) for p, q in zip(pressures, returns, strict=True)]


def test_the_compliance_is_v_over_beta_of_the_drillstring_and_the_annulus(compliance):
    """Default well: V_d = π/4·0.124²·1400 m³ at β 19000 bar, V_a = π/4·0.155²·1400 m³ at 18500 bar."""
    assert compliance.drillstring_l_per_bar == pytest.approx(1000 * np.pi / 4 * 0.124**2 * 1400 / 19000)
    assert compliance.annulus_l_per_bar == pytest.approx(1000 * np.pi / 4 * 0.155**2 * 1400 / 18500)


def test_pressure_falling_with_no_returns_is_a_loss_of_the_volume_it_releases(compliance):
    """Closed form: every pressure falling at 0.3 bar/s with q_c = 0 is a loss of 60·C·0.3 L/min."""
    check = ConnectionCheck(ConnectionSettings(first_hold_off_s=5.0), compliance, DT)
    n = 200
    decisions = _run(check, 14.0 - 0.3 * DT * np.arange(n), np.zeros(n))
    c = compliance.drillstring_l_per_bar + compliance.annulus_l_per_bar
    # Nothing before the hold-off; then a loss of the released volume rate.
    assert not any(d.alarm for d in decisions[:50])
    last = decisions[-1]
    assert last.alarm and last.incident == "lost_circulation"
    assert last.magnitude == pytest.approx(60.0 * c * 0.3, rel=1e-9)


def test_returns_against_steady_pressures_are_an_influx_of_their_rate(compliance):
    check = ConnectionCheck(ConnectionSettings(first_hold_off_s=5.0), compliance, DT)
    decisions = _run(check, np.full(200, 14.0), np.full(200, 40.0))
    assert decisions[-1].incident == "gas_influx"
    assert decisions[-1].magnitude == pytest.approx(40.0, rel=1e-12)


def test_the_compression_flow_back_balances_and_small_imbalances_are_below_the_limit(compliance):
    """Returns equal to what the falling pressures release (a flow-back) are no incident; nor are
    returns 14 L/min over it (the limit is 15)."""
    c = compliance.drillstring_l_per_bar + compliance.annulus_l_per_bar
    for extra in (0.0, 14.0):
        check = ConnectionCheck(ConnectionSettings(first_hold_off_s=0.0), compliance, DT)
        decisions = _run(check, 16.0 - 0.05 * DT * np.arange(300), np.full(300, 60 * c * 0.05 + extra))
        assert not any(d.alarm for d in decisions)
        assert check.watching


def test_the_check_watches_only_with_the_pumps_off_and_restarts_at_each_stop(compliance):
    check = ConnectionCheck(ConnectionSettings(first_hold_off_s=0.0), compliance, DT)
    assert not any(d.alarm for d in _run(check, np.full(100, 14.0), np.full(100, 40.0), state=ON))
    assert not check.watching
    # A pump still turning (above the alarm limit) in pumps_off is not watched either.
    check.push(_sample(14.0, 40.0, q_p=100.0), OFF)
    assert not check.watching
    # The 3 s window (30 samples) must fill again after the stop.
    decisions = _run(check, np.full(40, 14.0), np.full(40, 40.0))
    assert [d.alarm for d in decisions].index(True) == 29


def test_the_hold_off_is_the_fingerprint_of_earlier_incident_free_stops(compliance):
    """Before any stop: first_hold_off_s. A stop that begins with 10 L/min of unbalanced returns for 4 s:
    the 3 s mean (30 samples) stays beyond the ±7.5 L/min band while 23 or more of its samples lie in
    those 4 s, i.e. up to sample 46 (4.6 s); from 4.7 s it stays within the band, so the flow-back took
    4.7 s and the hold-off is 4.7 s + the 3 s window. A stop that raised an alarm is not a fingerprint,
    nor is the pumps' restart (unbalanced returns late in a stop do not lengthen the hold-off)."""
    check = ConnectionCheck(ConnectionSettings(), compliance, DT)
    assert check.hold_off_s == 30.0
    returns = np.r_[np.full(40, 10.0), np.zeros(260), np.full(20, -20.0)]
    _run(check, np.full(320, 14.0), returns)
    _run(check, [14.0], [0.0], state=ON)
    assert check.hold_off_s == pytest.approx(4.7 + 3.0, abs=1e-6)
    _run(check, np.full(600, 14.0), np.full(600, 40.0))  # an influx: not a fingerprint
    _run(check, [14.0], [0.0], state=ON)
    assert check.hold_off_s == pytest.approx(4.7 + 3.0, abs=1e-6)

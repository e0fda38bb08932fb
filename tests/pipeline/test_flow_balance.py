"""drilldiag/pipeline/flow_balance.py: losses and influxes seen through pump ramps, settling and
re-referencing (docs/method.md "Detection through transients").

The documented values are written here as docs/method.md states them (a 3 s mean, 15 L/min + 1 % of the
pump flow), never read from the settings class.
"""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag.pipeline import rigstate
from drilldiag.pipeline.account import monitored_fraction, monitoring_note
from drilldiag.pipeline.decision import DecisionTrace
from drilldiag.pipeline.flow_balance import FlowBalanceSettings, check_flow_balance, combined

DT = 0.1


def _run(deviation, q_p, state):
    n = len(deviation)
    return check_flow_balance(
        np.asarray(deviation, float),
        np.full(n, float(q_p)),
        np.asarray(state, dtype=object),
        FlowBalanceSettings(),
        DT,
    )


def test_a_3_s_mean_beyond_15_lpm_plus_1_percent_of_the_flow_is_a_loss_or_an_influx():
    """Against a brute-force 3 s running mean: alarm exactly where |mean| > 15 + 0.01·q_p."""
    rng = np.random.default_rng(3)
    n = 600
    for sign, kind in ((-1.0, "lost_circulation"), (1.0, "gas_influx")):
        deviation = rng.normal(0.0, 2.0, n)
        deviation[300:] += sign * np.linspace(0.0, 60.0, n - 300)  # a loss (influx) growing over 30 s
        trace, watching = _run(deviation, 1000.0, [rigstate.PUMP_RAMP] * n)
        mean = np.full(n, np.nan)
        for k in range(29, n):
            mean[k] = deviation[k - 29 : k + 1].mean()  # 3 s at 10 Hz
        expected = np.abs(mean) > 15.0 + 0.01 * 1000.0
        assert np.array_equal(trace.alarm, expected)
        assert watching.all()
        assert set(trace.incident[trace.alarm]) == {kind}
        assert np.allclose(trace.magnitude[trace.alarm], np.abs(mean[trace.alarm]))
        assert not trace.position.any()


def test_the_flow_balance_watches_only_where_the_glrts_are_off_and_restarts_its_mean():
    n = 400
    state = np.array(
        [rigstate.CIRCULATING] * 100
        + [rigstate.SETTLING] * 100
        + [rigstate.PUMPS_OFF] * 50
        + [rigstate.RE_REFERENCING] * 150,
        dtype=object,
    )
    deviation = np.full(n, -100.0)
    deviation[200:250] = np.nan  # pumps off: no deviation
    trace, watching = _run(deviation, 500.0, state)
    assert np.array_equal(watching, np.isin(state, [rigstate.SETTLING, rigstate.RE_REFERENCING]))
    # A full 3 s window is needed after each start: 29 quiet samples, then the alarm.
    assert np.array_equal(np.flatnonzero(trace.alarm), np.r_[129:200, 279:400])


def test_glrt_decisions_win_and_the_flow_balance_fills_in_where_they_are_off():
    n = 4
    glrt = DecisionTrace(
        np.array([True, False, False, False]),
        np.array(["washout", "", "", ""], dtype=object),
        np.array([2, 0, 0, 0]),
        np.array([80.0, np.nan, np.nan, np.nan]),
        (("x",), (), (), ()),
        np.array([4.0, np.nan, np.nan, np.nan]),
    )
    balance = DecisionTrace(
        np.array([True, True, False, False]),
        np.array(["lost_circulation"] * 2 + [""] * 2, dtype=object),
        np.zeros(n, dtype=int),
        np.array([40.0, 41.0, np.nan, np.nan]),
        ((),) * n,
        np.full(n, np.nan),
    )
    both = combined(glrt, balance)
    assert both.alarm.tolist() == [True, True, False, False]
    assert both.incident.tolist() == ["washout", "lost_circulation", "", ""]
    assert both.position.tolist() == [2, 0, 0, 0]
    assert both.magnitude[:2].tolist() == [80.0, 41.0]
    assert both.alternatives[0] == ("x",)
    assert both.position_margin[0] == 4.0 and np.isnan(
        both.position_margin[1]
    )  # no margin without a position


def test_monitored_fraction_counts_what_the_flow_balance_watched():
    """docs/contracts.md §5: the share of the pumps-on time with detection on (GLRTs or flow balance)."""
    time = np.arange(0.0, 100.0, 1.0)
    state = np.array(
        ["pumps_off"] * 20 + ["pump_ramp"] * 10 + ["settling"] * 10 + ["circulating"] * 60, dtype=object
    )
    monitoring = state != "pumps_off"
    monitoring[20:25] = False  # the first 3 s window after the restart
    assert monitored_fraction(state) == pytest.approx(60 / 80)
    assert monitored_fraction(state, monitoring) == pytest.approx(75 / 80)
    assert monitoring_note(time, state, monitoring) == (
        "monitoring was off for 25.0 % of the log (25 s of 1 min 40 s): pumps off 20 s, pump ramps 5 s; "
        "the flow balance alone watched 15 s of pump ramps, settling and re-referencing"
    )


def test_after_a_sensor_fault_the_flow_balance_waits_for_circulating():
    """The settling and re-referencing after a fault are not a pump transient: the check stays off
    until the next circulating sample, then watches the next ramp again."""
    state = np.array(
        [rigstate.SENSOR_FAULT] * 10
        + [rigstate.SETTLING] * 50
        + [rigstate.CIRCULATING] * 10
        + [rigstate.PUMP_RAMP] * 50,
        dtype=object,
    )
    trace, watching = _run(np.full(len(state), -100.0), 500.0, state)
    assert not watching[:70].any() and watching[70:].all()
    assert not trace.alarm[:70].any() and trace.alarm[70:].any()

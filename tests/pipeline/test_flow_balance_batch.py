"""drilldiag/pipeline/flow_balance.py: the vectorised batch check is the causal stream, bit for bit.

``check_flow_balance`` (a whole log at once) and ``FlowBalanceCheck.push`` (one sample at a time, as live
monitoring runs it) must give the same decisions: same alarms, types and magnitudes to the last bit, and
the same watched samples, through every rig state, the wait for circulating after a sensor fault, missing
deviations (NaN) and windows cut short.
"""

from __future__ import annotations

import numpy as np
import pytest

from drilldiag.pipeline import rigstate
from drilldiag.pipeline.flow_balance import FlowBalanceCheck, FlowBalanceSettings, check_flow_balance
from drilldiag.pipeline.results import compact_names

STATES = (
    rigstate.CIRCULATING,
    rigstate.PUMP_RAMP,
    rigstate.SETTLING,
    rigstate.RE_REFERENCING,
    rigstate.PUMPS_OFF,
    rigstate.SENSOR_FAULT,
)


def _log(seed: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """States in runs of 1-80 samples, deviations near the limit of either sign, some NaN."""
    rng = np.random.default_rng(seed)
    runs = rng.integers(1, 80, size=n)
    state = np.repeat(rng.choice(STATES, size=n), runs)[:n]
    deviation = rng.normal(0.0, 12.0, n) + np.repeat(rng.choice([-30.0, 0.0, 30.0], size=n), runs)[:n]
    deviation[rng.random(n) < 0.01] = np.nan
    q_p = rng.uniform(0.0, 1500.0, n)
    q_p[rng.random(n) < 0.005] = np.nan
    return deviation, q_p, np.asarray(state, dtype=str)


@pytest.mark.parametrize(
    ("seed", "window_s", "dt"), [(1, 3.0, 0.1), (2, 3.0, 0.1), (3, 0.5, 0.1), (4, 3.0, 1.0)]
)
def test_batch_equals_the_stream_exactly(seed, window_s, dt):
    deviation, q_p, state = _log(seed, 20_000)
    settings = FlowBalanceSettings(window_s=window_s)
    trace, watching = check_flow_balance(deviation, q_p, state, settings, dt)
    check = FlowBalanceCheck(settings, dt)
    decisions, watched = [], []
    for d, q, s in zip(deviation, q_p, state, strict=True):
        decisions.append(check.push(float(d), float(q), str(s)))
        watched.append(check.watching)
    assert trace.alarm.any() and (~trace.alarm).any()  # both outcomes are exercised
    assert {"lost_circulation", "gas_influx"} <= set(trace.incident)
    np.testing.assert_array_equal(watching, watched)
    np.testing.assert_array_equal(trace.alarm, [d.alarm for d in decisions])
    np.testing.assert_array_equal(trace.incident, [d.incident for d in decisions])
    # Bit for bit, NaN where no alarm (assert_array_equal treats NaN as equal to NaN).
    np.testing.assert_array_equal(trace.magnitude, [d.magnitude for d in decisions])
    np.testing.assert_array_equal(trace.position, 0)
    # The rig state as the pipeline holds it (one-byte codes) gives the same decisions.
    compact, compact_watching = check_flow_balance(deviation, q_p, compact_names(state), settings, dt)
    np.testing.assert_array_equal(compact_watching, watching)
    np.testing.assert_array_equal(compact.magnitude, trace.magnitude)
    np.testing.assert_array_equal(compact.incident, trace.incident)


def test_an_empty_log_gives_empty_traces():
    trace, watching = check_flow_balance(
        np.zeros(0), np.zeros(0), np.zeros(0, dtype=str), FlowBalanceSettings(), 0.1
    )
    assert len(trace.alarm) == len(watching) == len(trace.incident) == 0

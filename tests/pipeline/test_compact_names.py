"""drilldiag/pipeline/results.py: the rig state and the isolated type held as one-byte codes decode to the
names the pipeline held before (``'<U…'`` string arrays), and read the same way.

A day at 10 Hz holds its rig states in 0.9 MB instead of 48 MB; nothing that reads them may change: every
element, every ``== name`` mask and the names as an array must be those of the string array.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from drilldiag.logs import columns
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.front_end import observer_ok, raw_channels
from drilldiag.pipeline.results import compact_codes, compact_names, name_in
from drilldiag.vocabulary import INCIDENT_TYPES


def _reads_as(compact, names: np.ndarray) -> None:
    """Every way the pipeline and the dashboard read a per-sample name gives the string array's answer."""
    assert compact.codes.dtype == np.int8 and len(compact) == len(names)
    np.testing.assert_array_equal(np.asarray(compact, dtype=str), names)
    assert list(compact) == names.tolist()
    for name in (*rigstate.RIG_STATES, *INCIDENT_TYPES, "", "not_a_name"):
        np.testing.assert_array_equal(compact == name, names == name)
        np.testing.assert_array_equal(name_in(compact, (name, "not_a_name")), np.isin(names, (name,)))
        np.testing.assert_array_equal(compact != name, names != name)
    for k in (0, len(names) // 2, len(names) - 1):
        assert compact[k] == names[k] and isinstance(compact[k], str)
    np.testing.assert_array_equal(
        name_in(compact, rigstate.TRANSIENT_STATES), np.isin(names, rigstate.TRANSIENT_STATES)
    )
    rows = slice(len(names) // 3, 2 * len(names) // 3)
    np.testing.assert_array_equal(np.asarray(compact[rows], dtype=str), names[rows])


def test_every_rig_state_and_incident_type_decodes_to_its_name():
    rng = np.random.default_rng(0)
    for vocabulary in (rigstate.RIG_STATES, ("", *INCIDENT_TYPES)):
        names = np.asarray(vocabulary)[rng.integers(0, len(vocabulary), 5000)]
        _reads_as(compact_names(names), names)


def test_states_compacted_from_their_codes_are_those_compacted_from_their_names():
    rng = np.random.default_rng(1)
    for used in ((0, 1, 2, 3, 4, 5), (4, 0, 2), (3,)):  # every state, some (out of order), one
        codes = np.asarray(used)[rng.integers(0, len(used), 3000)]
        names = np.asarray(rigstate.RIG_STATES)[codes]
        from_codes = compact_codes(codes, rigstate.RIG_STATES)
        pd.testing.assert_extension_array_equal(from_codes, compact_names(names))
        assert list(from_codes.categories) == list(compact_names(names).categories)
        _reads_as(from_codes, names)


def test_the_diagnosis_rig_state_decodes_to_the_classifiers_names(calibrated, loss_log, diagnosis):
    """The run's compact rig state against the state machine's string array of the same samples (what
    the front end held before), recomputed from the diagnosis's own estimates."""
    _, calibration = calibrated
    ok = observer_ok(
        diagnosis.estimates["adapting"].to_numpy(dtype=bool),
        raw_channels(diagnosis.estimates, calibration.sensor_layout),
    )
    names = rigstate.classify(
        loss_log.column(columns.PUMP_FLOW),
        ok,
        calibration.rig,
        loss_log.sample_period_s,
        loss_log.column(columns.BACKPRESSURE_PUMP_FLOW),
    )
    assert len(set(names)) >= 3  # the start-up walks through settling and re-referencing
    _reads_as(diagnosis.rig_state, names)
    assert diagnosis.isolated_type.codes.dtype == np.int8
    assert set(diagnosis.isolated_type) - {""} <= set(INCIDENT_TYPES)
    assert np.any(diagnosis.isolated_type == "lost_circulation")  # the shared log's loss

"""drilldiag/pipeline/front_end.py: the noise ratio held as its steps is the tracker's, sample by sample.

``track`` keeps the noise ratio in force at each sample as the samples where it changes (it changes only
when a re-reference is accepted), not one row per sample. Against the brute force — the tracker's
``noise`` read after every push — every sample's ratio must be the same numbers.
"""

from __future__ import annotations

import numpy as np
import pytest
from reference_models import flat_reference_model

from drilldiag.pipeline import rigstate
from drilldiag.pipeline.front_end import NoiseSteps, track
from drilldiag.pipeline.reference import ReferenceSettings, ReferenceTracker

DT = 0.1


def _operation(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Plateaus of circulation at several flows, each after a re-reference, with noise of changing size."""
    rng = np.random.default_rng(seed)
    model = flat_reference_model(1e-3)
    raw, q, state = [], [], []
    for flow, spread in ((1000.0, 1.0), (1300.0, 3.0), (800.0, 0.5), (1000.0, 2.0)):
        n_ref, n_run = 300, 700
        base = np.array(model.theta_bar) * (flow / 1000.0) ** 2
        base[3] = model.dq_per_q * flow
        raw.append(base + rng.normal(0.0, 1e-3 * spread, (n_ref + n_run, 5)))
        q += [flow] * (n_ref + n_run)
        state += [rigstate.PUMP_RAMP] * 20 + [rigstate.RE_REFERENCING] * (n_ref - 20)
        state += [rigstate.CIRCULATING] * n_run
    return np.vstack(raw), np.asarray(q), np.asarray(state)


@pytest.mark.parametrize("seed", [0, 1])
def test_the_noise_steps_are_the_trackers_ratio_at_every_sample(seed):
    raw, q, state = _operation(seed)
    model, settings = flat_reference_model(1e-3), ReferenceSettings()
    _, noise, _ = track(raw, q, state, model, settings, DT)
    tracker = ReferenceTracker(model, settings, DT)
    brute = []
    for r, qk, s in zip(raw, q, state, strict=True):
        tracker.push(r, float(qk), str(s))
        brute.append(tracker.noise.copy())
    brute = np.array(brute)
    assert len(noise) == len(brute)
    changes = 1 + np.flatnonzero(np.any(brute[1:] != brute[:-1], axis=1))
    assert len(changes) >= 1 and set(changes) <= set(noise.starts)  # a step wherever the ratio changed
    np.testing.assert_array_equal(noise.to_array(), brute)
    for k in (0, 299, 300, 1299, 1300, len(brute) - 1, -1):
        np.testing.assert_array_equal(noise[k], brute[k])


def test_a_sample_outside_the_trace_is_an_error():
    steps = NoiseSteps(np.array([0, 3]), np.array([[1.0], [2.0]]), 5)
    assert steps[2] == 1.0 and steps[3] == 2.0 and steps[4] == 2.0
    with pytest.raises(IndexError, match="sample 5 outside a trace of 5"):
        steps[5]

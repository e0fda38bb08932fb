"""The rig-state machine one sample at a time gives the batch classification, sample for sample.

Both run the one compiled machine (rigstate._advance); the streaming form carries its memory between
calls of one sample each, so this checks that nothing of it is lost between them.
"""

from __future__ import annotations

import numpy as np

from drilldiag.pipeline import rigstate


def test_pushing_one_sample_at_a_time_gives_the_batch_states():
    rng = np.random.default_rng(4)
    n = 4000
    q = np.repeat([0.0, 900.0, 1300.0, 0.0, 700.0, 1250.0, 1200.0, 100.0], n // 8)
    q = np.convolve(q, np.ones(40) / 40, mode="same") + rng.normal(0, 2.0, n) + np.linspace(0, 60, n)
    q[rng.random(n) < 0.003] = np.nan  # a missing value counts as no flow
    bpp = np.where(np.arange(n) > n // 2, 250.0, 0.0) + rng.normal(0, 1.0, n)
    ok = rng.random(n) > 0.002
    settings = rigstate.RigStateSettings(settle_s=5.0, reference_s=5.0)
    batch = rigstate.classify(q, ok, settings, 0.1, bpp)
    machine = rigstate.RigStateMachine(settings, 0.1)
    streamed = [machine.push(float(a), bool(o), float(b)) for a, o, b in zip(q, ok, bpp, strict=True)]
    assert list(batch) == streamed
    assert set(streamed) == set(rigstate.RIG_STATES) - {rigstate.SENSOR_FAULT}  # every path walked

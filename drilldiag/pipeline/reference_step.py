"""The reference tracker's arithmetic on a circulating sample (:meth:`ReferenceTracker.push
<drilldiag.pipeline.reference.ReferenceTracker.push>`), compiled: one call instead of two dozen numpy
operations on arrays of seven values, at every sample of a log.

The residual x = (θ̂ − μ) / (scale · noise) with μ = prediction + drift + plateau offset, the 30 s
average's update, the change-pending test, and the drift's update where no change is pending: the same
operations in the same order as the numpy expression they replace, element by element, so the
numbers are identical (tests/pipeline/test_reference_step.py).
"""

from __future__ import annotations

import math

import numpy as np

from drilldiag.compiled import compiled


@compiled
def circulating_residual(
    raw: np.ndarray,
    predicted: np.ndarray,
    drift: np.ndarray,
    plateau: np.ndarray,
    scale: np.ndarray,
    noise: np.ndarray,
    short: np.ndarray,
    short_sigma: np.ndarray,
    friction: np.ndarray,
    short_gain: float,
    pending_sigmas: float,
    offset_variance: float,
    drift_gain: float,
    friction_weight: float,
) -> np.ndarray:  # pragma: no cover - compiled
    """x of one circulating sample; updates ``short`` (the 30 s average of x) and ``drift`` in place.

    ``predicted``, ``scale``: the calibrated prediction and the residual's divisor at this sample's pump
    flow (:class:`~drilldiag.pipeline.reference.ReferenceModel`); ``friction``: which channels are
    friction parameters (their drift learns at ``friction_weight``, Δq̂'s at 1); ``short_gain``,
    ``drift_gain``: the two averages' gains per sample; a change is pending where |short| exceeds
    pending_sigmas · short_sigma · √(1 + offset_variance).
    """
    n = len(raw)
    deviation = np.empty(n)
    x = np.empty(n)
    for i in range(n):
        deviation[i] = raw[i] - (predicted[i] + drift[i] + plateau[i])
        x[i] = deviation[i] / (scale[i] * noise[i])
        short[i] += short_gain * (x[i] - short[i])
    root = math.sqrt(1.0 + offset_variance)
    for i in range(n):
        if abs(short[i]) > pending_sigmas * short_sigma[i] * root:
            return x
    for i in range(n):
        weight = friction_weight if friction[i] else 1.0
        drift[i] += drift_gain * weight * deviation[i]
    return x

"""Detectability: the smallest incident magnitude detected with P_D ≥ target (0.9 by default).

Rule (stated in docs/evaluation.md too): on the magnitude grid m_1 < … < m_K with measured P_D(m_k),
find the smallest k such that P_D(m_j) ≥ target for *every* j ≥ k (a magnitude counts only when all
larger ones are detected as well, so one lucky small magnitude cannot set the figure). Then

- k = 1: the figure is m_1 and it is only an upper bound ("≤ m_1": the grid does not go low enough);
- no such k: the target is not reached on the grid ("> m_K", reported as NaN);
- otherwise linear interpolation of P_D between (m_{k−1}, P_D(m_{k−1})) and (m_k, P_D(m_k)) at the target.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Detectable:
    """The smallest detectable magnitude and how far to trust it."""

    magnitude: float  # NaN when the target is not reached on the grid
    bound: str  # "interpolated", "at or below" (grid starts too high) or "above" (never reached)

    def label(self, unit: str = "") -> str:
        unit = f" {unit}" if unit else ""
        if self.bound == "above":
            return "not reached"
        prefix = "≤ " if self.bound == "at or below" else ""
        return f"{prefix}{self.magnitude:.3g}{unit}"


def smallest_detectable(
    magnitudes: Sequence[float], detection_probability: Sequence[float], target: float = 0.9
) -> Detectable:
    """Apply the module's rule; magnitudes need not be sorted, NaN probabilities count as not detected."""
    m = np.asarray(magnitudes, dtype=float)
    p = np.nan_to_num(np.asarray(detection_probability, dtype=float), nan=0.0)
    if m.size == 0:
        return Detectable(float("nan"), "above")
    order = np.argsort(m)
    m, p = m[order], p[order]
    ok = p >= target
    # all_above[k]: every magnitude from k upward reaches the target.
    all_above = np.flip(np.logical_and.accumulate(np.flip(ok)))
    if not all_above.any():
        return Detectable(float("nan"), "above")
    k = int(np.argmax(all_above))
    if k == 0:
        return Detectable(float(m[0]), "at or below")
    m0, m1, p0, p1 = m[k - 1], m[k], p[k - 1], p[k]
    return Detectable(float(m0 + (target - p0) * (m1 - m0) / (p1 - p0)), "interpolated")

"""White-filtering of the parameter estimates before the GLRT (the paper's third-order filter).

The observer's estimates Θ are coloured (strongly autocorrelated), while eq. 14 assumes independent
samples. Each channel c is whitened by its own AR(3) prediction error filter fitted on H0 data:

    e_c(k) = x_c(k) − b_c − Σᵢ₌₁³ a_c,i · x_c(k−i)

with (b_c, a_c) the least-squares AR(3) fit with intercept (statsmodels ``AutoReg(lags=3, trend="c")``).

Why per channel and not a VAR(3). Isolation reads the *direction* of the mean change of the whitened
vector and compares it with incident signatures. A per-channel filter maps a persistent mean step
δ = (δ₁..δ_p) after the onset transient to (g₁δ₁, …, g_pδ_p), with the known per-channel gain
g_c = 1 − Σᵢ a_c,i (``mean_step_gain``): each output channel still belongs to one parameter, and the
signature direction is recovered exactly by dividing by g. A VAR mixes channels, (I − ΣAᵢ)δ, so the
step direction rotates by a matrix estimated from noisy H0 data, and an output channel no longer means
one parameter. The contemporaneous correlation that the VAR would also capture is not lost: the GLRT's
scale matrix S (fitted on the whitened residuals) carries it. What is given up is lagged
cross-correlation between channels; check it on real H0 residuals (cross-correlograms) before relying
on the independence assumption of eq. 14.

Note what whitening does to a persistent step: after the onset it shrinks to δ(1 − Σaᵢ), five times
smaller when Σaᵢ = 0.8, so detection leans on the onset transient (the first three samples see more).

Warm start: before the first sample of a segment the process is taken to have sat at its first value
(x(−1) = x(−2) = x(−3) = x(0)), so there is no start-up transient from a zero state.

Missing samples: a NaN in channel c (e.g. the observer was frozen) gives NaN output for c there, and
channel c's filter restarts with the same warm start at the next finite sample. A NaN is never
propagated through the filter's memory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drilldiag.errors import CalibrationError
from drilldiag.masks import true_runs

Segments = tuple[tuple[int, int], ...]


@dataclass(frozen=True)
class WhiteningFilter:
    """Per-channel AR prediction-error filters: ``intercept`` b (p,), ``coefficients`` a (p, order)."""

    intercept: np.ndarray
    coefficients: np.ndarray

    @property
    def order(self) -> int:
        return self.coefficients.shape[1]

    @property
    def mean_step_gain(self) -> np.ndarray:
        """1 − Σᵢ aᵢ per channel: a persistent mean step δ leaves the filter as δ·gain after onset."""
        return 1.0 - self.coefficients.sum(axis=1)

    @property
    def mean(self) -> np.ndarray:
        """The H0 process mean b / (1 − Σaᵢ) per channel (±inf for a unit-root channel)."""
        with np.errstate(divide="ignore"):
            return self.intercept / self.mean_step_gain

    @classmethod
    def fit(cls, x_h0: np.ndarray, order: int = 3, segments: Segments | None = None) -> WhiteningFilter:
        """Least-squares AR(order) with intercept per channel on H0 data (n, p).

        Regression rows are only formed where the sample and its ``order`` predecessors are finite
        and in the same segment. Raises CalibrationError when too few such rows remain.
        """
        x = _as_2d(x_h0)
        if int(order) != order or order < 1:
            raise CalibrationError(f"whitening: order must be a positive integer, got {order}")
        n, p = x.shape
        intercept = np.empty(p)
        coefficients = np.empty((p, order))
        for c in range(p):
            target, design = _regression_rows([x[s:e, c] for s, e in _segments(segments, n)], order)
            if len(target) < 3 * (order + 1):
                raise CalibrationError(
                    f"whitening: channel {c} has only {len(target)} usable H0 rows for an AR({order}) fit; "
                    f"need at least {3 * (order + 1)}"
                )
            if np.ptp(target) == 0:
                raise CalibrationError(f"whitening: channel {c} is constant over the H0 interval")
            beta, *_ = np.linalg.lstsq(design, target, rcond=None)
            intercept[c], coefficients[c] = beta[0], beta[1:]
        return cls(intercept=intercept, coefficients=coefficients)

    def apply(self, x: np.ndarray, segments: Segments | None = None) -> np.ndarray:
        """Whitened residuals (n, p), causal; each segment [start, stop) restarts with a warm start."""
        x = _as_2d(x)
        if x.shape[1] != len(self.intercept):
            raise CalibrationError(
                f"whitening: filter has {len(self.intercept)} channels, data has {x.shape[1]}"
            )
        out = np.full_like(x, np.nan)
        for s, e in _segments(segments, len(x)):
            for c in range(x.shape[1]):
                for a, b in true_runs(np.isfinite(x[s:e, c])):
                    out[s + a : s + b, c] = self._filter_run(x[s + a : s + b, c], c)
        return out

    def _filter_run(self, run: np.ndarray, c: int) -> np.ndarray:
        padded = np.concatenate((np.full(self.order, run[0]), run))
        e = run - self.intercept[c]
        for i in range(1, self.order + 1):
            e = e - self.coefficients[c, i - 1] * padded[self.order - i : len(padded) - i]
        return e

    def stream(self) -> WhiteningStream:
        """A streaming form: ``push(row) -> row``, the same numbers as :meth:`apply`."""
        return WhiteningStream(self)


class WhiteningStream:
    """Sample-by-sample :class:`WhiteningFilter`; call ``reset()`` at each segment start."""

    def __init__(self, whitening: WhiteningFilter) -> None:
        self._filter = whitening
        self.reset()

    def reset(self) -> None:
        """Restart every channel: the next finite sample sets its warm start."""
        p = len(self._filter.intercept)
        self._history = np.zeros((self._filter.order, p))  # row i−1 holds x(k−i)
        self._fresh = np.ones(p, dtype=bool)

    def push(self, row: np.ndarray) -> np.ndarray:
        """Whiten one sample (p,); NaN channels give NaN and restart."""
        row = np.asarray(row, dtype=float).ravel()
        finite = np.isfinite(row)
        start = finite & self._fresh
        self._history[:, start] = row[start]
        e = row - self._filter.intercept
        for i in range(self._filter.order):
            e = e - self._filter.coefficients[:, i] * self._history[i]
        self._history[1:] = self._history[:-1].copy()
        self._history[0] = np.where(finite, row, 0.0)
        self._fresh = ~finite
        return np.where(finite, e, np.nan)


def _as_2d(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2:
        raise CalibrationError(f"whitening: expected an (n, p) array, got shape {x.shape}")
    return x


def _segments(segments: Segments | None, n: int) -> Segments:
    if segments is None:
        return ((0, n),)
    for s, e in segments:
        if not 0 <= s <= e <= n:
            raise CalibrationError(f"whitening: segment [{s}, {e}) is outside the {n} rows")
    return tuple((int(s), int(e)) for s, e in segments)


def _regression_rows(chunks: list[np.ndarray], order: int) -> tuple[np.ndarray, np.ndarray]:
    """AutoReg's regression: x(k) on [1, x(k−1), …, x(k−order)] within each finite run."""
    targets, designs = [], []
    for v in chunks:
        for a, b in true_runs(np.isfinite(v)):
            run = v[a:b]
            if len(run) <= order:
                continue
            lags = [run[order - i : len(run) - i] for i in range(1, order + 1)]
            designs.append(np.column_stack([np.ones(len(run) - order), *lags]))
            targets.append(run[order:])
    if not targets:
        return np.empty(0), np.empty((0, order + 1))
    return np.concatenate(targets), np.vstack(designs)

"""Causal running statistics of one channel, shared by the noise measurement and the rules."""

from __future__ import annotations

import numpy as np
import pandas as pd


def trailing_mean(x: np.ndarray, n: int) -> np.ndarray:
    """Mean of samples k-n+1..k (NaN until n finite samples are in the window)."""
    return pd.Series(x).rolling(n, min_periods=n).mean().to_numpy()


def lagged_change(x: np.ndarray, n_smooth: int, n_lag: int) -> np.ndarray:
    """How much the ``n_smooth``-sample trailing mean moved over the last ``n_lag`` samples."""
    smooth = trailing_mean(x, n_smooth)
    out = np.full(len(x), np.nan)
    out[n_lag:] = smooth[n_lag:] - smooth[:-n_lag]
    return out


def largest_lagged_excursion(x: np.ndarray, n_smooth: int, n_lag: int) -> np.ndarray:
    """How far the ``n_smooth``-sample trailing mean went, either way, over the last ``n_lag`` samples
    from where it was ``n_lag`` samples ago (NaN while that is unknown)."""
    smooth = pd.Series(trailing_mean(x, n_smooth))
    span = smooth.rolling(n_lag + 1, min_periods=n_lag + 1)
    anchor = smooth.shift(n_lag)
    return np.fmax(span.max() - anchor, anchor - span.min()).to_numpy()


def median_deviation(x: np.ndarray, n: int) -> np.ndarray:
    """x(k) minus the median of the n samples before it (NaN for the first n)."""
    previous = pd.Series(x).shift(1).rolling(n, min_periods=n).median().to_numpy()
    return x - previous


def hold_runs(x: np.ndarray) -> np.ndarray:
    """At each sample, how many samples in a row (counting it) repeat the one before exactly."""
    same = np.zeros(len(x), dtype=bool)
    same[1:] = x[1:] == x[:-1]
    k = np.arange(len(x))
    return k - np.maximum.accumulate(np.where(same, 0, k))


def robust_sigma(x: np.ndarray) -> float:
    """1.4826 · median absolute deviation of the finite values (the σ of Gaussian noise, outliers aside)."""
    v = x[np.isfinite(x)]
    if len(v) == 0:
        return float("nan")
    return float(1.4826 * np.median(np.abs(v - np.median(v))))


def latch(onset: np.ndarray, hold: np.ndarray) -> np.ndarray:
    """True from each ``onset`` for as long as ``hold`` stays true (a fault lasts while its sign does)."""
    out = np.zeros(len(hold), dtype=bool)
    starts = onset & hold
    k = np.arange(len(hold))
    first = np.where(starts, k, len(hold))
    # The first onset inside each run of ``hold`` switches the rest of that run on.
    run_id = np.cumsum(np.r_[True, hold[1:] != hold[:-1]])
    for rid in np.unique(run_id[starts]):
        in_run = run_id == rid
        out[in_run & (k >= first[in_run].min())] = True
    return out

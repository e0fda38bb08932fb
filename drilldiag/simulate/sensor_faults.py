"""Sensor faults injected into a simulated log frame (drilldiag.sensors is what must catch them): a frozen
channel, a constant reading (0 for a dead flow meter, NaN for a dropout), a drift, one-sample spikes.

Each returns a new frame; times in s, the fault over [start_s, end_s). :func:`as_log` reads the result
as the CLI would read it from a file."""

from __future__ import annotations

import io
from collections.abc import Iterable

import numpy as np
import pandas as pd

from drilldiag.logs import read_log
from drilldiag.logs.log import Log


def _rows(frame: pd.DataFrame, start_s: float, end_s: float) -> np.ndarray:
    t = frame["time_s"].to_numpy()
    return (t >= start_s) & (t < end_s)


def frozen(frame: pd.DataFrame, channel: str, start_s: float, end_s: float) -> pd.DataFrame:
    """The channel holds the value it read just before start_s."""
    out = frame.copy()
    rows = _rows(out, start_s, end_s)
    out.loc[rows, channel] = out[channel].to_numpy()[np.argmax(rows) - 1]
    return out


def constant(frame: pd.DataFrame, channel: str, start_s: float, end_s: float, value: float) -> pd.DataFrame:
    """The channel reads ``value`` (0 for a dead flow meter, NaN for a dropout)."""
    out = frame.copy()
    out.loc[_rows(out, start_s, end_s), channel] = value
    return out


def drifting(
    frame: pd.DataFrame, channel: str, start_s: float, end_s: float, bar_per_min: float
) -> pd.DataFrame:
    """The channel drifts at ``bar_per_min`` from start_s and keeps the offset reached at end_s."""
    out = frame.copy()
    t = out["time_s"].to_numpy()
    after = t >= start_s
    out.loc[after, channel] += bar_per_min * (np.minimum(t[after], end_s) - start_s) / 60.0
    return out


def spiked(frame: pd.DataFrame, channel: str, times_s: Iterable[float], size: float) -> pd.DataFrame:
    """One-sample spikes of ``size`` at the samples nearest ``times_s``."""
    out = frame.copy()
    t = out["time_s"].to_numpy()
    for s in times_s:
        out.loc[int(np.argmin(np.abs(t - s))), channel] += size
    return out


def as_log(frame: pd.DataFrame) -> Log:
    """The frame through the reader, as the CLI would read it from a Parquet file."""
    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    return read_log(buffer.getvalue(), name="injected.parquet")

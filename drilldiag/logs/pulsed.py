"""Downhole channels sent by mud pulse: one fresh value every few seconds, blank or repeated in between.

PWD (and a bit pressure) sent by mud-pulse telemetry arrives every 5-20 s while the surface channels are
logged at 1-10 Hz; the log then holds the channel as blanks between values, or repeats the last value
until the next arrives. Neither is a measurement: interpolating across the blanks, or reading the
repeats, would make fake 10 Hz data. The reader therefore keeps only each such channel's *fresh*
samples (a finite value that differs from the previous finite one, or the first), blanks the rest, and
leaves the channel out of gap bridging and segment splitting; the observer updates the friction
parameters that need the channel when a value arrives (drilldiag.estimation.observer).

A channel is taken as pulsed when the median interval between its fresh samples is longer than the
bridging limit (:func:`drilldiag.logs.validation.bridge_limit_s`): the reader could not bridge it, and a
sensor sampled at the log's rate changes value far more often than that.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from drilldiag.logs import columns


def downhole_columns(names: list[str]) -> list[str]:
    """p_d and the annulus pressures among ``names``: the channels telemetry may send."""
    return [c for c in names if c == columns.BIT_PRESSURE or (c.startswith("p_a") and c.endswith("_bar"))]


def fresh_samples(values: np.ndarray) -> np.ndarray:
    """Rows holding a new value: finite and different from the previous finite value (or the first)."""
    finite = np.isfinite(values)
    idx = np.flatnonzero(finite)
    fresh = np.zeros(len(values), dtype=bool)
    if idx.size:
        v = values[idx]
        fresh[idx] = np.r_[True, v[1:] != v[:-1]]
    return fresh


def find_pulsed(frame: pd.DataFrame, limit_s: float) -> dict[str, float]:
    """Pulsed downhole channels and the median interval between their fresh samples (s)."""
    t = frame[columns.TIME].to_numpy(dtype=float)
    out = {}
    for c in downhole_columns(list(frame.columns)):
        fresh = fresh_samples(frame[c].to_numpy(dtype=float))
        if np.count_nonzero(fresh) >= 2:
            interval = float(np.median(np.diff(t[fresh])))
            if interval > limit_s:
                out[c] = interval
    return out


def keep_fresh(frame: pd.DataFrame, pulsed: dict[str, float], file: str) -> tuple[pd.DataFrame, list[str]]:
    """Blank every sample of the pulsed channels but the fresh ones; the notice says so per channel."""
    out = frame.copy(deep=False)  # copy-on-write: only the blanked columns become new arrays
    notices = []
    for c, interval in pulsed.items():
        values = out[c].to_numpy(dtype=float)
        fresh = fresh_samples(values)
        out[c] = np.where(fresh, values, np.nan)
        notices.append(
            f"{file}: column {c} has a new value every {interval:g} s (median; {int(fresh.sum())} values): "
            "read as mud-pulse telemetry, its own samples kept and used as they arrive, the rows between "
            "left blank (not interpolated)"
        )
    return out, notices

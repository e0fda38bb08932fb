"""Downhole channels sent by mud pulse: one fresh value every few seconds, blank or repeated in between.

PWD (and a bit pressure) sent by mud-pulse telemetry arrives every 5-20 s while the surface channels are
logged at 1-10 Hz; the log then holds the channel as blanks between values, or repeats the last value
until the next arrives. Neither is a measurement: interpolating across the blanks, or reading the
repeats, would make fake 10 Hz data. The reader therefore keeps only each such channel's *fresh*
samples (a finite value that differs from the previous finite one, or the first), blanks the rest, and
leaves the channel out of gap bridging and segment splitting. The GLRTs then read only the channels
sampled at the log's rate (:meth:`drilldiag.logs.log.Log.at_log_rate`): they take every row as a new
independent sample, which a held value is not (docs/method.md, "Mud-pulse PWD"); a pulsed p_a1 is read
on its arrivals only (drilldiag.detection.arrivals).

A channel is taken as pulsed when its fresh samples come at a telemetry cadence (:func:`cadence_s`):

1. the median interval between them is longer than the bridging limit
   (:func:`drilldiag.logs.validation.bridge_limit_s`: the reader could not bridge it) and no longer than
   the slowest telemetry, MAX_PULSE_PERIOD_S;
2. the channel keeps that cadence over the log: while the pumps run (telemetry needs flow), stretches
   with no fresh value for more than SILENT_PERIODS periods cover at most MAX_SILENT_FRACTION of the time.

A channel that stays constant with a rare change — a frozen transmitter, or synthetic data — fails 1 or
2; it is read as sampled at the log's rate, and its long constant stretches are the sensor validation's
frozen rule to judge (drilldiag.sensors.frozen). Once a channel is read as pulsed, its silences are that
rule's counterpart: :func:`silent` marks where the transmitter has stopped sending (the sensor
validation reads them as dropouts of the channel).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from drilldiag.logs import columns

#: Mud-pulse telemetry sends one value every 5-20 s (issue 13): a slower "cadence" is not telemetry.
MAX_PULSE_PERIOD_S = 20.0
#: A pulsed channel with no fresh value for more than this many of its periods has stopped sending (a
#: decoding failure, or a frozen transmitter repeating its last value); one or two values may be lost to
#: decoding, or repeat at the recorder's resolution, in normal telemetry.
SILENT_PERIODS = 3.0
#: The most of the pumping time a pulsed channel may spend silent: beyond it the channel has long constant
#: stretches, not a cadence.
MAX_SILENT_FRACTION = 0.25
#: Pump flow above which telemetry is expected to send (L/min); the pumps stopped silence every pulser.
PUMPING_FLOW_LPM = 2.0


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


def _since_fresh(t: np.ndarray, fresh: np.ndarray) -> np.ndarray:
    """Seconds since the latest fresh sample at or before each row (since the first row before any)."""
    at = np.maximum.accumulate(np.where(fresh, np.arange(len(t)), 0))
    return t - t[at]


def cadence_s(t: np.ndarray, values: np.ndarray, q_p: np.ndarray, limit_s: float) -> float | None:
    """The median interval between the channel's fresh samples if they come at a telemetry cadence (rules
    1-2 of the module docstring), else None."""
    fresh = fresh_samples(values)
    if np.count_nonzero(fresh) < 2:
        return None
    period = float(np.median(np.diff(t[fresh])))
    if not limit_s < period <= MAX_PULSE_PERIOD_S:
        return None
    pumping = q_p > PUMPING_FLOW_LPM
    dt = np.diff(t, prepend=t[0])
    silent_s = dt[pumping & (_since_fresh(t, fresh) > SILENT_PERIODS * period)].sum()
    return period if silent_s <= MAX_SILENT_FRACTION * dt[pumping].sum() else None


def find_pulsed(frame: pd.DataFrame, limit_s: float) -> dict[str, float]:
    """Pulsed downhole channels and the median interval between their fresh samples (s)."""
    t = frame[columns.TIME].to_numpy(dtype=float)
    q_p = frame[columns.PUMP_FLOW].to_numpy(dtype=float)
    out = {}
    for c in downhole_columns(list(frame.columns)):
        period = cadence_s(t, frame[c].to_numpy(dtype=float), q_p, limit_s)
        if period is not None:
            out[c] = period
    return out


def silent(t: np.ndarray, values: np.ndarray, q_p: np.ndarray) -> np.ndarray:
    """Rows of a pulsed channel (blank between its samples) at which it has sent nothing for more than
    SILENT_PERIODS of its periods while the pumps run: the transmitter has stopped, or repeats a frozen
    value. Causal: a row is marked from the moment the silence has lasted that long."""
    fresh = np.isfinite(values)
    if np.count_nonzero(fresh) < 2:
        return q_p > PUMPING_FLOW_LPM
    period = float(np.median(np.diff(t[fresh])))
    return (q_p > PUMPING_FLOW_LPM) & (_since_fresh(t, fresh) > SILENT_PERIODS * period)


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
            "read as mud-pulse telemetry, its own samples kept and the rows between left blank (not "
            "interpolated); the GLRTs read the channels sampled at the log's rate, without this one (a p_a1 "
            "is read on its arrivals to tell a pack-off from a bit plugging)"
        )
    return out, notices

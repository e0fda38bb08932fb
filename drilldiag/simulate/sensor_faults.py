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
from drilldiag.simulate.scenario import Incident, NoiseSettings, Scenario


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


def steady_scenario(
    duration_s: float, seed: int, losses: Iterable[tuple[float, float, float]] = ()
) -> Scenario:
    """1500 L/min, 15 bar, the default sensor noise, and lost circulation (start_s, end_s, L/min) in
    segment 1: the sensor-fault trials' operation (tests/sensors, tools/sensor_fault_trials.py)."""
    return Scenario(
        duration_s=duration_s,
        pump_lpm=((0.0, 1500.0),),
        choke_setpoint_bar=((0.0, 15.0),),
        incidents=tuple(
            Incident("lost_circulation", start_s=a, end_s=b, magnitude=m, position=1, ramp_s=10.0)
            for a, b, m in losses
        ),
        noise=NoiseSettings(scale=1.0),
        seed=seed,
    )


#: (channel, kind, start_s, end_s) of :func:`seven_faults`, as drilldiag.sensors names them.
SEVEN_FAULTS = (
    ("q_c_lpm", "frozen", 700.0, 1300.0),  # the return-flow meter frozen for 10 min
    ("q_c_lpm", "zero_flow", 1400.0, 1460.0),  # ... reading 0 for 60 s
    ("p_p_bar", "frozen", 1550.0, 1700.0),
    ("p_c_bar", "frozen", 1800.0, 1950.0),
    ("p_p_bar", "spike", 650.0, 650.1),
    ("p_p_bar", "spike", 2000.0, 2000.1),
    ("p_a2_bar", "drift", 2050.0, 2300.0),  # 0.5 bar up over 100 s, held, then back
    ("p_a3_bar", "dropout", 2330.0, 2360.0),
)


def seven_faults(frame: pd.DataFrame) -> pd.DataFrame:
    """The faults of SEVEN_FAULTS injected into a frame of at least 2400 s."""
    frame = frozen(frame, "q_c_lpm", 700.0, 1300.0)
    frame = constant(frame, "q_c_lpm", 1400.0, 1460.0, 0.0)
    frame = frozen(frame, "p_p_bar", 1550.0, 1700.0)
    frame = frozen(frame, "p_c_bar", 1800.0, 1950.0)
    frame = spiked(frame, "p_p_bar", [650.0, 2000.0], 20.0)
    frame = drifting(frame, "p_a2_bar", 2050.0, 2150.0, 0.3)
    frame = drifting(frame, "p_a2_bar", 2200.0, 2300.0, -0.3)
    return constant(frame, "p_a3_bar", 2330.0, 2360.0, np.nan)

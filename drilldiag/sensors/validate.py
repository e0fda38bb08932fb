"""Every sensor rule over a log: the per-channel fault masks the diagnosis reads, and the log it
diagnoses (spiked samples held at the last good value)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.logs.pulsed import silent
from drilldiag.sensors.drift import drift
from drilldiag.sensors.dropouts import dropouts
from drilldiag.sensors.faults import DRIFT, DROPOUT, FROZEN, SPIKE, ZERO_FLOW, SensorCheck
from drilldiag.sensors.frozen import NOT_CHECKED, frozen
from drilldiag.sensors.noise import (
    ChannelNoise,
    annulus_neighbours,
    noise_of,
    validated_channels,
)
from drilldiag.sensors.spikes import hold_last_good, spikes
from drilldiag.sensors.zero_flow import zero_flow


def check_sensors(log: Log, noise: Mapping[str, ChannelNoise], min_flow_lpm: float) -> SensorCheck:
    """Fault masks of every validated channel. A rule that needs a channel's noise skips the channel when
    none was measured (an older saved calibration) or it is zero (a channel constant under H0); a mud-pulse
    channel (``log.pulsed``) is a dropout only once silent (:func:`~drilldiag.logs.pulsed.silent`)."""
    dt = log.sample_period_s
    masks: dict[tuple[str, str], np.ndarray] = {}
    for c in validated_channels(log):
        x = log.column(c)
        # A mud-pulse channel is blank between its values by design: it drops out when it falls silent.
        pulsed = c in log.pulsed
        masks[(c, DROPOUT)] = silent(log.time_s, x, log.column(columns.PUMP_FLOW)) if pulsed else dropouts(x)
        n = noise_of(noise, c)
        if n is None:
            continue
        masks[(c, SPIKE)] = spikes(x, n, dt)
        if c not in NOT_CHECKED:
            masks[(c, FROZEN)] = frozen(x, n, dt)
    qc = noise_of(noise, columns.CHOKE_FLOW)
    if qc is not None:
        masks[(columns.CHOKE_FLOW, ZERO_FLOW)] = zero_flow(
            log.column(columns.CHOKE_FLOW), log.column(columns.PUMP_FLOW), qc, min_flow_lpm, dt
        )
    for c, neighbours in annulus_neighbours(log).items():
        measured = all(
            noise_of(noise, other) is not None for other in (c, *neighbours, columns.PUMP_PRESSURE)
        )
        if measured and np.isfinite(noise[c].relative_lag_sigma) and noise[c].relative_lag_sigma > 0:
            masks[(c, DRIFT)] = drift(log, c, neighbours, noise)
    return SensorCheck({k: m for k, m in masks.items() if m.any()}, len(log))


def repaired(log: Log, check: SensorCheck) -> Log:
    """The log with spiked samples held at their channel's last good value (the same object if none)."""
    spiked = {c for c, kind in check.masks if kind == SPIKE}
    if not spiked:
        return log
    frame = log.frame.copy(deep=False)  # the other columns are shared, not copied (a day: 100 B a row)
    for c in spiked:
        frame[c] = hold_last_good(frame[c].to_numpy(dtype=float), check.channel_mask(c, (SPIKE,)))
    return replace(log, frame=frame)

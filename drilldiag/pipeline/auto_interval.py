"""Choosing the calibration (H0) interval of a log that comes without one.

The rule: the first stretch of steady circulation — rig state ``circulating`` from the pump flows alone
(pumps on, no ramp, past its settling and re-referencing; :mod:`.rigstate`), inside one segment of the
log — that holds at least the samples a calibration needs (:func:`.calibration.samples_needed`); the
interval is its first ``AUTO_CALIBRATION_S`` (the paper's and the bundled cases' 10 minutes), or all of
it when it is shorter. The first stretch, because a diagnosis can only report what comes after its
calibration; steady circulation, because that is what H0 describes. It cannot know that the stretch is
incident-free: the CLI and the dashboard say which interval they chose, so that the user can check it
and give another with ``--calibration START:END``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drilldiag.errors import CalibrationError
from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.masks import true_runs
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.calibration import samples_needed
from drilldiag.pipeline.settings import DiagnoserSettings

#: Length of an automatic calibration interval when the steady stretch is longer.
AUTO_CALIBRATION_S = 600.0


@dataclass(frozen=True)
class ChosenInterval:
    """The interval chosen, and the rule in words (for the CLI's note and the JSON)."""

    start_s: float
    end_s: float
    reason: str


def choose_calibration_interval(
    log: Log, settings: DiagnoserSettings, rig: rigstate.RigStateSettings | None = None
) -> ChosenInterval:
    """The first stretch of steady circulation long enough to calibrate (module docstring)."""
    rig = rig or rigstate.RigStateSettings()
    dt = log.sample_period_s
    state = rigstate.classify(
        np.nan_to_num(log.column(columns.PUMP_FLOW)),
        np.ones(len(log), dtype=bool),  # inputs only: the observer has not run yet
        rig,
        dt,
        np.nan_to_num(log.column(columns.BACKPRESSURE_PUMP_FLOW)),
    )
    in_segment = np.zeros(len(log), dtype=bool)
    for a, b in log.segments:
        in_segment[a:b] = True
    needed = samples_needed(settings, dt)
    stretches = true_runs((state == rigstate.CIRCULATING) & in_segment)
    long_enough = [(a, b) for a, b in stretches if b - a >= needed]
    t = log.time_s
    if not long_enough:
        longest = max((b - a for a, b in stretches), default=0)
        raise CalibrationError(
            f"{log.source}: no stretch of steady circulation is long enough to calibrate on ({needed} "
            f"samples, {needed * dt:g} s, are needed; the longest holds {longest * dt:g} s): give an "
            "incident-free interval with --calibration START:END"
        )
    a, b = long_enough[0]
    stop = min(b, a + round(AUTO_CALIBRATION_S / dt))
    reason = (
        f"the first {(stop - a) * dt:g} s of steady circulation (the first stretch of at least "
        f"{needed * dt:g} s with pumps on, no ramp, past settling and re-referencing)"
    )
    return ChosenInterval(float(t[a]), float(t[stop - 1] + dt), reason)

"""The diagnosis goes on with the remaining sensors while a transmitter is faulty (issue 16).

A fault of p_d or p_a,1 (drilldiag.sensors) mutes the full layout's detection: both enter Θ_D (eq. 4-7),
and the rig state is ``sensor_fault`` there. The same log without the faulty channel is a log of a
reduced layout (drilldiag.sensors.roles: without p_d the group θ_db, without p_a,1 the group θ_ba and no
positions). For each distinct layout the faults leave, the reduced log is calibrated on the calibration's
own H0 interval — lazily: only when a fault needs it, once per layout — and diagnosed by the same
stages. Through the fault, and through the settle and re-reference that the full layout goes through
after it (the reduced layout was never muted), the decisions, rig state and alarms are the reduced
layout's; its events carry ``alternatives`` where it cannot tell types apart and no position where it
has no segments. A fault of a surface channel (:func:`~drilldiag.sensors.roles.required`) leaves no layout
to run, and detection stays muted. Every fault gets a note saying which of these happened.

The reduced calibration is fitted on this log's rows of the H0 interval: for a calibration made on
another log (a saved one) that is impossible, and the fault mutes, as its note says.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass, replace
from itertools import combinations
from typing import TYPE_CHECKING

import numpy as np

from drilldiag.errors import CalibrationError
from drilldiag.logs.layout import SensorLayout, keep_first_sensors
from drilldiag.logs.log import Log
from drilldiag.masks import true_runs
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.calibration import Calibration, calibrate_windows
from drilldiag.pipeline.decision import DecisionTrace
from drilldiag.pipeline.front_end import FrontEndTrace
from drilldiag.sensors import SensorCheck, SensorFault
from drilldiag.sensors.faults import REPAIRED_KINDS
from drilldiag.sensors.noise import measured_on
from drilldiag.sensors.roles import droppable, localization_only, required, without
from drilldiag.vocabulary import format_clock

if TYPE_CHECKING:
    from drilldiag.pipeline.diagnoser import Diagnoser

#: The full layout's states after a muted stretch (as after a pump stop) that the reduced layout covers.
AFTER_MUTE = (rigstate.SETTLING, rigstate.RE_REFERENCING)


@dataclass(frozen=True)
class LayoutRun:
    """Stages 1-7 of one calibration over one log: what the Diagnoser builds a Diagnosis from."""

    fe: FrontEndTrace
    stats: dict[str, np.ndarray]
    decisions: DecisionTrace
    alarmed: np.ndarray  # the chosen detector above its threshold
    check: SensorCheck
    watched: np.ndarray  # where the flow balance (GLRTs off in a transient) or connection check watched


@dataclass(frozen=True)
class Continued:
    """A run's decisions, rig state and alarms with the reduced layouts spliced in, and a note per fault."""

    decisions: DecisionTrace
    state: np.ndarray
    alarmed: np.ndarray
    watched: np.ndarray
    notes: tuple[str, ...]


def plan(log: Log, check: SensorCheck, state: np.ndarray) -> dict[SensorLayout, np.ndarray]:
    """The samples each reduced layout diagnoses: where droppable channels are faulty and no required
    one is (which droppable ones decides the layout), each stretch continued through the full layout's
    AFTER_MUTE states that follow it."""
    faulty = {c: check.muting((c,)) for c in droppable(log)}
    if not any(m.any() for m in faulty.values()):
        return {}
    blocked = check.muting(required(log))
    layouts: list[SensorLayout] = []
    code = np.full(check.n_rows, -1)
    for n in range(1, len(faulty) + 1):
        for dropped in combinations(faulty, n):
            here = ~blocked
            for c, mask in faulty.items():
                here &= mask if c in dropped else ~mask
            if here.any():
                code[here] = len(layouts)
                layouts.append(without(log.layout, dropped))
    follow = dict(true_runs(np.isin(state, AFTER_MUTE) & (code < 0)))
    for i in range(len(layouts)):
        for _, end in true_runs(code == i):
            if end in follow:
                code[end : follow[end]] = i
    out: dict[SensorLayout, np.ndarray] = {}
    for i, layout in enumerate(layouts):
        out[layout] = out[layout] | (code == i) if layout in out else code == i
    return out


def reduced_run(
    diagnoser: Diagnoser, log: Log, cal: Calibration, layout: SensorLayout, last: int
) -> LayoutRun:
    """Calibrate ``layout`` on the log's rows of the calibration interval and run it up to row ``last``
    (every stage is causal: the rows after it change nothing before). CalibrationError if it cannot."""
    well = keep_first_sensors(diagnoser.well, layout.n_annulus)
    small = log.reduced(layout)
    (reduced_cal,) = calibrate_windows(
        well,
        small,
        cal.interval,
        (cal.settings.window_detection,),
        cal.settings,
        cal.observer_settings,
        cal.rig,
        cal.reference_settings,
    )
    sibling = copy.copy(diagnoser)
    sibling.well = well
    t = small.time_s
    head = small.slice_time(t[0], t[last] + 0.5 * small.sample_period_s)
    return sibling._decide_many(head, [reduced_cal], well)[0]


def continue_on_reduced_layouts(
    diagnoser: Diagnoser, log: Log, cal: Calibration, run: LayoutRun
) -> Continued:
    """``run`` (the calibration's own layout) with every :func:`plan` stretch taken from its layout."""
    covered = plan(log, run.check, run.fe.state)
    reason = None
    if covered and not measured_on(log, cal.interval, cal.sensor_noise):
        reason = "the calibration was not made on this log, so the layout without it cannot be fitted"
        covered = {}
    d = run.decisions
    alarm, incident, position = d.alarm.copy(), d.incident.copy(), d.position.copy()
    magnitude, alternatives, margin = d.magnitude.copy(), list(d.alternatives), d.position_margin.copy()
    state, alarmed, watched = run.fe.state.astype(object), run.alarmed.copy(), run.watched.copy()
    used: dict[SensorLayout, np.ndarray] = {}
    failed: dict[SensorLayout, str] = {}
    for layout, samples in covered.items():
        rows = np.flatnonzero(samples)
        try:
            r = reduced_run(diagnoser, log, cal, layout, int(rows[-1]))
        except CalibrationError as exc:
            failed[layout] = str(exc)
            continue
        used[layout] = samples
        alarm[rows], incident[rows] = r.decisions.alarm[rows], r.decisions.incident[rows]
        position[rows], magnitude[rows] = r.decisions.position[rows], r.decisions.magnitude[rows]
        margin[rows] = r.decisions.position_margin[rows]
        for k in rows:
            alternatives[k] = r.decisions.alternatives[k]
        state[rows], alarmed[rows], watched[rows] = r.fe.state[rows], r.alarmed[rows], r.watched[rows]
    decisions = replace(
        d,
        alarm=alarm,
        incident=incident,
        position=position,
        magnitude=magnitude,
        alternatives=tuple(alternatives),
        position_margin=margin,
    )
    notes = fault_notes(log, run.check, used, failed, reason)
    return Continued(decisions, state, alarmed, watched, notes)


def fault_notes(
    log: Log,
    check: SensorCheck,
    used: Mapping[SensorLayout, np.ndarray],
    failed: Mapping[SensorLayout, str],
    reason: str | None,
) -> tuple[str, ...]:
    """One note per muting fault: which layout went on through it, or why detection was off."""
    t = log.time_s
    blocked = check.muting(required(log))
    notes = []
    for f in check.faults(t):
        if f.kind in REPAIRED_KINDS:
            continue
        rows = slice(int(np.searchsorted(t, f.start_s)), int(np.searchsorted(t, f.end_s, "right")))
        head = _name(f)
        if f.channel in localization_only(log):
            notes.append(f"{head}: detection went on without a position (the channel feeds only Θ_I)")
        elif f.channel not in droppable(log):
            notes.append(
                f"{head}: no sensor layout does without {f.channel} (every layout needs "
                f"{', '.join(required(log))}); detection was off"
            )
        else:
            ran = [layout.describe() for layout, m in used.items() if m[rows].any()]
            why = [f"{layout.name}: {msg}" for layout, msg in failed.items()] or ([reason] if reason else [])
            if ran:
                also = "; off where a surface channel was faulty too" if blocked[rows].any() else ""
                notes.append(
                    f"{head}: detection went on with the reduced layout {' and then '.join(ran)}, calibrated "
                    f"on the same interval{also}"
                )
            elif blocked[rows].all():
                notes.append(f"{head}: detection was off (a surface channel was faulty too)")
            else:
                notes.append(f"{head}: detection was off ({'; '.join(why) or 'no reduced layout ran'})")
    return tuple(notes)


def _name(f: SensorFault) -> str:
    span = f"{format_clock(f.start_s)}-{format_clock(f.end_s)}"
    return f"sensor fault {f.channel} {f.kind.replace('_', ' ')} {span}"

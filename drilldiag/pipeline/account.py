"""What a diagnosis watched and why it reported what it did: never a silent "no events".

:func:`monitored_fraction` is the JSON's ``monitored_fraction`` (pumps on) and
:func:`pumps_off_monitored_fraction` its ``pumps_off_monitored_fraction`` (the connection check, pumps
off); two notes, each None when there is nothing to say:

- :func:`monitoring_note` — how much of the log detection was off, and why (pumps off, pump ramps,
  settling, re-referencing: the rig states of :mod:`drilldiag.pipeline.rigstate`);
- :func:`unreported_note` — stretches where the chosen detector's g exceeded its threshold h while
  monitoring was on but that are in no reported event, and why: the isolated incident's size stayed
  below its reporting floor (no alarm sample at all), or the alarm never lasted the confirmation time
  (the rules of :mod:`drilldiag.detection.events`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from drilldiag.detection.events import Event
from drilldiag.masks import true_runs
from drilldiag.pipeline import rigstate
from drilldiag.vocabulary import DETECTOR_LABELS, format_duration

#: Why detection was off, in the words of the note, for every rig state but circulating.
OFF_REASONS: dict[str, str] = {
    rigstate.PUMPS_OFF: "pumps off",
    rigstate.PUMP_RAMP: "pump ramps",
    rigstate.SETTLING: "settling after a ramp",
    rigstate.RE_REFERENCING: "re-referencing",
}


def sample_durations(time_s: np.ndarray) -> np.ndarray:
    """Seconds each sample stands for: the log's median step (the reader resamples onto it), so that a
    gap between two segments of a log counts as neither monitored nor off."""
    step = float(np.median(np.diff(time_s))) if len(time_s) > 1 else 1.0
    return np.full(len(time_s), step)


def monitored_fraction(rig_state: np.ndarray, monitoring: np.ndarray | None = None) -> float:
    """docs/contracts.md §5: the share of the circulating time (pumps on) during which detection was on
    (``monitoring``, the Diagnosis's mask: the GLRTs or the flow balance; default: circulating)."""
    on = rig_state == rigstate.CIRCULATING if monitoring is None else np.asarray(monitoring, dtype=bool)
    pumps_on = rig_state != rigstate.PUMPS_OFF
    return float(np.mean(on[pumps_on])) if np.any(pumps_on) else 0.0


def pumps_off_monitored_fraction(rig_state: np.ndarray, monitoring: np.ndarray) -> float | None:
    """docs/contracts.md §5: the share of the pumps-off time (connections) during which the connection
    check (:mod:`.connections`) watched; None for a log whose pumps never stop."""
    off = rig_state == rigstate.PUMPS_OFF
    return float(np.mean(np.asarray(monitoring, dtype=bool)[off])) if np.any(off) else None


def monitoring_note(
    time_s: np.ndarray, rig_state: np.ndarray, monitoring: np.ndarray | None = None
) -> str | None:
    """'monitoring was off for 6.1 % of the log (1 min 50 s of 30 min): pumps off 1 min, ...' or None.

    ``monitoring``: the Diagnosis's mask; samples of a transient state that the flow balance watched
    (:mod:`drilldiag.pipeline.flow_balance`) are not off, and the note says how long it watched alone;
    pumps-off samples that the connection check watched (:mod:`drilldiag.pipeline.connections`) are not
    off either, and the note says how long it watched.
    """
    dt = sample_durations(time_s)
    total = float(dt.sum())
    on = np.zeros(len(time_s), dtype=bool) if monitoring is None else np.asarray(monitoring, dtype=bool)
    off = {reason: float(dt[(rig_state == state) & ~on].sum()) for state, reason in OFF_REASONS.items()}
    off_total = sum(off.values())
    stopped = rig_state == rigstate.PUMPS_OFF
    balance_only = float(dt[on & (rig_state != rigstate.CIRCULATING) & ~stopped].sum())
    connection = float(dt[on & stopped].sum())
    watched = []
    if balance_only > 0:
        watched.append(
            f"the flow balance alone watched {format_duration(balance_only)} of pump ramps, settling and "
            "re-referencing"
        )
    if connection > 0:
        watched.append(f"the connection check watched {format_duration(connection)} with the pumps off")
    if total <= 0 or (off_total <= 0 and not watched):
        return None
    if off_total <= 0:
        return "; ".join(watched)
    parts = ", ".join(f"{reason} {format_duration(s)}" for reason, s in off.items() if s > 0)
    return "; ".join(
        (
            f"monitoring was off for {100 * off_total / total:.1f} % of the log "
            f"({format_duration(off_total)} of {format_duration(total)}): {parts}",
            *watched,
        )
    )


def unreported_note(
    time_s: np.ndarray,
    exceeds: np.ndarray,
    monitoring: np.ndarray,
    alarm: np.ndarray,
    events: Sequence[Event],
    detector: str,
    confirm_s: float,
) -> str | None:
    """'... exceeded its threshold for 4 min 10 s in 2 stretches that are in no event: ...' or None."""
    dt = sample_durations(time_s)
    below_floor, too_brief = [], []
    for a, b in true_runs(exceeds & monitoring):
        t0, t1 = time_s[a], time_s[b - 1]
        if any(e.start_s <= t1 and e.end_s >= t0 for e in events):
            continue
        (too_brief if np.any(alarm[a:b]) else below_floor).append(float(dt[a:b].sum()))
    if not below_floor and not too_brief:
        return None
    stretches = len(below_floor) + len(too_brief)
    why = []
    if below_floor:
        why.append(
            f"{len(below_floor)} ({format_duration(sum(below_floor))}) where the isolated incident stayed "
            "below its reporting floor"
        )
    if too_brief:
        why.append(
            f"{len(too_brief)} ({format_duration(sum(too_brief))}) where the alarm never lasted the "
            f"{confirm_s:g} s confirmation"
        )
    return (
        f"the detection statistic g of the {DETECTOR_LABELS[detector]} exceeded its threshold for "
        f"{format_duration(sum(below_floor) + sum(too_brief))} in {stretches} "
        f"{'stretches that are' if stretches > 1 else 'stretch that is'} in no event: {'; '.join(why)}"
    )

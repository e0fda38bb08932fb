"""From per-sample alarms to events: maximal alarm stretches with type, position and magnitude.

Rules (documented for operators):

* An event is a maximal stretch of samples where the detection statistic exceeds its threshold while
  monitoring is on (docs/contracts.md §3). Two stretches separated by less than ``merge_gap_s`` (30 s) are one
  event: a small incident's statistic can dip under its threshold for a few seconds — the whitening
  leaves only (1 − Σaᵢ) of a persistent change after its onset — and that does not end the incident.
* An event is confirmed only when one unbroken exceedance lasts ``confirm_s`` (the paper's "consecutive
  hypothesis evaluations confirm a detection", Sec. 8). Under H0 the GLRT's exceedances come in clusters
  of a few samples (extremal index 0.1-0.4, docs/statistics notes), while an incident keeps g above h;
  one second of confirmation removes most isolated H0 excursions for one second of delay. The confirmed
  event still starts at its first exceedance.
* The event's type is the type isolated most often over its samples; its position is the one its last
  sample of that type at which localization ran located (null if that sample located none, and for
  types without a position; ``--isolation paper`` runs eq. 21 only above the Θ_I GLRT's threshold).
  Localization re-decides the position every half second from the mean of every row since the
  event's onset (:mod:`drilldiag.pipeline.decision`), so the last decision weighs all the evidence the
  event carried: its margin grows with the event's duration, and an early lead that the later rows
  overturn (the controller's answer at the onset) no longer decides the event. Causal: what the stream
  shows while the event lasts is its latest decision, and the final event is the batch's.
  ``position_margin_nats``, the position's confidence, is that decision's lead in log-likelihood
  over the next position (None without a position). Its magnitude is the median of the per-sample
  magnitude estimates of that type.
* Its ``alternatives`` (a reduced sensor layout only) are the other types the layout could not exclude
  on the samples of that type, most often listed first (ties: the one ranked higher more often), less
  those its last sample of that type excludes (a mud-pulse PWD's arrivals exclude a type as the alarm
  goes on); the field is left out of the JSON when empty, so the full layout's events read as before.
* start_s is the first alarm sample, end_s the last.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from drilldiag.vocabulary import MAGNITUDE_UNITS


@dataclass(frozen=True)
class Event:
    """A maximal stretch with the detection statistic above its threshold (docs/contracts.md §3)."""

    type: str
    position: int | None
    start_s: float
    end_s: float
    magnitude: float | None
    magnitude_unit: str
    alternatives: tuple[str, ...] = ()
    position_margin_nats: float | None = None

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    def to_dict(self) -> dict:
        """docs/contracts.md §3; ``alternatives`` (a list) only when there are any, and
        ``position_margin_nats`` only with a position (docs/contracts.md §5)."""
        out = asdict(self)
        alternatives = out.pop("alternatives")
        if alternatives:
            out["alternatives"] = list(alternatives)
        if out["position_margin_nats"] is None:
            del out["position_margin_nats"]
        return out


@dataclass(frozen=True)
class EventRules:
    merge_gap_s: float = 30.0
    confirm_s: float = 1.0


@dataclass(frozen=True)
class ReportingFloors:
    """Smallest incident worth an alarm, by type, in the event's unit.

    The GLRT answers "has the mean changed?", and with ten samples a second it will say yes to a
    change of a litre per minute or a hundredth of a bar — well inside what a Coriolis meter's or a
    pressure transmitter's calibration can promise, and nothing a driller acts on. An alarm is raised
    only when the isolated incident's estimated size also reaches its floor:

    * flow-like incidents (loss, influx, washout): ``flow_lpm`` or ``flow_fraction`` of the pump flow,
      whichever is larger (a Coriolis meter's and a stroke counter's accuracy are each about 0.5 % of
      reading);
    * pressure-like incidents: a pack-off's extra annulus loss, and a plugging's extra bit pressure loss
      at the current flow, of at least ``pressure_bar`` (two transmitters of 0.1 % of a 50 bar span
      each, read as a difference), and a plugging of at least ``plugged_fraction`` of the nozzle area.
    """

    flow_lpm: float = 10.0
    flow_fraction: float = 0.01
    plugged_fraction: float = 0.01
    pressure_bar: float = 0.1

    def reached(self, incident: str, magnitude: float, q_p: float, pressure_rise_bar: float) -> bool:
        """``pressure_rise_bar``: the incident's extra pressure loss at q_p (used for plugging)."""
        if not np.isfinite(magnitude):
            return False
        if incident == "bit_plugging":
            return magnitude >= self.plugged_fraction and pressure_rise_bar >= self.pressure_bar
        if incident == "pack_off":
            return magnitude >= self.pressure_bar
        return magnitude >= max(self.flow_lpm, self.flow_fraction * abs(q_p))


def alarm_stretches(
    alarm: np.ndarray, time_s: np.ndarray, merge_gap_s: float, confirm_s: float = 0.0
) -> list[tuple[int, int]]:
    """[first, last] sample indices of each event: unbroken exceedance runs, the runs lasting at least
    ``confirm_s`` open events, and any run within ``merge_gap_s`` of an event joins it."""
    idx = np.flatnonzero(alarm)
    if idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1)
    runs = list(
        zip(idx[np.r_[0, breaks + 1]].tolist(), idx[np.r_[breaks, idx.size - 1]].tolist(), strict=True)
    )
    confirmed = [time_s[b] - time_s[a] >= confirm_s - 1e-9 for a, b in runs]
    events: list[list[int]] = []
    pending: list[tuple[int, int]] = []  # unconfirmed runs since the last event, may join the next one
    for (a, b), ok in zip(runs, confirmed, strict=True):
        near_last = events and time_s[a] - time_s[events[-1][1]] <= merge_gap_s
        if near_last:
            events[-1][1] = b
            pending = []
        elif ok:
            first = a
            while pending and time_s[a] - time_s[pending[-1][1]] <= merge_gap_s:
                first = pending.pop()[0]
                a = first
            events.append([first, b])
            pending = []
        else:
            pending.append((a, b))
    return [(a, b) for a, b in events]


def build_events(
    alarm: np.ndarray,
    time_s: np.ndarray,
    isolated_type: np.ndarray,
    position: np.ndarray,
    magnitude: np.ndarray,
    rules: EventRules,
    alternatives: Sequence[tuple[str, ...]] | None = None,
    position_margin: np.ndarray | None = None,
) -> tuple[Event, ...]:
    """Events from per-sample arrays (isolated_type "" and position 0 mean none; magnitude NaN unknown;
    ``alternatives``: per sample, the other types not excluded, most likely first; ``position_margin``:
    per sample, the nats its position led the next by, NaN where there was none)."""
    events = []
    for first, last in alarm_stretches(alarm, time_s, rules.merge_gap_s, rules.confirm_s):
        span = slice(first, last + 1)
        on = alarm[span]
        types = [t for t in isolated_type[span][on] if t]
        if not types:
            continue
        kind = Counter(types).most_common(1)[0][0]
        same = on & (isolated_type[span] == kind)
        # The last decision of the event's type: the mean over every row since the onset (module docstring).
        # Localization ran where it placed the event or gave a margin (eq. 21 runs only above the Θ_I
        # GLRT's threshold, eq. 20, and gives none: there its last placement is its last decision).
        ran = same
        if position_margin is not None:
            ran = same & ((position[span] > 0) | np.isfinite(position_margin[span]))
        final = first + int(np.flatnonzero(ran if ran.any() else same)[-1])
        where = int(position[final]) if position[final] > 0 else None
        lead = None
        if where is not None and position_margin is not None and np.isfinite(position_margin[final]):
            lead = float(position_margin[final])
        mags = magnitude[span][same]
        mags = mags[np.isfinite(mags)]
        events.append(
            Event(
                type=kind,
                position=where,
                start_s=float(time_s[first]),
                end_s=float(time_s[last]),
                magnitude=float(np.median(mags)) if mags.size else None,
                magnitude_unit=MAGNITUDE_UNITS[kind],
                alternatives=_alternatives(alternatives, first, same) if alternatives is not None else (),
                position_margin_nats=lead,
            )
        )
    return tuple(events)


def _alternatives(per_sample: Sequence[tuple[str, ...]], first: int, same: np.ndarray) -> tuple[str, ...]:
    """The event's alternatives from its samples of its type (see the module docstring)."""
    listed = [per_sample[first + i] for i in np.flatnonzero(same)]
    # Evidence grows while an alarm lasts (a mud-pulse value arriving, drilldiag.detection.arrivals):
    # a type the event's last sample of its type excludes is excluded.
    still_open = set(listed[-1]) if listed else set()
    count = Counter(t for alts in listed for t in alts if t in still_open)
    rank = Counter()
    for alts in listed:
        for r, t in enumerate(alts):
            rank[t] += r
    return tuple(sorted(count, key=lambda t: (-count[t], rank[t] / count[t])))

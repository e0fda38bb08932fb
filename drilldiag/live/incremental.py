"""The incremental diagnosis: rows in as they arrive, event changes out, on the core's streaming path.

:class:`LiveDiagnosis` pushes samples through one :class:`~drilldiag.pipeline.stream.DiagnosisStream`
(the batch Diagnoser's stage objects, sample by sample, with the batch numbers) and hands the event list
to an :class:`~drilldiag.live.changes.EventTracker`. :class:`LogMonitor` feeds it the lines of a growing
CSV log: with a calibration interval it holds the rows until the log has reached the interval's end,
calibrates on them exactly as the batch diagnosis calibrates on the whole file (calibration reads only
the rows up to the interval's end), then pushes every row from the first; with a saved calibration it
pushes each row as it comes. The events it reports are therefore those of the batch diagnosis of the
final file.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from drilldiag.errors import CalibrationError
from drilldiag.live.changes import EventChange, EventTracker
from drilldiag.live.rows import CsvLines, usable_samples
from drilldiag.logs import Mapping as ChannelMapping
from drilldiag.logs.log import Log
from drilldiag.pipeline.calibration import Calibration
from drilldiag.pipeline.diagnoser import Diagnoser
from drilldiag.pipeline.stream import DiagnosisStream, StreamStep
from drilldiag.vocabulary import format_clock

#: Largest relative difference between a saved calibration's sample period and the log's.
PERIOD_TOLERANCE = 0.01


@dataclass(frozen=True)
class LiveUpdate:
    """What a batch of new rows gave: one step per sample pushed, the event changes, and a line for each
    sensor fault flagged or cleared (drilldiag.sensors.live)."""

    steps: tuple[StreamStep, ...] = ()
    changes: tuple[EventChange, ...] = ()
    sensor_notes: tuple[str, ...] = ()


def sensor_notes(steps: Sequence[StreamStep], before: frozenset) -> tuple[str, ...]:
    """A line where a (channel, kind) fault is flagged and where it clears, in the steps' order;
    ``before``: what was flagged at the step before the first."""
    notes = []
    for step in steps:
        at = format_clock(step.time_s)
        for channel, kind in sorted(step.sensor_faults - before):
            notes.append(f"sensor fault {channel} {kind.replace('_', ' ')} from {at} (not an incident)")
        for channel, kind in sorted(before - step.sensor_faults):
            notes.append(f"sensor fault {channel} {kind.replace('_', ' ')} cleared at {at}")
        before = step.sensor_faults
    return tuple(notes)


class LiveDiagnosis:
    """Samples in time order in, steps and event changes out."""

    def __init__(self, stream: DiagnosisStream, first_id: int = 1) -> None:
        self.stream = stream
        self.tracker = EventTracker(stream.rules.merge_gap_s, first_id)
        self.last_time_s = float("nan")
        self._flagged: frozenset = frozenset()

    @property
    def thresholds(self) -> tuple[float, float]:
        """h of the detection and of the localization statistic that the steps report."""
        h = self.stream.cal.thresholds
        return h[self.stream.detection_name], h[self.stream.localization_name]

    def push(self, samples: Iterable[Mapping[str, float]]) -> LiveUpdate:
        steps = tuple(self.stream.push(sample) for sample in samples)
        if not steps:
            return LiveUpdate()
        self.last_time_s = steps[-1].time_s
        notes = sensor_notes(steps, self._flagged)
        self._flagged = steps[-1].sensor_faults
        return LiveUpdate(steps, tuple(self.tracker.changes(self.stream.events, self.last_time_s)), notes)

    def finish(self) -> tuple[EventChange, ...]:
        """The log is over: the last changes, and an end for every open event."""
        return tuple(self.tracker.finish(self.stream.events, self.last_time_s))


def check_calibration_fits(calibration: Calibration, log: Log, well_name: str) -> None:
    """A saved calibration belongs to one well and one sampling period; another log's are an error."""
    if calibration.well_name != well_name:
        raise CalibrationError(
            f"{log.source}: the calibration was made for well '{calibration.well_name}', "
            f"this log is diagnosed with well '{well_name}' (give --well, or calibrate again)"
        )
    period = calibration.sample_period_s
    if abs(log.sample_period_s - period) > PERIOD_TOLERANCE * period:
        raise CalibrationError(
            f"{log.source}: rows are {log.sample_period_s:g} s apart, the calibration was made on rows "
            f"{period:g} s apart; calibrate again on this log"
        )


class LogMonitor:
    """The lines of a growing CSV log in, :class:`LiveUpdate` out; give ``interval`` (start_s, end_s) to
    calibrate on the log, or a saved ``calibration``."""

    def __init__(
        self,
        diagnoser: Diagnoser,
        name: str,
        mapping: ChannelMapping | None = None,
        interval: tuple[float, float] | None = None,
        calibration: Calibration | None = None,
    ) -> None:
        if (interval is None) == (calibration is None):
            raise ValueError("LogMonitor needs either a calibration interval or a calibration")
        self.diagnoser, self.name, self.mapping, self.interval = diagnoser, name, mapping, interval
        self.calibration = calibration
        self._restart(first_id=1)

    @property
    def calibrated(self) -> bool:
        return self.live is not None

    @property
    def rows(self) -> int:
        """Data rows read so far."""
        return self.lines.rows

    def push_lines(self, lines: Sequence[str]) -> LiveUpdate:
        """New complete lines of the file (the first one it ever gets is the header)."""
        if self.live is None and self.interval is not None:
            self._held.extend(lines)  # header and rows until the calibration interval has been read
        piece = self.lines.read(lines)
        if piece is None:
            return LiveUpdate()
        if self.live is None and self.interval is None:
            self.live = self._live(piece)  # a saved calibration, checked against the first rows
        if self.live is not None:
            return self.live.push(usable_samples(piece))
        if piece.time_s[-1] < self.interval[1]:
            return LiveUpdate()
        log = self.lines.whole(self._held[1:])
        self.calibration = self.diagnoser.calibrate(log, self.interval)
        self._held = []
        self.live = self._live(log)
        return self.live.push(usable_samples(log))

    def restart(self) -> tuple[EventChange, ...]:
        """The file was truncated or replaced: its open events end, and the next line is a new header.
        A calibration made on the old file's interval is made again on the new one."""
        ended = self.live.finish() if self.live is not None else ()
        next_id = self.live.tracker.next_id if self.live is not None else self._first_id
        if self.interval is not None:
            self.calibration = None
        self._restart(next_id)
        return ended

    def finish(self) -> tuple[EventChange, ...]:
        return self.live.finish() if self.live is not None else ()

    def _restart(self, first_id: int) -> None:
        self.lines = CsvLines(self.name, self.diagnoser.well, self.mapping)
        self._held: list[str] = []
        self._first_id = first_id
        self.live: LiveDiagnosis | None = None

    def _live(self, log: Log) -> LiveDiagnosis:
        check_calibration_fits(self.calibration, log, self.diagnoser.well.name)
        return LiveDiagnosis(self.diagnoser.stream(self.calibration), self._first_id)

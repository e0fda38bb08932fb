"""Log rows for the streaming diagnosis: the lines of a growing CSV, checked as the batch reader checks a
whole file, and the usable samples of a :class:`~drilldiag.logs.log.Log`.

Each new piece of a CSV is read by :func:`drilldiag.logs.read_log` (mapping, units, the physical checks)
behind the file's header and the piece's previous data line, so that time must still increase across
pieces and messages name the rows and lines of the whole file. What the batch reader does by looking
ahead cannot be done on a row that has just arrived: a short gap at the end of a piece is not bridged
(the stream restarts its observer after it, as after a long gap), and irregular sampling is resampled
within a piece only (the reader's notices say so).
"""

from __future__ import annotations

from collections.abc import Sequence

from drilldiag.logs import Mapping, read_log
from drilldiag.logs.log import Log
from drilldiag.well import WellConfig


def usable_samples(log: Log, skip: int = 0) -> list[dict[str, float]]:
    """The rows of ``log`` inside its segments (rows of a long gap are left out: the stream restarts its
    observer across the gap), from row ``skip`` on, as samples for ``DiagnosisStream.push``."""
    records = log.frame.to_dict("records")
    return [records[k] for start, stop in log.segments for k in range(max(start, skip), stop)]


class CsvLines:
    """Complete lines of a growing CSV log in, validated rows out (the first line is the header)."""

    def __init__(self, name: str, well: WellConfig, mapping: Mapping | None = None) -> None:
        self.name, self.well, self.mapping = name, well, mapping
        self.header: str | None = None
        self.rows = 0  # data rows read so far
        self._last: str | None = None
        self._waiting: list[str] = []

    def read(self, lines: Sequence[str]) -> Log | None:
        """The new data rows as a Log (None while there are none yet). The file's first data row waits for
        the second: the reader needs two rows to check time and sampling."""
        lines = [*self._waiting, *lines]
        self._waiting = []
        if self.header is None and lines:
            self.header, lines = lines[0], lines[1:]
        context = [] if self._last is None else [self._last]
        if len(context) + len(lines) < 2:
            self._waiting = lines
            return None
        piece = self.whole([*context, *lines], first_row=self.rows - len(context))
        self.rows += len(lines)
        self._last = lines[-1]
        return piece.slice_time(piece.time_s[len(context)], float("inf")) if context else piece

    def whole(self, lines: Sequence[str], first_row: int = 0) -> Log:
        """``lines`` (data lines after the header, starting at data row ``first_row``) read as one log."""
        text = "\n".join([self.header or "", *lines]) + "\n"
        return read_log(text.encode("utf-8"), self.mapping, self.well, name=self.name, row_offset=first_row)

"""Ids of the review view."""

from __future__ import annotations

from typing import ClassVar

from dash import ALL


class ReviewIds:
    EVENTS_TABLE = "events-table"
    #: The diagnosis's notices and warnings, and the well it was diagnosed with, beside the result.
    NOTICES = "review-notices"
    #: A time (h:mm:ss) to jump to, for a day-long log.
    JUMP_TIME = "jump-time"
    RESET_ZOOM = "reset-zoom"
    RANGE_TEXT = "review-range"
    MEASURED = "fig-measured"
    PARAMETERS = "fig-params"
    STATISTICS = "fig-stats"
    #: The three time-series plots, in the order the review callbacks return them.
    GRAPHS = (MEASURED, PARAMETERS, STATISTICS)
    EVENT_ROW = "event-row"
    DOWNLOAD_REPORT = "download-report"
    REPORT_FILE = "report-file"
    REPORT_STATUS = "report-status"
    #: Every row of the events table, as a callback input or output.
    EVENT_ROW_ALL: ClassVar[dict] = {"type": EVENT_ROW, "index": ALL}

    #: Each event row's review: label dropdown, note box, and the saved-by line (pattern ids by index).
    EVENT_LABEL = "event-label"
    EVENT_NOTE = "event-note"
    EVENT_REVIEW_STATUS = "event-review-status"

    @staticmethod
    def event_row(index: int) -> dict:
        return {"type": ReviewIds.EVENT_ROW, "index": index}

    @staticmethod
    def of_event(kind: str, index) -> dict:
        """The id of the event row ``index``'s review control ``kind`` (MATCH/ALL allowed)."""
        return {"type": kind, "index": index}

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
    #: Every row of the events table, as a callback input or output.
    EVENT_ROW_ALL: ClassVar[dict] = {"type": EVENT_ROW, "index": ALL}

    @staticmethod
    def event_row(index: int) -> dict:
        return {"type": ReviewIds.EVENT_ROW, "index": index}

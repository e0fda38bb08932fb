"""Ids of the page itself: the address, the tabs, and the stores that every view reads."""

from __future__ import annotations


class PageIds:
    URL = "url"
    TABS = "tabs"
    #: {"key": run key, "log": log id} of the diagnosis on show: only ids live in the browser.
    RUN = "run"
    #: The time range [s] every review plot shows (None: the whole log).
    X_RANGE = "x-range"
    #: Run key of the review figures the browser has drawn (a Patch is only sent onto a drawn figure).
    DRAWN = "drawn"
    #: The time [s] an event row put the review plots' cursor at, with their range in the same patch
    #: (the schematic's own cursor patch then has nothing to move).
    ROW_CURSOR = "row-cursor"
    #: The query string of the view on show, mirrored into the address bar.
    QUERY = "query"


class Tab:
    """Values of the tabs (``PageIds.TABS``)."""

    CASES = "cases"
    REVIEW = "review"
    TUNING = "tuning"
    SCHEMATIC = "schematic"
    HISTORY = "history"
    LIVE = "live"
    EVALUATION = "evaluation"

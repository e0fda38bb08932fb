"""Ids of the History view."""

from __future__ import annotations


class HistoryIds:
    WELL = "history-well"
    TYPE = "history-type"
    LABEL = "history-label"
    DATES = "history-dates"
    RATE = "history-rate"
    TABLE = "history-table"
    COUNT = "history-count"
    EXPORT = "history-export"
    DOWNLOAD = "history-download"

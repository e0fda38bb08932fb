"""Ids of the schematic view."""

from __future__ import annotations


class SchematicIds:
    TIME_SLIDER = "time-slider"
    TIME_TEXT = "schematic-time"
    FIGURE = "fig-schematic"

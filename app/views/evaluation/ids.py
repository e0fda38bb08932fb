"""Ids of the evaluation view."""

from __future__ import annotations


class EvaluationIds:
    FOLDER = "eval-folder"
    LOAD = "eval-load"
    STATUS = "eval-status"
    #: The folder loaded (its path; the tables are read from it again on each redraw).
    SOURCE = "eval-source"
    VARIANTS = "eval-variants"
    DETECTOR = "eval-detector"
    DETECTION = "fig-eval-detection"
    DELAY = "fig-eval-delay"
    FALSE_ALARM_MAP = "fig-eval-fa-map"
    ROC = "fig-eval-roc"
    FLEET = "fig-eval-fleet"

"""The shareable report: one self-contained HTML file of a diagnosis (the log, the well and settings, the
calibration's fit quality, the events with their reviews, a page of figures per event, and the method),
that opens offline and prints to PDF. Built by ``drilldiag report`` and the review view's "Download
report" button (docs/dashboard.md, "Report")."""

from .document import build_report
from .inputs import ReportInput, Review, content_sha256, reviews_from_dicts

__all__ = ["ReportInput", "Review", "build_report", "content_sha256", "reviews_from_dicts"]

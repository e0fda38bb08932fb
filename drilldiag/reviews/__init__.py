"""The incident review log: every recorded diagnosis, its events, and the operators' labels on them.

- :mod:`.schema` — the tables (SQLAlchemy Core) and the review labels;
- :mod:`.migrations` — the schema version and the ordered steps that bring any database to it;
- :mod:`.database` — the URL (SQLite file in the user's data folder by default), WAL, busy timeout, retries;
- :mod:`.record` — what identifies a diagnosis (log content hash and name, well, settings, interval);
- :mod:`.inheritance` — which reviewed event a new event of another run takes its label from;
- :mod:`.recording` — the writes in SQL: a diagnosis recorded once, reviews passed on to other runs;
- :mod:`.store` — :class:`ReviewStore`: record diagnoses, list events, label them;
- :mod:`.rates` — the false-alarm rate measured from the labels.
"""

from drilldiag.reviews.database import default_url
from drilldiag.reviews.rates import FalseAlarmRate, false_alarm_rate
from drilldiag.reviews.record import DiagnosisRecord, content_hash, diagnosis_record
from drilldiag.reviews.schema import LABELS
from drilldiag.reviews.store import EventReview, ReviewStore

__all__ = [
    "LABELS",
    "DiagnosisRecord",
    "EventReview",
    "FalseAlarmRate",
    "ReviewStore",
    "content_hash",
    "default_url",
    "diagnosis_record",
    "false_alarm_rate",
]

"""Who is reviewing: the one place that decides the name a label is recorded under."""

from __future__ import annotations

import flask

from drilldiag.reviews.store import os_user_name


def reviewer_name() -> str:
    """The HTTP Basic user of the request when the dashboard asks for credentials, else the name of
    the user running the dashboard (a local, single-user dashboard)."""
    auth = flask.request.authorization if flask.has_request_context() else None
    if auth is not None and auth.username:
        return auth.username
    return os_user_name()

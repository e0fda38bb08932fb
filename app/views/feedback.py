"""What callbacks share: a user's problem in plain words, and when a Patch is safe."""

from __future__ import annotations

import logging

from dash import ctx

from drilldiag.errors import DrilldiagError

logger = logging.getLogger(__name__)


def plain_error(exc: Exception) -> str:
    """A user's problem (DrilldiagError) in its own words; anything else as a one-line internal error,
    with the traceback in the server log and never in the page."""
    if isinstance(exc, DrilldiagError):
        return str(exc)
    logger.error("dashboard: unexpected error", exc_info=exc)
    return f"Internal error ({type(exc).__name__}: {exc}). The details are in the server log."


def only_triggered_by(*props: str) -> bool:
    """True when every changed input is one of props ("id.property"): a Patch is safe only when the
    figure already exists, i.e. not when a new run (which rebuilds the figure) fired at the same time."""
    changed = set(ctx.triggered_prop_ids)
    return bool(changed) and changed <= set(props)

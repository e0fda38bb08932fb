"""Ids of the landing view: one Open button per bundled case (a pattern-matching id)."""

from __future__ import annotations

from typing import ClassVar

from dash import ALL


class LandingIds:
    OPEN_CASE = "open-case"
    #: Every case's Open button, as a callback input.
    OPEN_CASE_ALL: ClassVar[dict] = {"type": OPEN_CASE, "name": ALL}

    @staticmethod
    def open_case(name: str) -> dict:
        return {"type": LandingIds.OPEN_CASE, "name": name}

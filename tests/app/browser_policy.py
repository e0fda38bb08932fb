"""What a browser test does where Chromium is missing: skip on a developer's machine, fail under CI (a
missing install step must not hide behind a skip). CI services set CI to "true", "1", "yes", "True"..."""

from __future__ import annotations

#: Spellings of "no" for a CI variable that is set; anything else non-empty means CI.
NOT_CI = frozenset({"", "0", "false", "no", "off", "n"})


def under_ci(value: str | None) -> bool:
    """Whether the CI variable's value says "this is CI": any truthy spelling, not only "true"."""
    return (value or "").strip().lower() not in NOT_CI


def missing_browser_outcome(ci: str | None) -> str:
    """ "fail" under CI, else "skip"."""
    return "fail" if under_ci(ci) else "skip"

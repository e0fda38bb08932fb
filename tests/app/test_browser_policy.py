"""Under CI a missing Chromium fails the browser tests, whatever truthy spelling CI has."""

from __future__ import annotations

import pytest
from browser_policy import missing_browser_outcome


@pytest.mark.parametrize("ci", ["true", "True", "TRUE", "1", "yes", "Yes", "on", "y", " true ", "woodpecker"])
def test_any_truthy_ci_makes_a_missing_browser_a_failure(ci):
    assert missing_browser_outcome(ci) == "fail"


@pytest.mark.parametrize("ci", [None, "", "0", "false", "False", "no", "off"])
def test_outside_ci_a_missing_browser_is_a_skip(ci):
    assert missing_browser_outcome(ci) == "skip"

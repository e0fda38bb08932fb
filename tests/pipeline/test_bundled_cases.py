"""Every bundled case diagnosed end to end with the defaults, against its truth file and its golden record.

Against the truth (what a user sees): one event per incident and no other, of the true type; the true
position where the type is localized (eq. 20-22: losses, washouts, pack-offs), null for the others; the
start no earlier than 5 s before the onset and at most 30 s after it (the ramped washout and pack-off
reach a detectable size within their first 30 s); the magnitude within 10 % of the true size (the
bundled incidents are far above the reporting floors, so a rule that halves or doubles a magnitude
fails). No event at all on the incident-free hour and the pump stop and restart.

Against the golden record (tests/pipeline/golden/samples.json, written by golden_fingerprint.py before
the pipeline was split into stage modules): every number of the default run and of the other detectors
and rules, exactly. A change that is meant to alter the diagnosis regenerates the record and says so.
"""

from __future__ import annotations

import json

import pytest
from golden_fingerprint import GOLDEN, SAMPLES, case_names, fingerprint

from drilldiag.vocabulary import LOCALIZED_TYPES

EARLIEST_S = 5.0
LATEST_S = 30.0
MAGNITUDE_TOLERANCE = 0.10

#: Both tests of a case run on one xdist worker (``--dist loadgroup``), so the case is diagnosed once
#: (``fingerprint`` is cached; test_saved_calibration.py joins the washout's group for its calibration).
CASES = [pytest.param(n, marks=pytest.mark.xdist_group(n)) for n in case_names()]
pytestmark = pytest.mark.slow


def _truth(name: str) -> list[dict]:
    entry = next(e for e in json.loads((SAMPLES / "index.json").read_text()) if e["name"] == name)
    stem = entry["file"].rsplit(".", 1)[0]
    return json.loads((SAMPLES / f"{stem}.truth.json").read_text())["incidents"]


@pytest.mark.parametrize("name", CASES)
def test_bundled_case_matches_its_truth(name):
    events = fingerprint(name)["default"]["events"]
    incidents = _truth(name)
    assert len(events) == len(incidents), [(e["type"], e["start_s"]) for e in events]
    for event, incident in zip(sorted(events, key=lambda e: e["start_s"]), incidents, strict=True):
        assert event["type"] == incident["type"]
        expected_position = incident["position"] if incident["type"] in LOCALIZED_TYPES else None
        assert event["position"] == expected_position
        assert incident["start_s"] - EARLIEST_S <= event["start_s"] <= incident["start_s"] + LATEST_S
        assert event["magnitude_unit"] == incident["magnitude_unit"]
        assert event["magnitude"] == pytest.approx(incident["magnitude"], rel=MAGNITUDE_TOLERANCE)


@pytest.mark.parametrize("name", CASES)
def test_bundled_case_equals_its_golden_record(name):
    golden = json.loads(GOLDEN.read_text())[name]
    assert fingerprint(name) == golden

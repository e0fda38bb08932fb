"""Saved calibrations load across versions: a file written by the code of commit f82c439 (before the
pipeline was split into stage modules and the friction laws moved) diagnoses like a fresh calibration.

golden/calibration_f82c439.json was written at f82c439 by
``save_calibration(Diagnoser(load_well(), DiagnoserSettings()).calibrate(washout, (0, 600)), path)``
with washout = ``read_log("sample_data/washout.csv", well=load_well())``.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from golden_fingerprint import calibrated_fingerprint

from drilldiag import Calibration, Diagnoser, DiagnoserSettings, load_well, read_log
from drilldiag.errors import DrilldiagError
from drilldiag.pipeline.serialize import FORMAT_VERSION, load_calibration, save_calibration

HERE = Path(__file__).parent
OLD_FILE = HERE / "golden" / "calibration_f82c439.json"
WASHOUT = HERE.parents[1] / "sample_data" / "washout.csv"


#: The bundled-case tests' washout run (same log, defaults, 0-600 s): its calibration and events are made
#: once on the worker of its group (golden_fingerprint.calibrated_fingerprint), not again here.
pytestmark = pytest.mark.xdist_group("washout")


@pytest.fixture(scope="module")
def washout():
    """(diagnoser, log, fresh calibration on 0-600 s, the events of a run with it), the defaults."""
    well = load_well()
    fresh, runs = calibrated_fingerprint("washout")
    return (
        Diagnoser(well, DiagnoserSettings()),
        read_log(WASHOUT, well=well),
        fresh,
        runs["default"]["events"],
    )


def test_a_calibration_saved_before_the_split_diagnoses_like_a_fresh_one(washout):
    diagnoser, log, fresh, fresh_events = washout
    old = load_calibration(OLD_FILE)
    assert isinstance(old, Calibration)
    # The thresholds are the file's: the calibration's H0 traces have changed since f82c439 (the compiled
    # GLRT kernel sums in another order; the drift tracker weights its gain by flow, which moves the
    # traces on the calibration interval by ~1e-4), so they agree with a fresh calibration's to that, and
    # the events exactly but for the position margin, which reads the file's localization fit (to 1e-4).
    assert old.thresholds == pytest.approx(fresh.thresholds, rel=1e-4)
    assert old.h0_band == fresh.h0_band
    events = [e.to_dict() for e in diagnoser.run(log, old).events]
    margin = "position_margin_nats"
    assert [{k: v for k, v in e.items() if k != margin} for e in events] == [
        {k: v for k, v in e.items() if k != margin} for e in fresh_events
    ]
    assert [e[margin] for e in events] == pytest.approx([e[margin] for e in fresh_events], rel=1e-4)
    assert [(e["type"], e["position"]) for e in events] == [("washout", 3)]


def test_a_saved_calibration_names_its_format_version_and_reloads(washout, tmp_path):
    _, _, fresh, _ = washout
    path = tmp_path / "cal.json"
    save_calibration(fresh, path)
    assert json.loads(path.read_text())["format_version"] == FORMAT_VERSION
    assert load_calibration(path).thresholds == fresh.thresholds


def test_an_unknown_format_version_is_refused_by_name(tmp_path):
    path = tmp_path / "future.json"
    path.write_text(json.dumps({"format_version": 99, "content": {}}))
    with pytest.raises(DrilldiagError, match=r"future\.json: saved in file format version 99"):
        load_calibration(path)

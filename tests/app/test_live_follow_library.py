"""The Live view follows a library CSV log as it is written (like ``drilldiag monitor --follow``), with the
log's own sidecars: its truth file's calibration interval, its well."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from drilldiag_app.engine import Engine
from drilldiag_app.views.live.layout import FOLLOW_PREFIX, live_choices

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"


@pytest.mark.slow
def test_a_growing_library_log_is_followed_and_its_loss_is_reported_as_it_arrives(tmp_path):
    library = tmp_path / "library" / "rig"
    library.mkdir(parents=True)
    lines = (SAMPLES / "lost_circulation.csv").read_text(encoding="utf-8").splitlines()
    header, rows = lines[0], lines[1:]
    growing = library / "growing.csv"
    growing.write_text("\n".join([header, *rows[:6200]]) + "\n")  # 620 s: past the H0 interval
    (library / "growing.truth.json").write_text(json.dumps({"calibration": [0, 600], "incidents": []}))
    shutil.copy(SAMPLES / "pump_stop_restart.csv", library / "other.csv")
    engine = Engine(SAMPLES, tmp_path / "cache", library=tmp_path / "library")

    values = [o["value"] for o in live_choices(engine, None)]
    followed = [v for v in values if v.startswith(FOLLOW_PREFIX)]
    assert len(followed) == 2 and all(v.removeprefix(FOLLOW_PREFIX) in values for v in followed)
    log_id = next(v.removeprefix(FOLLOW_PREFIX) for v in followed if v.endswith("growing.csv"))

    source = engine.live_follow(log_id)
    first = source.advance(1.0, 600)
    assert len(first.steps) == 6200 and not first.changes and source.thresholds is not None
    with growing.open("a", encoding="utf-8") as handle:  # the loss of 1000 L/min begins at 702 s
        handle.write("\n".join(rows[6200:8000]) + "\n")
    update = source.advance(1.0, 600)
    starts = [c.event for c in update.changes if c.kind == "start"]
    assert [(e.type, e.position) for e in starts] == [("lost_circulation", 1)]
    assert 700.0 <= starts[0].start_s <= 710.0

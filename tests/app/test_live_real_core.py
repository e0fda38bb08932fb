"""The Live view's engine seam on the real core: the calibration is cached (as its JSON text, since a
Calibration does not pickle) and the replay reports the bundled case's first incident."""

from __future__ import annotations

import json
import shutil

import pytest
from drilldiag_app import DEFAULT_SAMPLE_DIR
from drilldiag_app.engine import Engine

pytestmark = pytest.mark.slow
ROWS = 7200  # 720 s: the H0 interval 0-600 s and the 1000 L/min loss from 700 s


def test_a_replay_is_calibrated_once_and_reports_the_first_loss(tmp_path):
    folder = tmp_path / "samples"
    folder.mkdir()
    lines = (DEFAULT_SAMPLE_DIR / "lost_circulation.csv").read_text().splitlines()[: ROWS + 1]
    (folder / "lc.csv").write_text("\n".join(lines) + "\n")
    shutil.copy(DEFAULT_SAMPLE_DIR / "lost_circulation.truth.json", folder / "lc.truth.json")
    (folder / "index.json").write_text(json.dumps([{"name": "lc", "file": "lc.csv", "title": "Loss"}]))
    engine = Engine(folder, tmp_path / "cache")
    engine.live_replay("lc")
    calls = []
    engine.core.calibrate = lambda *args: calls.append(args)  # a second replay must not recalibrate
    replay = engine.live_replay("lc")
    assert calls == []
    update = replay.advance(10_000.0, max_rows=ROWS)
    assert replay.done and len(update.steps) == ROWS
    (start, end) = update.changes  # the log ends: the open event ends with it
    assert (start.kind, end.kind, start.event.type, start.event.position) == (
        "start",
        "end",
        "lost_circulation",
        1,
    )
    assert 700.0 <= start.event.start_s <= 705.0

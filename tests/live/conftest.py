"""A short incident log cut from a bundled sample, with its batch diagnosis and saved calibration from
``drilldiag diagnose --json --save-calibration``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from live_case import CALIBRATION, ROWS, SAMPLE

from drilldiag import cli


@pytest.fixture(scope="session")
def incident_lines() -> list[str]:
    """Header and the first ROWS data lines of the bundled lost-circulation log."""
    return SAMPLE.read_text(encoding="utf-8").splitlines()[: ROWS + 1]


@pytest.fixture(scope="session")
def incident_batch(tmp_path_factory, incident_lines) -> tuple[Path, list[dict], Path]:
    """(path of the cut log, the events of its batch diagnosis, its saved calibration)."""
    folder = tmp_path_factory.mktemp("incident")
    path = folder / "incident.csv"
    path.write_text("\n".join(incident_lines) + "\n", encoding="utf-8")
    out, saved = folder / "batch.json", folder / "calibration.json"
    argv = ["diagnose", str(path), "--calibration", CALIBRATION, "--json", str(out)]
    assert cli.main([*argv, "--save-calibration", str(saved)]) == 0
    return path, json.loads(out.read_text())["events"], saved

"""The bundled sample logs: present, each with truth and scenario, calibration incident-free, < 20 MB."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from drilldiag.simulate import load_scenario
from drilldiag.simulate.samples import sample_cases

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"


def test_index_lists_every_case_with_its_files():
    index = json.loads((SAMPLES / "index.json").read_text())
    assert [entry["name"] for entry in index] == [case.name for case in sample_cases()]
    for entry in index:
        assert set(entry) == {"name", "file", "title", "story"}
        assert (SAMPLES / entry["file"]).is_file()
        assert (SAMPLES / f"{entry['name']}.truth.json").is_file()
        assert (SAMPLES / f"{entry['name']}.scenario.toml").is_file()


@pytest.mark.parametrize("case", sample_cases(), ids=lambda c: c.name)
def test_scenario_file_matches_case_and_calibration_is_clean(case):
    assert load_scenario(SAMPLES / f"{case.name}.scenario.toml") == case.scenario
    truth = json.loads((SAMPLES / f"{case.name}.truth.json").read_text())
    assert truth["calibration"] == [0.0, 600.0]
    assert all(inc["start_s"] >= 600.0 for inc in truth["incidents"])


def test_sample_data_under_20_mb():
    assert sum(p.stat().st_size for p in SAMPLES.iterdir() if p.is_file()) < 20e6

"""drilldiag/library.py: which sidecars apply to which log (nearest first), and malformed truth files."""

from __future__ import annotations

from pathlib import Path

import pytest

from drilldiag.errors import LogError
from drilldiag.library import scan_library, sidecars, truth_calibration


def _touch(path: Path, text: str = "") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def test_own_sidecars_win_over_the_folders_and_the_bundled_well_is_the_last_resort(tmp_path):
    a = _touch(tmp_path / "a.csv")
    own_well = _touch(tmp_path / "a.well.toml")
    own_map = _touch(tmp_path / "a.mapping.toml")
    truth = _touch(tmp_path / "a.truth.json", '{"calibration": [0, 600], "incidents": []}')
    folder_well = _touch(tmp_path / "well.toml")
    folder_map = _touch(tmp_path / "mapping.toml")
    b = _touch(tmp_path / "b.parquet")
    c = _touch(tmp_path / "sub" / "c.las")

    entry_a, entry_b = sidecars(a), sidecars(b)
    assert (entry_a.well, entry_a.well_source, entry_a.mapping, entry_a.truth) == (
        own_well,
        "a.well.toml",
        own_map,
        truth,
    )
    assert (entry_b.well, entry_b.well_source, entry_b.mapping, entry_b.truth) == (
        folder_well,
        "folder well.toml",
        folder_map,
        None,
    )
    entry_c = sidecars(c)
    assert (entry_c.well, entry_c.well_source, entry_c.mapping) == (None, "bundled flow loop", None)


def test_the_scan_finds_logs_in_sub_folders_and_never_takes_a_sidecar_for_a_log(tmp_path):
    for name in ("x.csv", "deep/y.xml", "deep/y.well.toml", "z.truth.json", "notes.txt", ".hidden.csv"):
        _touch(tmp_path / name)
    assert [e.log.relative_to(tmp_path).as_posix() for e in scan_library(tmp_path)] == ["deep/y.xml", "x.csv"]


def test_a_missing_library_folder_is_named(tmp_path):
    with pytest.raises(LogError, match="nowhere"):
        scan_library(tmp_path / "nowhere")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", "not readable JSON"),
        ("[1, 2]", "expected a JSON object"),
        ('{"calibration": "soon"}', "key 'calibration' must be"),
        ('{"calibration": [600, 0]}', "ends before it starts"),
    ],
)
def test_a_malformed_truth_file_is_named_with_its_key(tmp_path, text, message):
    path = _touch(tmp_path / "a.truth.json", text)
    with pytest.raises(LogError, match=message) as info:
        truth_calibration(path)
    assert str(path) in str(info.value)


def test_the_truth_calibration_is_read_and_a_truth_without_one_gives_none(tmp_path):
    assert truth_calibration(_touch(tmp_path / "a.truth.json", '{"calibration": [10, 610.5]}')) == (
        10.0,
        610.5,
    )
    assert truth_calibration(_touch(tmp_path / "b.truth.json", '{"incidents": []}')) is None

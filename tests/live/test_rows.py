"""Rows of a growing CSV: pieces read with the batch reader's checks give the batch rows, and errors
name the rows and lines of the whole file."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest

from drilldiag.errors import LogError
from drilldiag.live.rows import CsvLines, usable_samples
from drilldiag.logs import read_log
from drilldiag.well import load_well


def _lines(tmp_log, frame: pd.DataFrame) -> list[str]:
    return tmp_log(frame).read_text().splitlines()


def test_pieces_of_any_size_give_the_rows_of_the_whole_file(tmp_log, log_frame):
    path = tmp_log(log_frame(n=120))
    lines = path.read_text().splitlines()
    well = load_well()
    reader = CsvLines("log.csv", well)
    rows = []
    cuts = [0, 1, 2, 3, 10, 11, 60, 121]  # the header alone, one row alone, then pieces
    for a, b in itertools.pairwise(cuts):
        piece = reader.read(lines[a:b])
        if piece is not None:
            rows += usable_samples(piece)
    whole = read_log(path, well=well).frame
    assert reader.rows == 120
    assert pd.DataFrame(rows).equals(whole)


def test_a_bad_cell_in_a_later_piece_is_named_by_its_row_in_the_whole_file(tmp_log, log_frame):
    frame = log_frame(n=50).astype(object)
    frame.loc[30, "p_p_bar"] = "abc"
    lines = _lines(tmp_log, frame)
    reader = CsvLines("log.csv", load_well())
    reader.read(lines[:21])
    with pytest.raises(LogError, match=r"log\.csv: .*p_p_bar.*row 31 \(line 32 of the file\)"):
        reader.read(lines[21:])


def test_time_must_still_increase_across_pieces(tmp_log, log_frame):
    lines = _lines(tmp_log, log_frame(n=40))
    reader = CsvLines("log.csv", load_well())
    reader.read(lines[:31])
    with pytest.raises(LogError, match=r"time goes backwards.*row 31 \(line 32"):
        reader.read([lines[5]])


def test_a_short_line_in_a_piece_is_named_by_its_line_in_the_file(tmp_log, log_frame):
    lines = _lines(tmp_log, log_frame(n=40))
    reader = CsvLines("log.csv", load_well())
    reader.read(lines[:21])
    with pytest.raises(LogError, match=r"line 23 \(data row 22\) has 3 fields"):
        reader.read([lines[21], "1,2,3", lines[23]])


def test_rows_of_a_long_gap_are_left_out_of_the_samples(tmp_log, log_frame):
    frame = log_frame(n=200)
    frame.loc[50:100, "p_c_bar"] = np.nan  # 5 s: longer than the bridged gaps, so the log splits
    log = read_log(tmp_log(frame), well=load_well())
    times = [s["time_s"] for s in usable_samples(log)]
    assert len(times) == 200 - 51
    assert not any(frame.time_s[50] <= t <= frame.time_s[100] for t in times)

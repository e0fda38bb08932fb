"""Each validation rule with a file that breaks it: the error names file, column and row."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from drilldiag.errors import DrilldiagError, LogError
from drilldiag.logs import columns, read_log
from drilldiag.logs.validation import FLOW_TOLERANCE_FRACTION, FLOW_TOLERANCE_LPM


def _csv(tmp_path, text: str, name: str = "bad.csv"):
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8") if isinstance(text, str) else text)
    return path


def _raises(path, *fragments, **kwargs):
    with pytest.raises(LogError) as info:
        read_log(path, **kwargs)
    message = str(info.value)
    assert path.name in message
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_missing_required_column_names_it_and_suggests_mapping(tmp_log, log_frame):
    path = tmp_log(log_frame().drop(columns=[columns.CHOKE_FLOW]))
    _raises(path, "missing required column(s) q_c_lpm", "mapping")


def test_annulus_count_must_match_the_well(tmp_log, log_frame):
    path = tmp_log(log_frame(n_annulus=3))
    _raises(path, "3 annulus pressure column(s)", "4 annulus sensors", "flow_loop.toml")


def test_annulus_numbering_must_start_at_the_bit(tmp_log, log_frame):
    frame = log_frame().rename(columns={"p_a1_bar": "p_a5_bar"})
    _raises(tmp_log(frame), "p_a1_bar, p_a2_bar, p_a3_bar, p_a4_bar")


def test_annulus_count_follows_a_given_well(tmp_path, tmp_log, log_frame):
    bundled = (resources.files("drilldiag") / "data" / "flow_loop.toml").read_text()
    two_sensors = bundled.replace("positions_m = [2.0, 350.0, 600.0, 900.0]", "positions_m = [2.0, 600.0]")
    two_sensors = two_sensors.replace("heights_m = [-3.0, -1.5, 0.5, -0.5]", "heights_m = [-3.0, 0.5]")
    (tmp_path / "two.toml").write_text(two_sensors)
    log = read_log(tmp_log(log_frame(n_annulus=2)), well=tmp_path / "two.toml")
    assert log.n_annulus == 2 and columns.annulus_pressure(2) in log.frame
    _raises(
        tmp_log(log_frame(n_annulus=4), name="four.csv"),
        "4 annulus",
        "2 annulus sensors",
        "two.toml",
        well=tmp_path / "two.toml",
    )


def test_non_numeric_cell_names_column_row_and_line(tmp_log, log_frame):
    frame = log_frame()
    frame[columns.PUMP_PRESSURE] = frame[columns.PUMP_PRESSURE].astype(object)
    frame.loc[6, columns.PUMP_PRESSURE] = "41.2bar"
    _raises(tmp_log(frame), "column p_p_bar", "row 7 (line 8 of the file)", "'41.2bar'")


def test_non_numeric_cell_in_parquet_names_plain_row(tmp_log, log_frame):
    frame = log_frame()
    frame[columns.CHOKE_OPENING] = frame[columns.CHOKE_OPENING].astype(str)
    frame.loc[0, columns.CHOKE_OPENING] = "open"
    _raises(tmp_log(frame, name="bad.parquet"), "column u_c_pct", "row 1 ('open')")


def test_infinite_value_is_an_error(tmp_log, log_frame):
    frame = log_frame()
    frame.loc[3, columns.BIT_PRESSURE] = np.inf
    _raises(tmp_log(frame, name="bad.parquet"), "p_d_bar", "infinite", "row 4")


def test_duplicated_time_names_rows(tmp_log, log_frame):
    frame = log_frame()
    frame.loc[11, columns.TIME] = frame.loc[10, columns.TIME]
    _raises(tmp_log(frame), "duplicated time", "row 12 (line 13", "never dropped")


def test_backwards_time_names_rows(tmp_log, log_frame):
    frame = log_frame()
    frame.loc[20, columns.TIME] = 1.0
    _raises(tmp_log(frame), "time goes backwards", "row 21 (line 22")


def test_empty_time_cell_is_an_error(tmp_log, log_frame):
    frame = log_frame()
    frame.loc[5, columns.TIME] = np.nan
    _raises(tmp_log(frame), "time_s is empty", "row 6")


@pytest.mark.parametrize(
    ("column", "value", "what"),
    [
        (columns.CHOKE_PRESSURE, -1.5, "below -1.0 bar gauge"),
        (columns.annulus_pressure(2), -7.0, "below -1.0 bar gauge"),
        (columns.CHOKE_OPENING, 101.0, "outside 0-100 %"),
        (columns.CHOKE_OPENING, -2.0, "outside 0-100 %"),
        (columns.PUMP_FLOW, -60.0, "negative flow"),
        (columns.CHOKE_FLOW, -400.0, "negative flow"),
    ],
)
def test_physically_impossible_values(tmp_log, log_frame, column, value, what):
    frame = log_frame()
    frame.loc[99, column] = value
    _raises(tmp_log(frame), f"column {column}", what, "row 100 (line 101")


def test_small_negative_flow_at_rest_is_meter_noise_and_kept(tmp_log, log_frame):
    """−12 L/min on a meter that reads up to ~1300 L/min: within 2 % of its span (a simulated pump stop
    gave this reading on the choke's Coriolis meter), kept as measured."""
    frame = log_frame()
    span = float(frame[columns.CHOKE_FLOW].abs().max())
    value = -max(FLOW_TOLERANCE_LPM, FLOW_TOLERANCE_FRACTION * span) + 0.5
    frame.loc[99, columns.CHOKE_FLOW] = value
    log = read_log(tmp_log(frame))
    assert log.frame[columns.CHOKE_FLOW].iloc[99] == pytest.approx(value)


def test_coriolis_noise_beyond_the_pump_rule_is_kept_with_a_notice(tmp_log, log_frame):
    """−27 L/min on the choke's Coriolis meter (a simulated pump stop at twice the default noise): beyond
    2 % of span but within 10 %, kept as measured and counted in a notice naming column and row; the
    same reading on the pump's stroke counter is an error."""
    frame = log_frame()
    span = float(frame[columns.CHOKE_FLOW].abs().max())
    value = -0.05 * span
    frame.loc[99, columns.CHOKE_FLOW] = value
    log = read_log(tmp_log(frame))
    assert log.frame[columns.CHOKE_FLOW].iloc[99] == pytest.approx(value)
    notice = next(n for n in log.notices if columns.CHOKE_FLOW in n)
    assert "1 row(s)" in notice and "row 100" in notice and "kept as measured" in notice
    frame = log_frame()
    frame.loc[99, columns.PUMP_FLOW] = -0.05 * float(frame[columns.PUMP_FLOW].abs().max())
    _raises(tmp_log(frame), f"column {columns.PUMP_FLOW}", "negative flow", "row 100 (line 101")


@pytest.mark.parametrize(
    ("column", "scale", "hint"),
    [
        (columns.PUMP_PRESSURE, 1e5, "psi, kPa or Pa"),  # Pa
        (columns.annulus_pressure(1), 1e5, "psi, kPa or Pa"),
        (columns.PUMP_FLOW, 1 / 60000, "m³/s"),
        (columns.CHOKE_FLOW, 1000.0, "not L/min"),  # mL/min
        (columns.CHOKE_OPENING, 0.01, "fraction"),
    ],
)
def test_implausible_units_suggest_a_mapping(tmp_log, log_frame, column, scale, hint):
    frame = log_frame()
    frame[column] = frame[column] * scale
    _raises(tmp_log(frame), column, hint, "--mapping")


def test_declared_unit_skips_the_plausibility_guess(tmp_path, tmp_log, log_frame):
    frame = log_frame()
    frame[columns.PUMP_FLOW] = frame[columns.PUMP_FLOW] / 60000
    (tmp_path / "m.toml").write_text('[columns]\nq_p_lpm = { unit = "m3/s" }\n')
    log = read_log(tmp_log(frame), mapping=tmp_path / "m.toml")
    assert log.column(columns.PUMP_FLOW).mean() == pytest.approx(1200, rel=1e-2)


@pytest.mark.parametrize(
    ("content", "fragments"),
    [
        ("", ["empty"]),
        ("   \n\n", ["empty"]),
        ("time_s,q_p_lpm\n", ["no data rows"]),
        ("time_s;q_p_lpm;u_c_pct\n0;1;2\n", ["single column", "semicolon"]),
        ("time_s\tq_p_lpm\tu_c_pct\n0\t1\t2\n", ["single column", "tab"]),
        ("a,b,a\n1,2,3\n", ["'a' appears twice"]),
        ("a,,c\n1,2,3\n", ["column 2 of the header has no name"]),
        ("a,b,c\n1,2,3\n4,5\n7,8,9\n", ["line 3 (data row 2) has 2 fields, the header has 3"]),
        ("a,b,c\n1,2,3\n\n7,8,9\n", ["line 3 (data row 2) is empty"]),
        ("a,b,c\n1,2,3\n4,5,6,7\n", ["line 3 (data row 2) has 4 fields"]),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe", ["not a UTF-8 text file"]),
        (b"time_s,q\x00_p\n1,2\n", ["NUL"]),
    ],
)
def test_malformed_csv_files(tmp_path, content, fragments):
    _raises(_csv(tmp_path, content), *fragments)


def test_truncated_last_line_is_reported_as_cut_off(tmp_path, tmp_log, log_frame):
    text = tmp_log(log_frame()).read_text()
    path = _csv(tmp_path, text[: text.rindex(",") - 3], name="cut.csv")
    _raises(path, "last line (line 201, data row 200) is cut off", "truncated")


def test_garbage_parquet_and_unknown_extension(tmp_path):
    _raises(_csv(tmp_path, b"PAR1 not really parquet", name="x.parquet"), "not a readable Parquet file")
    _raises(_csv(tmp_path, "a,b\n1,2\n", name="x.xlsx"), "unknown log format '.xlsx'")
    _raises(_csv(tmp_path, "garbage\n", name="x.las"), "LAS")


def test_missing_file_is_a_log_error(tmp_path):
    with pytest.raises(LogError, match="cannot read the file"):
        read_log(tmp_path / "nowhere.csv")


def test_all_rows_missing_is_an_error(tmp_log, log_frame):
    frame = log_frame()
    frame[columns.PUMP_PRESSURE] = np.nan
    _raises(tmp_log(frame), "nothing usable")


def test_log_error_is_the_project_error_type():
    assert issubclass(LogError, DrilldiagError)

"""Every threshold, tolerance, limit and refusal of docs/log_formats.md, tested on both sides of its value.

Each value is written here as the documentation states it ("0.5 percentage points", "2 %", "2.0 s"),
never imported from drilldiag/logs/validation.py: a test that reads the constant it checks cannot notice
that the constant changed. docs/testing.md lists which test guards which rule.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from drilldiag import cli
from drilldiag.errors import LogError
from drilldiag.logs import columns, read_log

ROW = 99  # the row the tests edit: "row 100 (line 101 of the file)"


def _raises(path, *fragments):
    with pytest.raises(LogError) as info:
        read_log(path)
    message = str(info.value)
    assert path.name in message, message
    for fragment in fragments:
        assert fragment in message, message
    return message


def _with(frame: pd.DataFrame, column: str, value: float, row: int = ROW) -> pd.DataFrame:
    frame = frame.copy()
    frame.loc[row, column] = value
    return frame


# ------------------------------------------------------------------------------------------ file format


def test_a_utf8_byte_order_mark_is_fine(tmp_path, log_frame):
    """log_formats.md, Formats: "UTF-8 (a BOM is fine)"."""
    frame = log_frame()
    plain = tmp_path / "plain.csv"
    frame.to_csv(plain, index=False)
    with_bom = tmp_path / "bom.csv"
    with_bom.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    log = read_log(with_bom)
    assert list(log.frame.columns) == list(columns.canonical(4))
    pd.testing.assert_frame_equal(log.frame, read_log(plain).frame)


@pytest.mark.parametrize(("delimiter", "word"), [("|", "vertical bar"), (";", "semicolon"), ("\t", "tab")])
def test_a_wrong_delimiter_is_named(tmp_path, log_frame, delimiter, word):
    """log_formats.md, Validation rules: "a single header column containing `;`, tab or `|`": an error
    naming the delimiter seen."""
    path = tmp_path / "piped.csv"
    log_frame().to_csv(path, index=False, sep=delimiter)
    _raises(path, "single column", word, repr(delimiter))


# ------------------------------------------------------------------------------- messages: "and N more"


def test_at_most_five_occurrences_are_listed_then_and_n_more(tmp_log, log_frame):
    """log_formats.md: "At most five occurrences are listed, then "and N more"."""
    frame = log_frame()
    frame.loc[10:16, columns.CHOKE_PRESSURE] = -5.0  # seven rows, rows 11-17
    message = _raises(tmp_log(frame), "column p_c_bar")
    for row in range(11, 16):
        assert f"row {row} (line {row + 1} of the file)" in message
    assert "row 16 " not in message and "row 17 " not in message
    assert message.endswith("and 2 more")


def test_five_occurrences_are_listed_without_and_more(tmp_log, log_frame):
    frame = log_frame()
    frame.loc[10:14, columns.CHOKE_PRESSURE] = -5.0  # exactly five
    message = _raises(tmp_log(frame), "row 11 (line 12", "row 15 (line 16")
    assert "more" not in message


def test_time_rows_are_listed_five_then_and_n_more(tmp_log, log_frame):
    frame = log_frame()
    for k in range(20, 34, 2):  # seven duplicated times
        frame.loc[k + 1, columns.TIME] = frame.loc[k, columns.TIME]
    message = _raises(tmp_log(frame), "duplicated time")
    assert "and 2 more" in message


# ------------------------------------------------------------------------------------- physical limits


def test_pressure_just_above_full_vacuum_is_kept_and_below_is_an_error(tmp_log, log_frame):
    """log_formats.md: "pressure below −1 bar gauge (full vacuum)": error."""
    log = read_log(tmp_log(_with(log_frame(), columns.CHOKE_PRESSURE, -0.95)))
    assert log.column(columns.CHOKE_PRESSURE)[ROW] == pytest.approx(-0.95)
    _raises(
        tmp_log(_with(log_frame(), columns.annulus_pressure(3), -1.05), name="vac.csv"),
        "column p_a3_bar",
        "full vacuum",
        "row 100 (line 101",
    )


@pytest.mark.parametrize("value", [100.4, -0.4])
def test_choke_opening_within_half_a_point_of_0_100_is_kept_as_measured(tmp_log, log_frame, value):
    """log_formats.md: "choke opening outside 0–100 % by more than 0.5 percentage points": error
    "(within the tolerance: kept as measured)"."""
    log = read_log(tmp_log(_with(log_frame(), columns.CHOKE_OPENING, value)))
    assert log.column(columns.CHOKE_OPENING)[ROW] == value


@pytest.mark.parametrize("value", [100.6, -0.6])
def test_choke_opening_beyond_half_a_point_is_an_error(tmp_log, log_frame, value):
    _raises(tmp_log(_with(log_frame(), columns.CHOKE_OPENING, value)), "u_c_pct", "0-100 %", "row 100")


def _pump_limit(values: np.ndarray) -> float:
    """−max(10 L/min, 2 % of the column's largest reading), the documented pump-flow limit."""
    return -max(10.0, 0.02 * float(np.max(np.abs(values))))


@pytest.mark.parametrize("column", [columns.PUMP_FLOW, columns.BACKPRESSURE_PUMP_FLOW])
def test_pump_flow_limit_is_two_percent_of_the_largest_reading_at_least_ten(tmp_log, log_frame, column):
    """log_formats.md: "pump flow (q_p, q_bpp: stroke counters) below −max(10 L/min, 2 % of the column's
    largest reading)": error; smaller negative readings are kept as measured. q_p reads ~1200 L/min
    (limit ~−24 L/min), q_bpp reads 0 (limit −10 L/min)."""
    frame = log_frame()
    limit = _pump_limit(frame[column].to_numpy())
    assert limit == pytest.approx(-24.1, abs=0.2) if column == columns.PUMP_FLOW else limit == -10.0
    kept = read_log(tmp_log(_with(frame, column, 0.95 * limit)))
    assert kept.column(column)[ROW] == pytest.approx(0.95 * limit)
    _raises(tmp_log(_with(frame, column, 1.05 * limit), name="neg.csv"), column, "negative flow", "row 100")


def test_pump_flow_limit_is_ten_lpm_on_a_small_pump(tmp_log, log_frame):
    """At 300 L/min, 2 % is 6 L/min: the 10 L/min floor applies."""
    frame = log_frame()
    frame[columns.PUMP_FLOW] = frame[columns.PUMP_FLOW] - 900.0
    read_log(tmp_log(_with(frame, columns.PUMP_FLOW, -9.5)))
    _raises(tmp_log(_with(frame, columns.PUMP_FLOW, -10.5), name="neg.csv"), "q_p_lpm", "negative flow")


def test_coriolis_limit_is_ten_percent_of_span_with_a_notice_beyond_the_pump_rule(tmp_log, log_frame):
    """log_formats.md: "choke flow (q_c: Coriolis) below −max(10 L/min, 10 % of its largest reading)":
    error; readings between −max(10 L/min, 2 %) and that are kept as measured, with a notice counting
    them and naming the lowest row."""
    frame = log_frame()
    span = float(frame[columns.CHOKE_FLOW].abs().max())
    quiet = read_log(tmp_log(_with(frame, columns.CHOKE_FLOW, -0.019 * span)))
    assert not any(columns.CHOKE_FLOW in n for n in quiet.notices)  # within the pump rule: no notice
    noisy = frame.copy()
    noisy.loc[[40, 99], columns.CHOKE_FLOW] = [-0.05 * span, -0.095 * span]
    log = read_log(tmp_log(noisy, name="noisy.csv"))
    np.testing.assert_allclose(log.column(columns.CHOKE_FLOW)[[40, 99]], [-0.05 * span, -0.095 * span])
    notice = next(n for n in log.notices if columns.CHOKE_FLOW in n)
    assert "2 row(s)" in notice and "row 100 (line 101" in notice and "kept as measured" in notice
    _raises(tmp_log(_with(frame, columns.CHOKE_FLOW, -0.105 * span), name="sign.csv"), "q_c_lpm", "negative")


def test_coriolis_limit_is_at_least_ten_lpm(tmp_log, log_frame):
    frame = log_frame()
    frame[columns.CHOKE_FLOW] = frame[columns.CHOKE_FLOW] * 0.05  # ~60 L/min: 10 % is 6 L/min
    read_log(tmp_log(_with(frame, columns.CHOKE_FLOW, -9.5)))
    _raises(tmp_log(_with(frame, columns.CHOKE_FLOW, -10.5), name="neg.csv"), "q_c_lpm", "negative flow")


# --------------------------------------------------------------------------------- unit plausibility


@pytest.mark.parametrize(
    ("column", "fine", "wrong", "hint"),
    [
        (columns.PUMP_PRESSURE, 1030.0, 1040.0, "psi, kPa or Pa"),  # 1035 bar: 15 000 psi
        (columns.CHOKE_PRESSURE, 1030.0, 1040.0, "psi, kPa or Pa"),
        (columns.BIT_PRESSURE, 2060.0, 2080.0, "psi, kPa or Pa"),  # 2070 bar
        (columns.annulus_pressure(4), 2060.0, 2080.0, "psi, kPa or Pa"),
        (columns.PUMP_FLOW, 19_900.0, 20_100.0, "not L/min"),  # 20 000 L/min
        (columns.CHOKE_FLOW, 19_900.0, 20_100.0, "not L/min"),
    ],
)
def test_unit_plausibility_limits(tmp_log, log_frame, column, fine, wrong, hint):
    """log_formats.md: "p_p or p_c above 1035 bar (15 000 psi), p_d or p_a above 2070 bar, a flow above
    20 000 L/min" look like a wrong unit."""
    read_log(tmp_log(_with(log_frame(), column, fine)))
    _raises(tmp_log(_with(log_frame(), column, wrong), name="unit.csv"), column, hint, "mapping")


def test_a_pump_flow_never_above_two_lpm_looks_like_cubic_metres(tmp_log, log_frame):
    """ "a pump flow never above 2 L/min (but not all zero)"."""
    frame = log_frame()
    frame[columns.PUMP_FLOW] = 1.9
    _raises(tmp_log(frame), "q_p_lpm", "m³/s")
    frame[columns.PUMP_FLOW] = 2.1
    read_log(tmp_log(frame, name="slow.csv"))
    frame[columns.PUMP_FLOW] = 0.0  # pumps never ran: fine
    read_log(tmp_log(frame, name="off.csv"))


def test_a_choke_opening_within_0_1_looks_like_a_fraction(tmp_log, log_frame):
    """ "a choke opening within 0–1"."""
    frame = log_frame()
    frame[columns.CHOKE_OPENING] = 0.9
    _raises(tmp_log(frame), "u_c_pct", "fraction")
    frame[columns.CHOKE_OPENING] = 1.1
    read_log(tmp_log(frame, name="nearly_shut.csv"))


# -------------------------------------------------------------------------------- sampling and time


def _timed(log_frame, t: np.ndarray, ramp: bool = True) -> pd.DataFrame:
    frame = log_frame(n=len(t))
    frame[columns.TIME] = t
    if ramp:
        frame[columns.PUMP_FLOW] = 1000.0 + 2.0 * t  # linear: interpolation reproduces it exactly
    return frame


def test_clock_jitter_within_two_percent_snaps_to_the_round_logger_period(tmp_log, log_frame):
    """ "The period is the median time step, snapped to a round logger period (1, 2, 2.5 or 5 × 10^k s)
    when within 2 % of one": steps of 0.1006 s read as a 0.1 s log, and (within 1 %) the times are
    kept as they are."""
    t = 1000.0 + 0.1006 * np.arange(300)
    log = read_log(tmp_log(_timed(log_frame, t)))
    assert log.sample_period_s == 0.1
    np.testing.assert_array_equal(log.time_s, t)
    assert not any("resampled" in n for n in log.notices)


@pytest.mark.parametrize(("step", "period"), [(0.2496, 0.25), (0.0498, 0.05), (2.03, 2.0), (1.015, 1.0)])
def test_the_round_periods_are_1_2_2_5_and_5_per_decade(tmp_log, log_frame, step, period):
    log = read_log(tmp_log(_timed(log_frame, step * np.arange(300))))
    assert log.sample_period_s == period


def test_a_step_three_percent_off_a_round_period_is_not_snapped(tmp_log, log_frame):
    t = 0.103 * np.arange(300)
    log = read_log(tmp_log(_timed(log_frame, t)))
    assert log.sample_period_s == pytest.approx(0.103, rel=1e-12)
    np.testing.assert_array_equal(log.time_s, t)


def test_a_step_one_and_a_half_percent_off_is_snapped_then_resampled(tmp_log, log_frame):
    """Snapped (within 2 %) to 0.1 s, but every step is then 1.5 % from the period (more than 1 %):
    resampled onto t0 + k·0.1 s."""
    t = 50.0 + 0.1015 * np.arange(300)
    log = read_log(tmp_log(_timed(log_frame, t)))
    assert log.sample_period_s == 0.1
    np.testing.assert_allclose(log.time_s, 50.0 + 0.1 * np.arange(len(log)), rtol=0, atol=1e-9)
    assert log.time_s[-1] <= t[-1] and len(log) == int((t[-1] - t[0]) / 0.1) + 1
    np.testing.assert_allclose(log.column(columns.PUMP_FLOW), 1000.0 + 2.0 * log.time_s, rtol=1e-12)
    assert any("resampled" in n and "300 rows" in n for n in log.notices)


@pytest.mark.parametrize(("wobble", "resampled"), [(0.0009, False), (0.0011, True)])
def test_steps_within_one_percent_are_kept_beyond_are_resampled(tmp_log, log_frame, wobble, resampled):
    """ "When every step is within 1 % of the period the times are kept as they are. Otherwise the log is
    resampled onto t0 + k·period"."""
    steps = 0.1 + wobble * np.where(np.arange(299) % 2 == 0, 1.0, -1.0)
    t = 7.0 + np.r_[0.0, np.cumsum(steps)]
    log = read_log(tmp_log(_timed(log_frame, t)))
    assert log.sample_period_s == 0.1
    assert any("resampled" in n for n in log.notices) == resampled
    if resampled:
        np.testing.assert_allclose(log.time_s, 7.0 + 0.1 * np.arange(len(log)), rtol=0, atol=1e-9)
    else:
        np.testing.assert_array_equal(log.time_s, t)


@pytest.mark.parametrize(("hole", "n_missing"), [(1.4, 0), (1.6, 1), (2.6, 2)])
def test_grid_points_inside_a_step_longer_than_one_and_a_half_periods_are_missing(
    tmp_log, log_frame, hole, n_missing
):
    """ "Grid points inside a step longer than 1.5 periods (rows missing from the file) become NaN, so the
    gap rules decide": short holes are then bridged and flagged."""
    steps = np.full(299, 0.1)
    steps[150] = 0.1 * hole
    t = np.r_[0.0, np.cumsum(steps)]
    log = read_log(tmp_log(_timed(log_frame, t)))
    assert int(log.bridged.sum()) == n_missing
    assert log.segments == ((0, len(log)),)


def test_numeric_seconds_are_not_shifted_to_start_at_zero(tmp_log, log_frame):
    """ "Numeric seconds are kept as they are (not shifted to start at 0)", also when resampled."""
    frame = log_frame()
    frame[columns.TIME] = 3600.0 + frame[columns.TIME]
    assert read_log(tmp_log(frame)).time_s[0] == 3600.0


def test_iso_8601_time_s_is_recognised_without_a_mapping(tmp_log, log_frame):
    """ "A canonical time_s column holding ISO-8601 text is recognised without a mapping": seconds since
    the first sample, with a notice giving the start."""
    frame = log_frame()
    start = pd.Timestamp("2026-03-01T06:00:00Z")
    frame[columns.TIME] = [(start + pd.Timedelta(seconds=s)).isoformat() for s in frame[columns.TIME]]
    log = read_log(tmp_log(frame))
    np.testing.assert_allclose(log.time_s, 0.1 * np.arange(200), atol=1e-9)
    assert any("ISO-8601" in n and "2026-03-01T06:00:00" in n for n in log.notices)


def test_a_log_whose_grid_would_exceed_a_million_samples_is_refused_as_too_irregular(tmp_log, log_frame):
    """ "A log whose grid would exceed 20 times its rows (and a million samples) is refused as too
    irregular": 200 rows 0.1 s apart and one step of 1.1e5 s give a 1.1-million-point grid."""
    t = 0.1 * np.arange(200)
    t[100:] += 110_000.0
    _raises(tmp_log(_timed(log_frame, t, ramp=False)), "too irregular", "200 rows")


def test_a_grid_under_a_million_samples_is_resampled(tmp_log, log_frame):
    """The same log with a 9e4 s step: 900 000 grid points (more than 20 times the rows, fewer than a
    million) are resampled; the hole splits the log."""
    t = 0.1 * np.arange(200)
    t[100:] += 90_000.0
    log = read_log(tmp_log(_timed(log_frame, t, ramp=False)))
    assert len(log) > 900_000
    assert log.segments[0] == (0, 100) and len(log.segments) == 2


# ----------------------------------------------------------------------------------- gaps and segments


@pytest.mark.parametrize(("period", "bridged_rows"), [(0.1, 20), (0.5, 4), (1.0, 3), (2.0, 3)])
def test_gaps_of_up_to_two_seconds_are_bridged_longer_ones_split(tmp_log, log_frame, period, bridged_rows):
    """log_formats.md: "NaN gap of at most 2.0 s [or three sample periods where that is longer]: bridged
    linearly, rows flagged in Log.bridged"; "longer ... left as NaN; Log.segments excludes it". A gap's
    length is its missing rows × period: 2 s at 10 and 2 Hz, three periods at 1 s and 2 s logging."""
    frame = log_frame(n=300, period_s=period)
    frame.loc[100 : 100 + bridged_rows - 1, columns.BIT_PRESSURE] = np.nan
    log = read_log(tmp_log(frame))
    assert log.segments == ((0, 300),)
    np.testing.assert_array_equal(np.flatnonzero(log.bridged), np.arange(100, 100 + bridged_rows))
    before, after = frame[columns.BIT_PRESSURE][99], frame[columns.BIT_PRESSURE][100 + bridged_rows]
    line = before + (after - before) * np.arange(1, bridged_rows + 1) / (bridged_rows + 1)
    np.testing.assert_allclose(log.column(columns.BIT_PRESSURE)[100 : 100 + bridged_rows], line, rtol=1e-12)

    frame.loc[100 + bridged_rows, columns.BIT_PRESSURE] = np.nan  # one more row: longer than the limit
    log = read_log(tmp_log(frame, name="split.csv"))
    assert log.segments == ((0, 100), (101 + bridged_rows, 300))
    assert not log.bridged.any()
    assert np.isnan(log.column(columns.BIT_PRESSURE)[100 : 101 + bridged_rows]).all()


def test_a_row_is_missing_when_any_measured_channel_is_nan(tmp_log, log_frame):
    """Each channel is bridged only where it is NaN; a gap spans rows where any channel is missing."""
    frame = log_frame(n=300)
    frame.loc[100:109, columns.PUMP_PRESSURE] = np.nan
    frame.loc[110:121, columns.CHOKE_FLOW] = np.nan  # together 22 rows = 2.2 s: split
    log = read_log(tmp_log(frame))
    assert log.segments == ((0, 100), (122, 300))
    frame.loc[120:121, columns.CHOKE_FLOW] = 1200.0  # now 20 rows = 2.0 s: bridged
    log = read_log(tmp_log(frame, name="bridged.csv"))
    assert log.segments == ((0, 300),)
    untouched = frame[columns.PUMP_PRESSURE][110:120]
    np.testing.assert_array_equal(log.column(columns.PUMP_PRESSURE)[110:120], untouched)


def test_gap_notices_name_rows_times_and_channels(tmp_log, log_frame):
    """ "The notices name each gap's rows, times and channels"; every notice starts with the file name."""
    frame = log_frame(n=300)
    frame.loc[50:52, columns.annulus_pressure(2)] = np.nan
    frame.loc[200:259, columns.CHOKE_OPENING] = np.nan
    path = tmp_log(frame, name="gappy.csv")
    log = read_log(path)
    bridged = next(n for n in log.notices if "bridged" in n)
    split = next(n for n in log.notices if "segment" in n)
    assert "rows 51-53" in bridged and "t = 5-5.2 s" in bridged and "p_a2_bar" in bridged
    assert "rows 201-260" in split and "t = 20-25.9 s" in split and "u_c_pct" in split
    assert all(n.startswith(f"{path}: ") for n in log.notices)


def test_validate_command_prints_the_handling_and_segments(tmp_log, log_frame, capsys):
    """`drilldiag validate` runs the same reader and prints what it did."""
    frame = log_frame(n=300)
    frame.loc[100:129, columns.BIT_PRESSURE] = np.nan
    assert cli.main(["validate", str(tmp_log(frame))]) == 0
    out = capsys.readouterr().out
    assert "segments  2: 0-9.9 s, 13-29.9 s" in out
    assert "longer than 2 s" in out


@pytest.mark.parametrize("cell", ["", "NA", "nan"])
def test_empty_na_and_nan_cells_are_missing_values(tmp_path, log_frame, cell):
    """log_formats.md, Formats: "Empty cells, `NA`, `nan` are missing values" (then bridged as a gap)."""
    frame = log_frame()
    frame[columns.CHOKE_FLOW] = frame[columns.CHOKE_FLOW].map("{:.6f}".format)
    frame.loc[50:52, columns.CHOKE_FLOW] = cell
    path = tmp_path / "na.csv"
    frame.to_csv(path, index=False)
    log = read_log(path)
    np.testing.assert_array_equal(np.flatnonzero(log.bridged), [50, 51, 52])


def test_a_parquet_datetime_time_column_is_taken_as_timestamps(tmp_log, log_frame):
    """log_formats.md, Formats: in Parquet "a datetime `time_s` column is taken as timestamps"."""
    frame = log_frame()
    frame[columns.TIME] = pd.Timestamp("2026-05-01T12:00:00Z") + pd.to_timedelta(
        frame[columns.TIME], unit="s"
    )
    log = read_log(tmp_log(frame, name="stamped.parquet"))
    np.testing.assert_allclose(log.time_s, 0.1 * np.arange(200), atol=1e-9)
    assert log.sample_period_s == 0.1

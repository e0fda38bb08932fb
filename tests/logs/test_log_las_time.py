"""LAS time logs: the time index found from the file (ETIM, TIME, TIM, DATE + TIME; s, min, h, d), wrapped
files read, LAS 3.0 read where lasio reads it whole and refused otherwise, a cut-off data line named."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from drilldiag.errors import LogError
from drilldiag.logs import read_log

N = 40
PERIOD_S = 1.0
CURVES = (
    "q_p_lpm",
    "u_c_pct",
    "p_p_bar",
    "p_c_bar",
    "q_c_lpm",
    "p_d_bar",
    *(f"p_a{i}_bar" for i in range(1, 5)),
)


@pytest.fixture
def frame(log_frame) -> pd.DataFrame:
    return log_frame(n=N, period_s=PERIOD_S)


def las_text(
    frame: pd.DataFrame,
    index: str = "ETIM.S",
    index_values=None,
    version: str = "2.0",
    wrap: bool = False,
    extra_version: str = "",
) -> str:
    """A LAS file of ``frame``'s canonical curves (named as the canonical columns, in their units)."""
    values = frame["time_s"].to_numpy() if index_values is None else index_values
    header = (
        f"~Version Information\n VERS. {version} : CWLS LOG ASCII STANDARD\n"
        f" WRAP. {'YES' if wrap else 'NO'} : line layout\n{extra_version}"
        "~Well Information\n STRT.S 0 : START\n STOP.S 1 : STOP\n STEP.S 0 : STEP\n"
        " NULL. -999.25 : NULL VALUE\n~Curve Information\n"
        f" {index} : index\n" + "".join(f" {c.upper()}. : {c}\n" for c in CURVES) + "~A\n"
    )
    rows = []
    for v, r in zip(values, frame[list(CURVES)].itertuples(index=False), strict=True):
        cells = " ".join(f"{x:.10g}" for x in r)
        rows.append(f"{v}\n {cells}" if wrap else f"{v} {cells}")
    return header + "\n".join(rows) + "\n"


def _read(tmp_path, text: str, name: str = "rig.las"):
    path = tmp_path / name
    path.write_text(text)
    return read_log(path)


def _assert_same_channels(log, frame):
    for c in CURVES:
        np.testing.assert_allclose(log.frame[c], frame[c], rtol=1e-9, err_msg=c)


@pytest.mark.parametrize(
    ("index", "per_second"),
    [("ETIM.S", 1.0), ("TIME.MIN", 1 / 60), ("TIM.H", 1 / 3600), ("TIME.D", 1 / 86400), ("ELAPSED.MS", 1e3)],
)
def test_time_index_found_from_its_mnemonic_or_unit(tmp_path, frame, index, per_second):
    values = [f"{v:.12g}" for v in frame["time_s"].to_numpy() * per_second]
    log = _read(tmp_path, las_text(frame, index=index, index_values=values))
    np.testing.assert_allclose(log.time_s, frame["time_s"], rtol=1e-9, atol=1e-9)
    mnemonic = index.split(".")[0]
    assert any(f"index curve '{mnemonic}'" in n and "read as time_s" in n for n in log.notices)
    _assert_same_channels(log, frame)


def test_date_and_time_text_curves_make_one_timestamp_index(tmp_path, frame):
    stamps = pd.Timestamp("2019-03-04T23:59:50") + pd.to_timedelta(frame["time_s"], unit="s")
    text = las_text(frame, index="DATE.", index_values=[f"{s:%Y-%m-%d} {s:%H:%M:%S.%f}" for s in stamps])
    text = text.replace(" DATE. : index\n", " DATE. : date\n TIME. : time of day\n")
    log = _read(tmp_path, text)
    np.testing.assert_allclose(log.time_s, frame["time_s"], atol=1e-6)  # across midnight
    assert any("DATE and TIME curves joined" in n for n in log.notices)
    _assert_same_channels(log, frame)


def test_wrapped_las_reads_as_the_unwrapped_file(tmp_path, frame):
    wrapped = _read(tmp_path, las_text(frame, wrap=True), "wrapped.las")
    plain = _read(tmp_path, las_text(frame), "plain.las")
    pd.testing.assert_frame_equal(wrapped.frame, plain.frame)
    assert any("wrapped LAS (WRAP. YES) read" in n for n in wrapped.notices)


def test_space_delimited_las3_is_read(tmp_path, frame):
    log = _read(tmp_path, las_text(frame, version="3.0", extra_version=" DLM. SPACE : delimiter\n"))
    _assert_same_channels(log, frame)


def test_las3_with_commas_is_refused(tmp_path, frame):
    text = las_text(frame, version="3.0", extra_version=" DLM. COMMA : delimiter\n")
    with pytest.raises(LogError, match=r"rig\.las: LAS 3\.0 with the COMMA delimiter is not read"):
        _read(tmp_path, text)


def test_cut_off_data_line_is_named(tmp_path, frame):
    text = las_text(frame).rstrip("\n")
    text = text[: text.rindex(" ")] + "\n"  # the last row loses its last value
    header_lines = text[: text.index("~A")].count("\n") + 1
    refusal = rf"line {header_lines + N} of the file \(row {N} of the ~A data section\) has 10 values, "
    with pytest.raises(LogError, match=refusal + r"~Curve declares 11 \(the file seems cut off\)"):
        _read(tmp_path, text)


def test_index_that_is_not_time_is_left_to_the_mapping(tmp_path, frame):
    text = las_text(frame, index="COUNT.", index_values=list(range(N)))
    with pytest.raises(LogError, match="time_s"):
        _read(tmp_path, text)


@pytest.mark.parametrize(
    ("period_s", "missing_rows", "bridged"), [(10.0, 3, True), (10.0, 4, False), (1.0, 3, True)]
)
def test_slow_logs_bridge_up_to_three_periods(tmp_log, log_frame, period_s, missing_rows, bridged):
    """2 s, or three sample periods where that is longer (docs/log_formats.md, Gaps and segments)."""
    frame = log_frame(n=60, period_s=period_s)
    frame.loc[20 : 20 + missing_rows - 1, "p_c_bar"] = np.nan
    log = read_log(tmp_log(frame))
    assert bool(log.bridged[20 : 20 + missing_rows].all()) is bridged
    assert len(log.segments) == (1 if bridged else 2)


def test_flow_out_in_percent_of_span_needs_the_span(tmp_log, log_frame):
    """A paddle meter's flow-out in % of span is no flow until the mapping gives the span."""
    from drilldiag.errors import ConfigError
    from drilldiag.logs.mapping import parse_mapping

    frame = log_frame(n=50)
    percent = frame.assign(q_c_lpm=frame["q_c_lpm"] / 4000.0 * 100.0).rename(columns={"q_c_lpm": "FLOWOUT"})
    path = tmp_log(percent)
    with pytest.raises(
        ConfigError, match=r"'q_c_lpm' is read in percent of the meter's span.*span_lpm = \.\.\."
    ):
        parse_mapping({"columns": {"q_c_lpm": {"from": "FLOWOUT", "unit": "%"}}}, "rig.toml")
    spec = {"from": "FLOWOUT", "unit": "%", "span_lpm": 4000}
    log = read_log(path, mapping=parse_mapping({"columns": {"q_c_lpm": spec}}, "rig.toml"))
    np.testing.assert_allclose(log.frame["q_c_lpm"], frame["q_c_lpm"], rtol=1e-12)
    assert any("q_c_lpm converted from % of a 4000 L/min span" in n for n in log.notices)
    with pytest.raises(ConfigError, match="applies only to a flow read in percent"):
        parse_mapping({"columns": {"q_c_lpm": {"from": "FLOWOUT", "unit": "gpm", "span_lpm": 4000}}}, "r")
    with pytest.raises(ConfigError, match="positive number"):
        parse_mapping({"columns": {"q_c_lpm": {"from": "FLOWOUT", "unit": "%", "span_lpm": -1}}}, "r")


def test_time_in_milliseconds_read_as_seconds_is_refused(tmp_log, log_frame):
    frame = log_frame(n=50)
    frame["time_s"] *= 1000.0  # a 10 Hz log's time in ms, declared as nothing (seconds)
    with pytest.raises(LogError, match=r"rows are 100 s apart.*sampled every 20 s or faster.*unit = \"ms\""):
        read_log(tmp_log(frame))
    frame["time_s"] /= 5.0  # 20 s: the slowest accepted
    assert read_log(tmp_log(frame)).sample_period_s == 20.0


def test_wild_last_time_stamp_is_a_plain_error(tmp_log, log_frame):
    frame = log_frame(n=100)
    frame.loc[99, "time_s"] = 1e308
    with pytest.raises(LogError, match=r"too irregular.*widest step is from t = 9\.8 s to 1e\+308 s"):
        read_log(tmp_log(frame))

"""read_log on valid files: formats, round trips, mapping files, LAS, kept columns, handlings."""

from __future__ import annotations

import io
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from drilldiag.errors import ConfigError, LogError
from drilldiag.logs import columns, load_mapping, read_log, write_log
from drilldiag.logs.mapping import parse_mapping
from drilldiag.logs.units import BAR_PER_PSI, LPM_PER_US_GALLON_PER_MIN
from drilldiag.logs.validation import MAX_BRIDGE_S


def test_valid_csv_reads_unchanged(tmp_log, log_frame):
    frame = log_frame()
    log = read_log(tmp_log(frame))
    assert list(log.frame.columns) == list(columns.canonical(4))
    np.testing.assert_allclose(log.frame.to_numpy(), frame.to_numpy(), rtol=1e-12)
    assert log.sample_period_s == pytest.approx(0.1)
    assert log.segments == ((0, 200),)
    assert not log.bridged.any()
    assert log.notices == ()
    assert log.n_annulus == 4


@pytest.mark.parametrize(("first", "second"), [("a.csv", "b.parquet"), ("a.parquet", "b.csv")])
def test_round_trip_csv_parquet(tmp_path, tmp_log, log_frame, first, second):
    frame = log_frame()
    frame["ref_q_loss_lpm"] = np.where(frame[columns.TIME] > 10, 150.0, 0.0)
    frame["operator_note"] = ["ok"] * len(frame)
    log = read_log(tmp_log(frame, name=first))
    again = read_log(write_log(log, tmp_path / second))
    pd.testing.assert_frame_equal(again.frame, log.frame, check_dtype=False, rtol=1e-9)
    assert again.segments == log.segments


def test_ref_and_unknown_columns_kept_untouched_after_canonical(tmp_log, log_frame):
    frame = log_frame()
    frame.insert(0, "ref_q_loss_lpm", np.arange(len(frame), dtype=float))
    frame.insert(3, "rig_state", ["drilling"] * len(frame))
    log = read_log(tmp_log(frame))
    assert list(log.frame.columns[-2:]) == ["ref_q_loss_lpm", "rig_state"]
    np.testing.assert_array_equal(log.frame["ref_q_loss_lpm"], frame["ref_q_loss_lpm"])
    assert (log.frame["rig_state"] == "drilling").all()
    assert log.reference_columns() == ("ref_q_loss_lpm",)


@pytest.mark.parametrize("name", ["log.csv", "log.parquet"])
def test_references_left_out_on_request(tmp_log, log_frame, name):
    frame = log_frame()
    frame.insert(0, "ref_q_loss_lpm", np.arange(len(frame), dtype=float))
    frame["operator_note"] = ["ok"] * len(frame)
    path = tmp_log(frame, name=name)
    whole, lean = read_log(path), read_log(path, references=False)
    pd.testing.assert_frame_equal(lean.frame, whole.frame.drop(columns=["ref_q_loss_lpm"]))
    assert lean.reference_columns() == ()
    assert (lean.segments, lean.notices) == (whole.segments, whole.notices)


def test_a_ref_column_a_mapping_renames_is_read_without_references(tmp_path, tmp_log, log_frame):
    frame = log_frame().rename(columns={columns.CHOKE_PRESSURE: "ref_choke"})
    mapping = parse_mapping({"columns": {columns.CHOKE_PRESSURE: "ref_choke"}})
    log = read_log(tmp_log(frame, name="log.parquet"), mapping=mapping, references=False)
    np.testing.assert_array_equal(log.column(columns.CHOKE_PRESSURE), frame["ref_choke"])


def test_bytes_and_file_objects_with_name(tmp_log, log_frame):
    path = tmp_log(log_frame(), name="up.parquet")
    data = path.read_bytes()
    from_bytes = read_log(data, name="upload.parquet")
    from_file = read_log(io.BytesIO(data), name="upload.parquet")
    assert from_bytes.source == "upload.parquet"
    pd.testing.assert_frame_equal(from_bytes.frame, from_file.frame)
    with pytest.raises(TypeError):
        read_log(data)  # no name: the format is unknown


def test_missing_backpressure_flow_is_zero_with_notice(tmp_log, log_frame):
    log = read_log(tmp_log(log_frame().drop(columns=columns.BACKPRESSURE_PUMP_FLOW)))
    assert (log.column(columns.BACKPRESSURE_PUMP_FLOW) == 0).all()
    assert any("q_bpp_lpm" in n and "0" in n for n in log.notices)


def test_pump_stop_is_not_an_error(tmp_log, log_frame):
    frame = log_frame()
    frame.loc[50:120, [columns.PUMP_FLOW, columns.CHOKE_FLOW]] = 0.0
    frame.loc[60:70, columns.CHOKE_FLOW] = -3.0  # meter noise at rest, within the tolerance
    log = read_log(tmp_log(frame))
    assert log.segments == ((0, 200),)


def test_short_gap_bridged_linearly_and_flagged(tmp_log, log_frame):
    frame = log_frame()
    original = frame[columns.PUMP_PRESSURE].copy()
    frame.loc[40:44, columns.PUMP_PRESSURE] = np.nan  # 5 samples = 0.5 s
    log = read_log(tmp_log(frame))
    assert log.segments == ((0, 200),)
    np.testing.assert_array_equal(np.flatnonzero(log.bridged), np.arange(40, 45))
    line = np.interp(np.arange(40, 45), [39, 45], [original[39], original[45]])
    np.testing.assert_allclose(log.column(columns.PUMP_PRESSURE)[40:45], line, rtol=1e-12)
    notice = next(n for n in log.notices if "bridged" in n)
    assert "rows 41-45" in notice and "p_p_bar" in notice


def test_gap_at_the_bridge_limit_is_bridged_and_one_more_sample_splits(tmp_log, log_frame):
    n_limit = round(MAX_BRIDGE_S / 0.1)
    frame = log_frame(n=300)
    frame.loc[100 : 100 + n_limit - 1, columns.annulus_pressure(3)] = np.nan
    assert read_log(tmp_log(frame)).segments == ((0, 300),)
    frame.loc[100 + n_limit, columns.annulus_pressure(3)] = np.nan
    log = read_log(tmp_log(frame))
    assert log.segments == ((0, 100), (101 + n_limit, 300))
    assert np.isnan(log.column(columns.annulus_pressure(3))[100 : 101 + n_limit]).all()
    assert any("2 separate segment" in n for n in log.notices)


def test_gaps_at_the_ends_are_excluded_from_segments(tmp_log, log_frame):
    frame = log_frame()
    frame.loc[0:2, columns.CHOKE_PRESSURE] = np.nan
    frame.loc[197:, columns.BIT_PRESSURE] = np.nan
    assert read_log(tmp_log(frame)).segments == ((3, 197),)


def test_irregular_sampling_resampled_to_median_step(tmp_log, log_frame):
    frame = log_frame(n=400)
    rng = np.random.default_rng(3)
    frame[columns.TIME] += rng.uniform(-0.02, 0.02, len(frame))
    frame[columns.PUMP_FLOW] = 1000 + 10 * frame[columns.TIME]  # linear: interpolation is exact
    frame["ref_q_loss_lpm"] = np.where(frame[columns.TIME] > 20, 100.0, 0.0)
    log = read_log(tmp_log(frame))
    assert log.sample_period_s == pytest.approx(0.1)
    np.testing.assert_allclose(np.diff(log.time_s), 0.1, rtol=1e-9)
    np.testing.assert_allclose(log.column(columns.PUMP_FLOW), 1000 + 10 * log.time_s, rtol=1e-12)
    assert set(log.frame["ref_q_loss_lpm"]) <= {0.0, 100.0}  # nearest sample, never blended
    assert any("resampled" in n for n in log.notices)


def test_missing_rows_become_a_gap_on_the_grid(tmp_log, log_frame):
    frame = log_frame(n=300).drop(index=range(100, 160)).reset_index(drop=True)  # 6 s of rows missing
    log = read_log(tmp_log(frame))
    assert len(log) == 300
    assert log.segments == ((0, 100), (160, 300))


def test_mapping_renames_and_converts_field_units(tmp_path, log_frame):
    frame = log_frame()
    field = pd.DataFrame(
        {
            "TIME": pd.Timestamp("2024-03-01T12:00:00Z") + pd.to_timedelta(frame[columns.TIME], unit="s"),
            "MFIA": frame[columns.PUMP_FLOW] / LPM_PER_US_GALLON_PER_MIN,
            "CHKO": frame[columns.CHOKE_OPENING] / 100,
            "SPPA": frame[columns.PUMP_PRESSURE] / BAR_PER_PSI,
            "CHKP": frame[columns.CHOKE_PRESSURE] * 100,  # kPa
            "MFOA": frame[columns.CHOKE_FLOW] / 60,  # L/s
            "BITP": frame[columns.BIT_PRESSURE] / 10,  # MPa
            **{f"APWD{i}": frame[columns.annulus_pressure(i)] for i in range(1, 5)},
        }
    )
    field["TIME"] = field["TIME"].dt.strftime("%Y-%m-%dT%H:%M:%S.%fZ")
    field.to_csv(tmp_path / "rig.csv", index=False)
    (tmp_path / "rig.toml").write_text(
        """
[columns]
time_s = { from = "TIME", unit = "iso8601" }
q_p_lpm = { from = "MFIA", unit = "gpm" }
u_c_pct = { from = "CHKO", unit = "fraction" }
p_p_bar = { from = "SPPA", unit = "psi" }
p_c_bar = { from = "CHKP", unit = "kPa" }
q_c_lpm = { from = "mfoa", unit = "L/s" }
p_d_bar = { from = "BITP", unit = "MPa" }
p_a1_bar = "APWD1"
p_a2_bar = "APWD2"
p_a3_bar = "APWD3"
p_a4_bar = { from = "APWD4", unit = "bar" }
"""
    )
    log = read_log(tmp_path / "rig.csv", mapping=tmp_path / "rig.toml")
    expected = frame[list(columns.canonical(4))]
    np.testing.assert_allclose(
        log.frame[expected.columns].to_numpy(), expected.to_numpy(), rtol=1e-9, atol=1e-9
    )
    assert any("ISO-8601" in n for n in log.notices)
    assert any("p_p_bar converted from psi" in n for n in log.notices)


def test_semicolon_and_decimal_comma_through_mapping(tmp_path, log_frame):
    frame = log_frame()
    frame.to_csv(tmp_path / "eu.csv", index=False, sep=";", decimal=",")
    (tmp_path / "eu.toml").write_text('[csv]\ndelimiter = ";"\ndecimal = ","\n')
    log = read_log(tmp_path / "eu.csv", mapping=tmp_path / "eu.toml")
    np.testing.assert_allclose(log.frame.to_numpy(), frame.to_numpy(), rtol=1e-12)


def test_mapping_to_a_channel_the_file_lacks(tmp_path, tmp_log, log_frame):
    (tmp_path / "m.toml").write_text('[columns]\np_p_bar = "SPPA"\n')
    with pytest.raises(LogError, match=r"'SPPA' to 'p_p_bar'.*no such channel"):
        read_log(tmp_log(log_frame().drop(columns=columns.PUMP_PRESSURE)), mapping=tmp_path / "m.toml")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('[columns]\np_p_bar = { from = "SPPA", unit = "gpm" }\n', "unknown unit 'gpm' for 'p_p_bar'"),
        ('[columns]\np_p_bar = { from = "SPPA", scale = 2 }\n', "unknown field"),
        ('[columns]\np_p_bar = "A"\np_c_bar = "A"\n', "feeds both"),
        ('[csv]\ndelimiter = ";;"\n', "single character"),
        ("[colums]\n", "unknown table"),
        ("not toml [", "not a valid TOML"),
    ],
)
def test_bad_mapping_files_name_file_and_key(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match) as info:
        load_mapping(path)
    assert "bad.toml" in str(info.value)


LAS = """~Version Information
 VERS.   2.0 : CWLS LOG ASCII STANDARD - VERSION 2.0
 WRAP.   NO  : One line per time step
~Well Information
 STRT.S   0.0 : START TIME
 STOP.S   {stop} : STOP TIME
 STEP.S   0.1 : STEP
 NULL.    -999.25 : NULL VALUE
 WELL.    FLOW LOOP : WELL
~Curve Information
 TIME.S      : elapsed time
 MFIA.GPM    : pump flow in
 CHKO.%      : choke opening
 SPPA.PSI    : standpipe pressure
 CHKP.BAR    : choke pressure
 MFOA.L/MIN  : flow out
 BITP.BAR    : bit pressure
 PA1.BAR     : annulus 1
 PA2.BAR     : annulus 2
 PA3.BAR     : annulus 3
 PA4.BAR     : annulus 4
~A
{rows}
"""


def _las_text(frame: pd.DataFrame) -> str:
    rows = [
        " ".join(
            f"{v:.9g}"
            for v in (
                r.time_s,
                r.q_p_lpm / LPM_PER_US_GALLON_PER_MIN,
                r.u_c_pct,
                r.p_p_bar / BAR_PER_PSI,
                r.p_c_bar,
                r.q_c_lpm,
                r.p_d_bar,
                r.p_a1_bar,
                r.p_a2_bar,
                r.p_a3_bar,
                r.p_a4_bar,
            )
        )
        for r in frame.itertuples()
    ]
    return LAS.format(stop=frame[columns.TIME].iloc[-1], rows="\n".join(rows))


def test_las_time_indexed_with_curve_units(tmp_path, log_frame):
    frame = log_frame(n=50)
    (tmp_path / "rig.las").write_text(_las_text(frame))
    (tmp_path / "las.toml").write_text(
        '[columns]\ntime_s = "TIME"\nq_p_lpm = "MFIA"\nu_c_pct = "CHKO"\np_p_bar = "SPPA"\np_c_bar = "CHKP"\n'
        'q_c_lpm = "MFOA"\np_d_bar = "BITP"\np_a1_bar = "PA1"\np_a2_bar = "PA2"\np_a3_bar = "PA3"\n'
        'p_a4_bar = "PA4"\n'
    )
    log = read_log(tmp_path / "rig.las", mapping=tmp_path / "las.toml")
    expected = frame[list(columns.canonical(4))]
    np.testing.assert_allclose(
        log.frame[expected.columns].to_numpy(), expected.to_numpy(), rtol=1e-7, atol=1e-6
    )
    assert any("converted from GPM" in n for n in log.notices)


def test_las_null_value_is_a_gap(tmp_path, log_frame):
    lines = _las_text(log_frame(n=50)).splitlines()
    data_start = lines.index("~A") + 1
    fields = lines[data_start + 10].split()
    fields[3] = "-999.25"
    lines[data_start + 10] = " ".join(fields)
    (tmp_path / "gap.las").write_text("\n".join(lines) + "\n")
    mapping = {
        "columns": {
            "time_s": "TIME",
            "q_p_lpm": "MFIA",
            "u_c_pct": "CHKO",
            "p_p_bar": "SPPA",
            "p_c_bar": "CHKP",
            "q_c_lpm": "MFOA",
            "p_d_bar": "BITP",
            **{f"p_a{i}_bar": f"PA{i}" for i in range(1, 5)},
        },
    }
    log = read_log(tmp_path / "gap.las", mapping=parse_mapping(mapping))
    assert log.bridged[10] and log.bridged.sum() == 1


def test_depth_indexed_las_is_refused(tmp_path):
    text = LAS.replace("TIME.S      : elapsed time", "DEPT.M      : depth").format(stop=0.1, rows="0 " * 11)
    (tmp_path / "depth.las").write_text(text)
    with pytest.raises(LogError, match="depth"):
        read_log(tmp_path / "depth.las")


def test_canonical_names_in_other_case_are_recognised(tmp_log, log_frame):
    frame = log_frame()
    frame.columns = [c.upper() for c in frame.columns]
    log = read_log(tmp_log(frame))
    assert list(log.frame.columns) == list(columns.canonical(4))
    assert any("'P_P_BAR' read as 'p_p_bar'" in n for n in log.notices)


def test_nan_in_ref_or_unknown_columns_never_splits(tmp_log, log_frame):
    frame = log_frame()
    frame["ref_q_loss_lpm"] = np.nan
    frame["note"] = np.where(np.arange(len(frame)) % 7 == 0, "x", None)
    log = read_log(tmp_log(frame))
    assert log.segments == ((0, 200),) and not log.bridged.any()
    assert log.frame["ref_q_loss_lpm"].isna().all()


def test_the_mapping_example_in_the_docs_parses():
    text = (Path(__file__).parents[2] / "docs" / "log_formats.md").read_text()
    block = text.split("```toml\n", 1)[1].split("```", 1)[0]
    mapping = parse_mapping(tomllib.loads(block), "docs/log_formats.md")
    assert mapping.targets["p_p_bar"].source == "SPPA" and mapping.targets["p_p_bar"].unit == "psi"
    assert mapping.delimiter == ";" and mapping.decimal == ","

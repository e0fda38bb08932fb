"""The dashboard's log library (drilldiag app --library): each log with its own well and mapping, the
well switch, uploaded TOML files under their content hash, and the plain messages of bad sidecars."""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pytest
from app_fakes import LONG_WELL, SHORT_WELL, FakeCore, synthetic_frame, write_library
from drilldiag_app import create_app
from drilldiag_app.engine import BUNDLED_WELL, NO_MAPPING, DrilldiagCore, Engine
from drilldiag_app.figures.schematic import SchematicState, schematic_figure, tick_step_m
from drilldiag_app.views.review.navigation import parse_clock, time_window

from drilldiag.errors import ConfigError, LogError
from drilldiag.pipeline.settings import DiagnoserSettings

FIRST, SECOND, DAY = "library:loop/first.csv", "library:loop/second.parquet", "library:long/day.parquet"


@pytest.fixture
def library(tmp_path):
    return write_library(tmp_path / "library")


@pytest.fixture
def engine(sample_dir, tmp_path, fake_core, library):
    return Engine(sample_dir, tmp_path / "cache", core=fake_core, library=library)


def test_every_log_of_the_library_is_offered_beside_the_bundled_cases(engine):
    values = [o["value"] for o in engine.log_options()]
    assert values == ["loss_demo", DAY, FIRST, SECOND]
    assert [o["value"] for o in engine.well_options()] == [
        BUNDLED_WELL,
        "library:long/day.well.toml",
        "library:loop/well.toml",
    ]


def test_each_log_takes_its_own_well_and_says_where_it_comes_from(engine):
    first, day = engine.choice(FIRST), engine.choice(DAY)
    assert (first.well_id, first.well_source) == ("library:loop/well.toml", "folder well.toml")
    assert (day.well_id, day.well_source) == ("library:long/day.well.toml", "day.well.toml")
    assert engine.choice("loss_demo").well_source == "bundled flow loop"
    text = engine.describe_well(first.well_id, FIRST)
    assert "700 m test loop" in text and "loop/well.toml" in text and "folder well.toml" in text
    assert "3 annulus sensors" in text
    assert "chosen instead of" in engine.describe_well(BUNDLED_WELL, FIRST)


def test_each_log_is_diagnosed_with_its_own_well_and_the_key_holds_the_files(engine, fake_core, library):
    s = DiagnoserSettings()
    keys = {log: engine.run(log, (0.0, 600.0), s) for log in (FIRST, SECOND, DAY)}
    assert fake_core.wells == [SHORT_WELL["name"], SHORT_WELL["name"], LONG_WELL["name"]]
    assert engine.run_well(keys[FIRST]).annulus.length_m == 700.0
    assert engine.run_well(keys[DAY]).annulus.length_m == 1000.0
    assert engine.run_log(keys[FIRST]).n_annulus == 3
    # Another content of the same well file is another diagnosis.
    well = library / "loop" / "well.toml"
    well.write_text(well.read_text().replace("nozzle_area_m2 = 0.00045", "nozzle_area_m2 = 0.0005"))
    assert engine.run(FIRST, (0.0, 600.0), s) != keys[FIRST] and fake_core.diagnoses == 4


def test_the_truth_file_gives_the_default_interval_and_a_bad_one_is_named(engine, library):
    interval = engine.default_interval(SECOND)
    assert (interval.start_s, interval.end_s, interval.automatic) == (100.0, 700.0, False)
    (library / "loop" / "second.truth.json").write_text(json.dumps({"calibration": [700, 100]}))
    interval = engine.default_interval(SECOND)
    assert (
        interval.automatic and "second.truth.json" in interval.source and "'calibration'" in interval.source
    )
    # The automatic rule's end (last sample + one period) as the End field shows it: to the millisecond,
    # and the rule's last sample still inside the interval.
    log = engine.log(SECOND)
    inside = log.time_s[(log.time_s >= interval.start_s) & (log.time_s < interval.end_s)]
    assert interval.end_s == round(interval.end_s, 3) and interval.end_s - inside[-1] == pytest.approx(0.1)


def test_a_malformed_well_sidecar_is_a_message_naming_file_and_key(engine, library):
    well = library / "loop" / "well.toml"
    well.write_text(well.read_text().replace("inner_diameter_m = 0.124", "inner_diameter = 0.124"))
    with pytest.raises(ConfigError, match=r"loop/well\.toml: missing key 'drillstring\.inner_diameter_m'"):
        engine.log(FIRST)
    well.write_text("name = [")
    with pytest.raises(ConfigError, match=r"loop/well\.toml: not valid TOML"):
        engine.log(FIRST)


def test_a_well_whose_annulus_sensors_do_not_match_the_log_is_named(engine):
    with pytest.raises(
        LogError, match=r"first\.csv.*3 annulus pressure.*flow_loop\.toml.* 4 annulus sensors"
    ):
        engine.log(FIRST, BUNDLED_WELL, NO_MAPPING)


def test_ids_from_the_browser_cannot_leave_the_library(engine, tmp_path):
    (tmp_path / "secret.csv").write_text("x")
    for crafted in ("library:../secret.csv", "library:/etc/passwd", "library:loop/well.toml"):
        with pytest.raises(LogError):
            engine.log(crafted)


def test_an_uploaded_well_is_kept_under_its_content_hash(engine, tmp_path, fake_core):
    text = (tmp_path / "library" / "loop" / "well.toml").read_bytes()
    well_id = engine.add_toml_upload("well", "../../My well.toml", text)
    stored = list((tmp_path / "cache" / "uploads").iterdir())
    assert len(stored) == 1 and stored[0].name == f"{well_id.split(':', 1)[1]}.well.toml"
    assert engine.well_config(well_id).name == SHORT_WELL["name"]
    frame = synthetic_frame(900.0, n_annulus=3).to_csv(index=False).encode()
    log_id, log = engine.add_upload("mine.csv", frame, well_id)
    assert log.n_annulus == 3
    engine.run(log_id, (0.0, 300.0), DiagnoserSettings(), well_id=well_id)
    assert fake_core.wells[-1] == SHORT_WELL["name"]
    with pytest.raises(ConfigError, match=r"uploaded My well\.toml: missing key") as err:
        engine.add_toml_upload("well", "My well.toml", b'name = "x"\n')
    assert str(tmp_path) not in str(err.value)


def test_an_uploaded_mapping_renames_the_channels_of_a_log(sample_dir, tmp_path, library):
    engine = Engine(sample_dir, tmp_path / "cache", core=DrilldiagCore(), library=library)
    frame = synthetic_frame(900.0).rename(columns={"p_p_bar": "SPPA"})
    mapping_id = engine.add_toml_upload("mapping", "rig.toml", b'[columns]\np_p_bar = "SPPA"\n')
    _, log = engine.add_upload("rig.csv", frame.to_csv(index=False).encode(), BUNDLED_WELL, mapping_id)
    assert "p_p_bar" in log.frame.columns


def _data_url(data: bytes) -> str:
    return "data:text/plain;base64," + base64.b64encode(data).decode()


def test_choosing_a_library_log_sets_its_well_and_a_bad_sidecar_is_plain(
    sample_dir, tmp_path, library, fake_core
):
    from dash_calls import CallbackCaller

    call = CallbackCaller(create_app(sample_dir, tmp_path / "cache", core=fake_core, library=library))
    out = call("log.value", {"log.value": FIRST}, ["log.value"])
    assert out["well"]["value"] == "library:loop/well.toml" and out["mapping"]["value"] == NO_MAPPING
    assert out["log"]["value"] == FIRST
    text = call(
        "well-text.children", {"well.value": "library:loop/well.toml", "log.value": FIRST}, ["well.value"]
    )
    assert "700 m test loop" in text["well-text"]["children"]
    (library / "loop" / "well.toml").write_text("[fluid]\ndensity_kg_m3 = 998.0\n")
    out = call("log.value", {"log.value": FIRST}, ["log.value"])
    message = out["data-message"]["children"]
    assert "loop/well.toml: missing key" in message and "Traceback" not in message
    assert out["data-message"]["className"] == "message error"
    wrong = call(
        "well-text.children", {"well.value": "library:loop/well.toml", "log.value": FIRST}, ["well.value"]
    )
    assert "missing key" in wrong["well-text"]["children"]


def test_a_time_typed_in_is_read_as_the_cli_prints_it():
    assert parse_clock("1:02:03") == 3723.0 and parse_clock("02:03") == 123.0 and parse_clock("75") == 75.0
    for bad in ("", "1:75:00", "a:b", "1:2:3:4", "-5"):
        assert parse_clock(bad) is None
    assert time_window(100.0, (0.0, 86400.0)) == (0.0, 400.0)
    assert time_window(43200.0, (0.0, 86400.0)) == (42900.0, 43500.0)


def test_the_schematic_draws_the_chosen_wells_segments_and_sensors(engine):
    well = engine.well_config("library:loop/well.toml")
    fig = schematic_figure(well, SchematicState(10.0, "lost_circulation", 2, 100.0, "lpm"))
    segments = {s.name: s for s in fig.layout.shapes if (s.name or "").startswith("segment")}
    assert sorted(segments) == ["segment 1", "segment 2", "segment 3"]
    # Unrolled: distance d from the bit is drawn at x = 700 - d; segment 2 is 250-450 m from the bit.
    assert (segments["segment 2"].x0, segments["segment 2"].x1) == (250.0, 450.0)
    sensors = [a.text for a in fig.layout.annotations if str(a.text).startswith("p_a")]
    assert sensors == ["p_a1", "p_a2", "p_a3"]
    assert list(fig.layout.xaxis.ticktext) == ["0", "100", "200", "300", "400", "500", "600", "700"]
    assert tick_step_m(1400.0) == 200 and tick_step_m(4500.0) == 1000


def test_a_running_diagnosis_reports_its_progress_in_percent(sample_dir, tmp_path, library):
    engine = Engine(sample_dir, tmp_path / "cache", core=FakeCore(delay_s=1.6), library=library)
    said: list[str] = []
    engine.run(FIRST, (0.0, 600.0), DiagnoserSettings(), progress=said.append)
    shown = [re.fullmatch(r"Diagnosing: (\d+) % \((.+)\)", s) for s in said if s.startswith("Diagnosing: ")]
    percents = [int(m[1]) for m in shown]
    # The core's own fractions, passed on every PROGRESS_PERIOD_S with its stage's name, kept below 100.
    assert len(percents) >= 2 and percents == sorted(percents) and all(0 <= p <= 99 for p in percents)
    assert {m[2] for m in shown} <= {"stand-in", "done"} and percents[-1] >= 50


def test_a_zoom_re_downsamples_the_recorded_lines_as_a_rebuilt_figure_would(dash_app):
    from dash_calls import CallbackCaller

    call = CallbackCaller(dash_app)
    key = dash_app.engine.run("loss_demo", (0.0, 600.0), DiagnoserSettings())
    values = {"run.data": {"key": key, "log": "loss_demo"}, "x-range.data": None}
    call("fig-measured.figure...fig-params", values, ["run.data"])  # the run's first view, made once
    zoom = {**values, "x-range.data": [1100.0, 1600.0]}
    call("fig-measured.figure...fig-params", zoom, ["x-range.data"])  # the first zoom records the lines
    assert set(dash_app.engine.kept(f"series:{key}")) == {"fig-measured", "fig-params", "fig-stats"}
    fast = call("fig-measured.figure...fig-params", zoom, ["x-range.data"])
    # The figures built for the range (as for a link that names it) draw the same lines.
    rebuilt = call("fig-measured.figure...fig-params", zoom, ["run.data"])
    for graph in ("fig-measured", "fig-params", "fig-stats"):
        data = rebuilt[graph]["figure"]["data"]
        fast_ops = {
            tuple(op["location"]): op["params"]["value"] for op in fast[graph]["figure"]["operations"]
        }
        lines = [k for k in fast_ops if k[0] == "data"]
        assert sum(1 for k in lines if k[-1] == "x") >= 2, "every line is patched"
        for k in lines:  # the zoom sends float32 typed arrays of the rebuilt figure's values
            _, i, axis = k
            np.testing.assert_array_equal(
                _as_float32(fast_ops[k]), _as_float32(data[i][axis]), err_msg=f"{graph} {k}"
            )
        assert fast_ops[("layout", "xaxis", "range")] == [1100.0 / 60, 1600.0 / 60]


def _as_float32(value):
    """A patched value to compare: a plotly.js typed array (dtype f4, bdata) decoded, a list of numbers
    as float32, anything else (layout flags, ranges) as it is."""
    if isinstance(value, dict) and "bdata" in value:
        return np.frombuffer(base64.b64decode(value["bdata"]), dtype="<" + value["dtype"]).astype(np.float32)
    if isinstance(value, list | tuple) and value and all(isinstance(v, int | float) for v in value):
        return np.asarray(value, dtype=np.float32)
    return value

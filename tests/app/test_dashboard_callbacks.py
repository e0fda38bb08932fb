"""Callbacks through Dash's own endpoint, without a browser (see conftest.CallbackCaller)."""

from __future__ import annotations

import base64

import numpy as np
import pytest
from drilldiag_app.views.settings import parsing

from drilldiag.errors import LogError
from drilldiag.pipeline.settings import DiagnoserSettings

SELECT_LOG = "..log.value...log.options"


def _data_url(data: bytes) -> str:
    return "data:text/csv;base64," + base64.b64encode(data).decode()


@pytest.fixture
def run_data(dash_app):
    key = dash_app.engine.run("loss_demo", (0.0, 600.0), DiagnoserSettings())
    return {"key": key, "log": "loss_demo"}


def test_a_link_reproduces_log_interval_and_settings(call):
    out = call(
        SELECT_LOG, {"url.search": "?log=loss_demo&cal=30:500&nd=120&pfad=1e-05&det=gaussian"}, ["url.search"]
    )
    assert out["log"]["value"] == "loss_demo"
    assert (out["cal-start"]["value"], out["cal-end"]["value"]) == (30.0, 500.0)
    assert out["n-d"]["value"] == 120 and out["pfa-d"]["value"] == "1e-05"
    assert out["detector"]["value"] == "gaussian" and out["tabs"]["value"] == "review"


def test_opening_a_case_takes_its_truth_calibration(call):
    out = call(
        SELECT_LOG,
        {
            '{"name":["ALL"],"type":"open-case"}.n_clicks': [
                {"id": {"type": "open-case", "name": "loss_demo"}, "property": "n_clicks", "value": 1}
            ]
        },
        ['{"name":"loss_demo","type":"open-case"}.n_clicks'],
    )
    assert out["log"]["value"] == "loss_demo" and out["cal-end"]["value"] == 600.0


def test_a_broken_upload_shows_the_readers_words_not_a_traceback(call):
    out = call(
        SELECT_LOG,
        {"upload.contents": _data_url(b"depth,rop\n1,2\n"), "upload.filename": "broken.csv"},
        ["upload.contents"],
    )
    message = out["data-message"]["children"]
    assert "broken.csv" in message and "required column" in message and "Traceback" not in message
    assert out["data-message"]["className"] == "message error"
    assert out["upload"]["contents"] is None, "contents are cleared so they are not re-sent"


def test_the_upload_limit_is_enforced_on_the_server():
    with pytest.raises(LogError, match=r"big.csv is 2.0 MB; the upload limit is 1 MB"):
        parsing.decode_upload(_data_url(b"x" * 2 * parsing.MEGABYTE), "big.csv", parsing.MEGABYTE)
    with pytest.raises(LogError, match="damaged"):
        parsing.decode_upload("no comma here", "odd.csv", parsing.MEGABYTE)


def test_a_good_upload_becomes_a_log_choice(call, sample_dir):
    data = (sample_dir / "loss_demo.csv").read_bytes()
    out = call(
        SELECT_LOG, {"upload.contents": _data_url(data), "upload.filename": "mine.csv"}, ["upload.contents"]
    )
    assert out["log"]["value"].startswith("upload:")
    assert {"label": "Uploaded: mine.csv", "value": out["log"]["value"]} in out["log"]["options"]


def test_review_figures_build_then_patch_on_zoom(call, run_data):
    values = {"run.data": run_data, "x-range.data": None}
    out = call("fig-measured.figure...fig-params", values, ["run.data"])
    stats = out["fig-stats"]["figure"]
    assert any(t["name"] == "t-GLRT" for t in stats["data"])
    assert stats["layout"]["shapes"][0]["name"] == "cursor"
    assert out["drawn"]["data"] == run_data["key"], "cursor patches wait for this"
    zoomed = call(
        "fig-measured.figure...fig-params", {**values, "x-range.data": [1100.0, 1600.0]}, ["x-range.data"]
    )
    patch = zoomed["fig-stats"]["figure"]
    assert patch["__dash_patch_update"] == "__dash_patch_update"
    ranges = [op for op in patch["operations"] if op["location"] == ["layout", "xaxis", "range"]]
    assert ranges[0]["params"]["value"] == [1100.0 / 60, 1600.0 / 60]
    # The lines' data as float32 typed arrays (plotly.js decodes them), inside the range.
    xs = [op["params"]["value"] for op in patch["operations"] if op["location"][-1] == "x"]
    assert xs and all(x["dtype"] == "f4" for x in xs)
    minutes = np.frombuffer(base64.b64decode(xs[0]["bdata"]), dtype="<f4")
    assert minutes[1] >= 1100.0 / 60 - 0.1 and minutes[-2] <= 1600.0 / 60 + 0.1
    # The truth file's incident is drawn as reference on the full figure.
    assert [s["name"] for s in stats["layout"]["shapes"] if s["name"].startswith("truth:")] == [
        "truth:lost_circulation"
    ]
    assert "0:18:20 to 0:26:40" in zoomed["review-range"]["children"]


def test_navigation_ignores_autosize_and_follows_zoom(call, run_data):
    base = {"run.data": run_data}
    assert (
        call(
            "x-range.data", {**base, "fig-stats.relayoutData": {"autosize": True}}, ["fig-stats.relayoutData"]
        )
        == {}
    )
    out = call(
        "x-range.data",
        {**base, "fig-stats.relayoutData": {"xaxis.range[0]": 10, "xaxis.range[1]": 20}},
        ["fig-stats.relayoutData"],
    )
    assert out["x-range"]["data"] == [600.0, 1200.0]


def test_a_slider_move_patches_the_threshold_and_changes_the_readouts(call, run_data):
    values = {
        "run.data": run_data,
        "tune-stat.value": "g_det_t",
        "h1-start.value": 1200.0,
        "h1-end.value": 1500.0,
        "pfa-slider.value": -6,
        "pd-slider.value": 0.5,
        "tabs.value": "tuning",
    }
    full = call("fig-weibull.figure", values, ["run.data"])
    assert len(full["fig-weibull"]["figure"]["data"]) == 4  # H0 and H1 samples, each with its fitted line
    moved = call("fig-weibull.figure", {**values, "pfa-slider.value": -3}, ["pfa-slider.value"])
    assert moved["fig-weibull"]["figure"]["__dash_patch_update"] == "__dash_patch_update"

    def cell(out, id_):
        rows = out["readouts"]["children"]["props"]["children"][0]["props"]["children"]
        for row in rows:
            td = row["props"]["children"][1]["props"]
            if td["id"] == id_:
                return float(td["children"])
        raise KeyError(id_)

    assert cell(moved, "ro-h") < cell(full, "ro-h"), "a larger P_FA lowers the threshold"
    assert cell(moved, "ro-pd") >= cell(full, "ro-pd")
    by_pd = call("fig-weibull.figure", {**values, "pd-slider.value": 0.9}, ["pd-slider.value"])
    assert cell(by_pd, "ro-pd") == pytest.approx(0.9, abs=1e-3)
    # The toy H1 statistic is far above H0, so P_FA underflows: the P_FA slider parks at its minimum.
    assert by_pd["pfa-slider"]["value"] == -10


def test_dragging_on_the_strip_sets_the_calibration_interval(call):
    out = call(
        "cal-start.value@", {"overview.selectedData": {"range": {"x": [2.5, 9.0]}}}, ["overview.selectedData"]
    )
    assert (out["cal-start"]["value"], out["cal-end"]["value"]) == (150.0, 540.0)
    assert call("cal-start.value@", {"overview.selectedData": None}, ["overview.selectedData"]) == {}


def test_two_sessions_on_different_logs_see_only_their_own_run(call, dash_app, run_data, sample_dir):
    other_id, _ = dash_app.engine.add_upload(
        "short.csv", (sample_dir / "loss_demo.csv").read_bytes()[:400_000]
    )
    other = {"key": dash_app.engine.run(other_id, (0.0, 100.0), DiagnoserSettings()), "log": other_id}
    mine = call("events-table.children", {"run.data": run_data}, ["run.data"])
    theirs = call("events-table.children", {"run.data": other}, ["run.data"])
    assert mine["time-slider"]["max"] == pytest.approx(2399.9)
    assert theirs["time-slider"]["max"] < 200.0, "the other session's log is its own, shorter one"


def test_an_unexpected_failure_is_one_plain_line(call, fake_core, monkeypatch):
    def broken(source, name, well, mapping):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(fake_core, "read_log", broken)
    out = call(
        SELECT_LOG, {"upload.contents": _data_url(b"x"), "upload.filename": "odd.csv"}, ["upload.contents"]
    )
    message = out["data-message"]["children"]
    assert message.startswith("Internal error (ZeroDivisionError") and "Traceback" not in message


def test_without_a_run_after_a_failure_the_review_plots_are_cleared_and_say_so(call):
    values = {
        "run.data": None,
        "x-range.data": None,
        "run-status.children": "x.csv: no good",
        "log.value": "x",
    }
    out = call("fig-measured.figure...fig-params", values, ["run.data"])
    for graph in ("fig-measured", "fig-params", "fig-stats"):
        assert out[graph]["figure"]["data"] == [] and not out[graph]["figure"]["layout"].get("shapes")
    assert out["review-range"]["children"] == "The diagnosis of x failed: x.csv: no good"

"""The shareable report (app/report/) over the stand-in core: a 2-hour 10 Hz log stays under 20 MB with
many events, reviews show as given (else "not reviewed"), text is escaped, figures keep their extremes,
and the review view's button downloads the report of the run on show."""

from __future__ import annotations

import html
import re

import numpy as np
import plotly.graph_objects as go
import pytest
from app_fakes import FakeCore, synthetic_frame
from drilldiag_app.engine import Engine
from drilldiag_app.report import ReportInput, build_report, content_sha256, reviews_from_dicts
from drilldiag_app.report import figures as report_figures
from drilldiag_app.report.sections import NOT_REVIEWED

from drilldiag.errors import DrilldiagError
from drilldiag.logs import columns
from drilldiag.pipeline.report import event_cells
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.well import load_well

MAX_REPORT_BYTES = 20_000_000
TWO_HOURS_S = 7200.0


def _report_input(frame, name="two_hours.csv", reviews=None) -> ReportInput:
    core = FakeCore()
    data = frame.to_csv(index=False).encode()
    log = core.read_log(data, name)
    diagnosis, calibration = core.diagnose(log, (0.0, 600.0), DiagnoserSettings())
    return ReportInput(
        log=log,
        log_name=name,
        log_sha256=content_sha256(data),
        well=load_well(),
        calibration=calibration,
        diagnosis=diagnosis,
        generated_at="2026-12-18 05:00 UTC",
        reviews=reviews_from_dicts(reviews, len(diagnosis.events)),
    )


def _many_losses(duration_s: float, every_s: float, lasting_s: float):
    """The synthetic log with a 120 L/min loss of ``lasting_s`` every ``every_s`` after the H0 interval."""
    frame = synthetic_frame(duration_s)
    t = frame[columns.TIME].to_numpy()
    loss = np.where((t > 900) & ((t % every_s) < lasting_s), 120.0, 0.0)
    frame[columns.CHOKE_FLOW] += frame["ref_q_loss_lpm"] - loss
    frame["ref_q_loss_lpm"] = loss
    return frame


@pytest.fixture(scope="module")
def two_hours():
    inp = _report_input(_many_losses(TWO_HOURS_S, every_s=120.0, lasting_s=40.0))
    return inp, build_report(inp)


def test_a_two_hour_log_with_many_events_stays_under_20_mb(two_hours):
    inp, page = two_hours
    n = len(inp.diagnosis.events)
    assert len(inp.log) == 72_000 and n > report_figures.MAX_EVENT_FIGURES
    assert len(page.encode()) <= MAX_REPORT_BYTES
    drawn = report_figures.MAX_EVENT_FIGURES
    assert page.count('<section class="event"') == drawn
    assert f"Figures are drawn for the first {drawn} of {n} events." in page
    # Overview, Weibull plot, and three figures per drawn event.
    assert page.count('class="figure-data"') == 2 + 3 * drawn


def test_the_report_is_one_file_that_fetches_nothing(two_hours):
    _, page = two_hours
    assert not re.search(r"<(script|link|img|iframe|source)\b[^>]*\b(src|href)\s*=", page, re.I)
    assert not re.search(r"@import|url\(\s*['\"]?(https?:)?//", page, re.I)
    executable = re.findall(r"<script(?![^>]*application/json)[^>]*>", page)
    assert len(executable) == 2, "plotly.js once, and the few lines that draw the figures"
    assert page.count("plotly.js v") <= 2  # the bundle's own banner, inlined once


def test_every_event_is_listed_with_the_cli_texts_and_not_reviewed(two_hours):
    inp, page = two_hours
    rows = re.findall(r"<tr><td>(?:<a [^>]*>)?(\d+)(?:</a>)?</td>(.*?)</tr>", page)
    listed = {int(i): cells for i, cells in rows}
    for i, event in enumerate(inp.diagnosis.events, start=1):
        cells = [html.unescape(re.sub(r"<[^>]+>", "", c)) for c in re.findall(r"<td>(.*?)</td>", listed[i])]
        assert cells[:5] == list(event_cells(event))
        assert cells[-1] == NOT_REVIEWED


def test_reviews_show_their_label_note_author_and_time():
    frame = _many_losses(3000.0, every_s=600.0, lasting_s=120.0)
    reviews = [
        {
            "event_index": 0,
            "label": "false_alarm",
            "note": "pump test",
            "by": "kari",
            "at": "2026-12-18 04:00",
        },
        {
            "event_index": 0,
            "label": "confirmed",
            "note": "losses <seen> on the shakers",
            "by": "ola",
            "at": "05:00",
        },
    ]
    inp = _report_input(frame, reviews=reviews)
    assert len(inp.diagnosis.events) >= 2
    page = build_report(inp)
    assert "confirmed by ola at 05:00: losses &lt;seen&gt; on the shakers" in page, "the latest review shows"
    assert "pump test" not in page
    assert page.count(NOT_REVIEWED) == 2 * (len(inp.diagnosis.events) - 1)  # events table + event page
    with pytest.raises(DrilldiagError, match="review 0: 'event_index' must be an event index"):
        reviews_from_dicts([{"event_index": 99, "label": "confirmed"}], 3)
    with pytest.raises(DrilldiagError, match="'label' must be a word"):
        reviews_from_dicts([{"event_index": 0}], 3)


def test_text_from_the_log_is_escaped_and_the_calibration_is_shown():
    inp = _report_input(synthetic_frame(2400.0), name='<script>alert("x")</script>.csv')
    page = build_report(inp)
    assert '<script>alert("x")' not in page and "&lt;script&gt;alert(&quot;x&quot;)" in page
    cal = inp.calibration
    assert f"{cal.thresholds['det_t']:.4g}" in page and f"{cal.weibull['det_t'].scale:.4g}" in page
    assert "0-600 s (0:00:00 to 0:10:00)" in page and content_sha256(b"") not in page
    assert inp.log_sha256 in page


def test_a_log_without_events_says_so_and_draws_the_overview_and_calibration():
    inp = _report_input(_many_losses(2400.0, every_s=600.0, lasting_s=0.0))
    assert inp.diagnosis.events == ()
    page = build_report(inp)
    assert "No incident detected: the detection statistic stayed below its threshold." in page
    assert "no incident detected;" in page and '<section class="event"' not in page
    assert page.count('class="figure-data"') == 2


def test_slim_keeps_each_bucket_extreme_in_float32_at_the_page_width():
    t = np.arange(0.0, 36_000.0)
    y = np.sin(t / 500.0)
    y[12_345] = 40.0
    slim = report_figures.slim(go.Figure(go.Scatter(x=t / 60.0, y=y), layout={"height": 2000}), 400)
    trace = slim.data[0]
    assert len(trace.y) <= 400 and trace.y.dtype == np.float32 and float(np.max(trace.y)) == 40.0
    assert slim.layout.width == report_figures.FIGURE_WIDTH_PX
    assert slim.layout.height == report_figures.MAX_FIGURE_HEIGHT_PX


def test_an_event_window_cuts_log_diagnosis_and_events_alike(two_hours):
    inp, _ = two_hours
    d = inp.diagnosis
    window = (1800.0, 2100.0)
    log, cut = report_figures.around(inp.log, d, window)
    assert log.time_s[0] == cut.time_s[0] == 1800.0 and log.time_s[-1] == cut.time_s[-1] == 2100.0
    assert len(cut.estimates) == len(cut.statistics) == len(cut.monitoring) == len(log)
    inside = [e for e in d.events if e.end_s >= 1800.0 and e.start_s <= 2100.0]
    assert cut.events == tuple(inside) and 0 < len(inside) < len(d.events)
    rows = (d.time_s >= 1800.0) & (d.time_s <= 2100.0)
    np.testing.assert_array_equal(cut.statistics["g_det_t"], d.statistics["g_det_t"][rows])


def test_points_per_trace_shrink_with_the_events_within_their_bounds():
    shares = [report_figures.points_per_trace(n) for n in (0, 1, 5, 40)]
    assert shares == sorted(shares, reverse=True)
    assert shares[0] == report_figures.MAX_TRACE_POINTS and shares[-1] >= report_figures.MIN_TRACE_POINTS


def test_the_engine_reports_a_run_and_the_button_downloads_it(dash_app, call):
    engine: Engine = dash_app.engine
    key = engine.run("loss_demo", (0.0, 600.0), DiagnoserSettings())
    name, page = engine.report(key)
    assert name == "loss_demo.report.html" and page.startswith("<!DOCTYPE html>")
    assert content_sha256((engine.sample_dir / "loss_demo.csv").read_bytes()) in page
    response = call(
        "report-file",
        {"download-report.n_clicks": 1, "run.data": {"key": key, "log": "loss_demo"}},
        ["download-report.n_clicks"],
    )
    sent = response["report-file"]["data"]
    assert sent["filename"] == name and sent["type"] == "text/html"
    assert "drilldiag report: loss_demo.csv" in sent["content"]
    assert response["report-status"]["children"] == f"Report saved as {name}."
    empty = call(
        "report-file", {"download-report.n_clicks": 1, "run.data": None}, ["download-report.n_clicks"]
    )
    assert "Run a diagnosis first" in empty["report-status"]["children"]

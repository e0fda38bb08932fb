"""`drilldiag report` on a bundled case (the real core): the report holds each event's texts exactly as the
CLI prints them, fetches nothing, and in headless Chromium with the network off, opened from file:// with
no server, draws every figure without a console error; its print to PDF gives a page per event.

The screenshot of the page is saved in the screenshot folder (DRILLDIAG_SCREENSHOT_DIR, e.g. docs/img) as
report_page.png; the PDF in the test's temporary folder."""

from __future__ import annotations

import base64
import contextlib
import json
import re
import time
from html.parser import HTMLParser
from pathlib import Path

import pytest
from plotly.offline import get_plotlyjs

from drilldiag import cli
from drilldiag.pipeline.report import event_cells
from drilldiag.pipeline.results import Event

ROOT = Path(__file__).resolve().parents[2]
CASE = "lost_circulation"
SAMPLE = ROOT / "sample_data" / f"{CASE}.csv"
GOLDEN = ROOT / "tests" / "pipeline" / "golden" / "samples.json"
TIMEOUT_S = 120
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("report-bundled")]


class _EventsTable(HTMLParser):
    """The cell texts of each row of the report's events table (<table class="events">)."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[list[str]] = []
        self._depth = 0
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self._depth += 1 if ("class", "events") in attrs or self._depth else 0
        elif self._depth and tag == "tr":
            self.rows.append([])
        elif self._depth and tag == "td":
            self._cell = []

    def handle_endtag(self, tag):
        if tag == "table" and self._depth:
            self._depth = 0 if self.rows else self._depth
        elif tag == "td" and self._cell is not None:
            self.rows[-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def _cli_rows(printed: str) -> list[list[str]]:
    """The data rows of the CLI's events table (columns separated by two or more spaces)."""
    lines = printed.strip().splitlines()
    return [re.split(r"\s{2,}", line.strip()) for line in lines[2:]]


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> tuple[Path, str, str]:
    """(report file, its text, the events table the command printed)."""
    out = tmp_path_factory.mktemp("report") / f"{CASE}.html"
    capture = tmp_path_factory.mktemp("stdout") / "out.txt"
    with capture.open("w") as f, contextlib.redirect_stdout(f):
        code = cli.main(["report", str(SAMPLE), "--calibration", "0:600", "-o", str(out)])
    assert code == 0
    return out, out.read_text(encoding="utf-8"), capture.read_text()


def test_the_report_holds_each_event_as_the_cli_prints_it(report):
    _, page, printed = report
    golden = json.loads(GOLDEN.read_text())[CASE]["default"]["events"]
    as_diagnose_prints = [list(event_cells(Event(**e))) for e in golden]
    assert _cli_rows(printed) == as_diagnose_prints, "drilldiag report prints what drilldiag diagnose does"
    parser = _EventsTable()
    parser.feed(page)
    summary = parser.rows[1 : 1 + len(golden)]  # after the header row
    assert [row[1:6] for row in summary] == as_diagnose_prints
    assert [row[-1] for row in summary] == ["not reviewed"] * len(golden)
    for i, cells in enumerate(as_diagnose_prints, start=1):
        section = page.split(f'id="event-{i}"', 1)[1].split("</section>", 1)[0]
        for text in cells:
            assert f"<td>{text}</td>" in section, (i, text)


def test_the_report_links_no_script_style_or_font_from_elsewhere(report):
    _, page, _ = report
    tags = re.findall(r"<(?:script|link|img|iframe|source|object|embed)\b[^>]*>", page, re.I)
    assert not [t for t in tags if re.search(r"\b(src|href)\s*=", t, re.I)], tags
    assert not re.search(r"@import|@font-face|url\(\s*['\"]?(https?:)?//", page, re.I)
    # plotly.js, inlined once, names web addresses in its code (its logo's link, map tiles never used);
    # everything else in the file names none.
    bundle = get_plotlyjs()
    assert page.count(bundle) == 1
    rest = page.replace(bundle, "")
    assert "http://" not in rest and "https://" not in rest


def _drawn_plots(driver) -> list[int]:
    """Per .js-plotly-plot: the number of drawn SVG paths of its traces and shapes (0: not drawn)."""
    return driver.execute_script(
        "return Array.from(document.querySelectorAll('.js-plotly-plot')).map(function (g) {"
        "  return g.querySelectorAll('.main-svg .scatterlayer path, .main-svg .shapelayer path').length;"
        "});"
    )


@pytest.mark.browser
def test_offline_chromium_draws_every_figure_without_console_errors(
    report, chromium, screenshot_dir, tmp_path
):
    path, page, _ = report
    expected = page.count('class="figure-data"')
    driver = chromium
    driver.execute_cdp_cmd("Network.enable", {})
    driver.execute_cdp_cmd(
        "Network.emulateNetworkConditions",
        {"offline": True, "latency": 0, "downloadThroughput": -1, "uploadThroughput": -1},
    )
    driver.set_window_size(900, 1400)
    driver.get(path.as_uri())
    end = time.monotonic() + TIMEOUT_S
    while time.monotonic() < end:
        drawn = _drawn_plots(driver)
        if len(drawn) == expected and all(drawn):
            break
        time.sleep(0.5)
    drawn = _drawn_plots(driver)
    assert len(drawn) == expected and all(drawn), drawn
    fetched = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name);")
    assert fetched == [], "the report loads nothing besides itself"
    logs = driver.get_log("browser")
    assert not [e for e in logs if e.get("level") in ("SEVERE", "WARNING")], logs
    driver.save_screenshot(str(screenshot_dir / "report_page.png"))
    pdf = base64.b64decode(
        driver.execute_cdp_cmd(
            "Page.printToPDF",
            {"printBackground": True, "preferCSSPageSize": True, "displayHeaderFooter": False},
        )["data"]
    )
    (tmp_path / "report_print.pdf").write_bytes(pdf)
    pages = len(re.findall(rb"/Type\s*/Page[^s]", pdf))
    n_events = page.count('<section class="event"')
    assert n_events == 3 and pages >= 2 + n_events, "each event and the method start a page"

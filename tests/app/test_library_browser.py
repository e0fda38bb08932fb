"""Real headless Chromium on a library folder (drilldiag app --library): two wells, three logs (one a
6-hour 10 Hz Parquet log standing in for the 24-hour one, which benchmarks/bench_dashboard.py opens).
Each log is diagnosed with its own well and its events table names positions in that well's metres;
the well in use is on show and can be switched (by the dropdown, or an uploaded well file), a wrong or
malformed well gives the core's plain message, and a day is navigable by typing a time.

The stand-in core (app_fakes.FakeCore) diagnoses in a moment and always places its event at position 2,
so that the metres in the table come from the well alone: 250-450 m on the 700 m loop, 250-430 m on the
1000 m well.
"""

from __future__ import annotations

import functools

import pytest
from app_fakes import write_library
from drilldiag_app import create_app
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from test_dashboard_browser import _wait as wait_for

pytestmark = pytest.mark.browser
TIMEOUT = 60
#: 6 h at 10 Hz: long enough that the figures must be downsampled, short enough for a test.
LONG_LOG_S = 6 * 3600.0
_wait = functools.partial(wait_for, timeout=TIMEOUT)


def _text(dash_duo, selector: str) -> str:
    found = dash_duo.driver.find_elements(By.CSS_SELECTOR, selector)
    return found[0].text if found else ""


def _open(dash_duo, title: str) -> None:
    dash_duo.driver.find_element(
        By.XPATH, "//*[contains(@class, 'tab') and normalize-space()='Cases']"
    ).click()
    dash_duo.driver.find_element(
        By.XPATH, f"//div[contains(@class, 'case')][h3[.='{title}']]//button"
    ).click()


def _diagnosed(dash_duo, well_name: str) -> str:
    """The events table's first position cell, once the run with ``well_name`` is on show."""
    _wait(lambda: well_name in _text(dash_duo, "#review-notices"), what=f"a review with {well_name}")
    _wait(lambda: "Diagnosis ready" in _text(dash_duo, "#run-status"), what="the diagnosis")
    row = _wait(lambda: dash_duo.driver.find_elements(By.CSS_SELECTOR, ".event-row"), what="the events")
    return row[0].find_elements(By.TAG_NAME, "td")[2].text


@pytest.fixture
def library_app(tmp_path, sample_dir, fake_core):
    library = write_library(tmp_path / "library", long_log_s=LONG_LOG_S)
    return create_app(sample_dir, tmp_path / "cache", core=fake_core, library=library), library


def test_each_library_log_is_diagnosed_with_its_own_well(dash_duo, library_app, free_port, screenshot_dir):
    app, _ = library_app
    dash_duo.start_server(app, port=free_port)
    dash_duo.wait_for_element(".case button", timeout=TIMEOUT)
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_library_landing.png"))

    _open(dash_duo, "loop/first.csv")
    assert _diagnosed(dash_duo, "700 m test loop") == "2 (250-450 m from the bit)"
    assert "folder well.toml" in _text(dash_duo, "#well-text")
    _open(dash_duo, "loop/second.parquet")
    assert _diagnosed(dash_duo, "700 m test loop") == "2 (250-450 m from the bit)"
    # Its truth file's calibration interval is the one the page took.
    assert dash_duo.find_element("#cal-start").get_attribute("value") == "100"
    _open(dash_duo, "long/day.parquet")
    assert _diagnosed(dash_duo, "Rig 7 1000 m loop") == "2 (250-430 m from the bit)"
    assert "day.well.toml" in _text(dash_duo, "#well-text")
    # The table comes before the plots (a new run's figures take longer): the screenshot waits for both.
    _wait(lambda: "to 6:00:00" in _text(dash_duo, "#review-range"), what="the 6-hour log's plots")
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_library_review.png"))

    # A day is navigable: a typed time shows five minutes either side of it.
    box = dash_duo.find_element("#jump-time")
    box.send_keys("3:00:00", Keys.ENTER)
    _wait(lambda: "2:55:00 to 3:05:00" in _text(dash_duo, "#review-range"), what="the jump to 3:00:00")

    # The schematic draws the run's well: the 1000 m well's four annulus sensors.
    dash_duo.driver.find_element(
        By.XPATH, "//*[contains(@class, 'tab') and normalize-space()='Schematic']"
    ).click()
    labels = _wait(
        lambda: dash_duo.driver.execute_script(
            "const g = document.querySelector('#fig-schematic .js-plotly-plot');"
            # before the figure is drawn it has no layout or no annotations yet: keep waiting
            " return g && g.layout && (g.layout.annotations || [])"
            " .map(a => a.text).filter(t => t.startsWith('p_a'));"
        ),
        what="the schematic",
    )
    assert labels == ["p_a1", "p_a2", "p_a3", "p_a4"]
    assert [e for e in dash_duo.get_logs() if e.get("level") == "SEVERE"] == []


def test_a_switched_or_broken_well_is_said_plainly(
    dash_duo, library_app, free_port, tmp_path, screenshot_dir
):
    app, library = library_app
    dash_duo.start_server(app, port=free_port)
    dash_duo.wait_for_element(".case button", timeout=TIMEOUT)
    _open(dash_duo, "loop/first.csv")
    _diagnosed(dash_duo, "700 m test loop")

    # An uploaded well file becomes the well in use and the log is diagnosed again with it: the 1000 m
    # well has four annulus sensors, the log three, so the core's message names both files.
    upload = tmp_path / "Rig 7 copy.toml"
    upload.write_text((library / "long" / "day.well.toml").read_text())
    dash_duo.find_element("#well-upload input[type=file]").send_keys(str(upload))
    _wait(lambda: "Rig 7 1000 m loop" in _text(dash_duo, "#well-text"), what="the uploaded well")
    assert "uploaded Rig 7 copy.toml" in _text(dash_duo, "#well-text")
    # The run after the upload is a forked background job: it once hung on a lock another server thread
    # held at the fork (tests/app/test_dashboard_engine.py has the unit test).
    message = _wait(
        lambda: "annulus" in _text(dash_duo, "#run-status") and _text(dash_duo, "#run-status"),
        what="the core's message",
    )
    assert "first.csv" in message and "3 annulus pressure column(s)" in message
    assert "4 annulus sensors" in message and "Traceback" not in message

    # Back to the log's own well through the dropdown: diagnosed again, positions in its metres.
    dash_duo.select_dcc_dropdown("#well", value="Library: loop/well.toml")
    assert _diagnosed(dash_duo, "700 m test loop") == "2 (250-450 m from the bit)"

    # A malformed folder well.toml: the file and the key, in the panel.
    well = library / "loop" / "well.toml"
    well.write_text(well.read_text().replace("outer_diameter_m", "outer_diameter"))
    _open(dash_duo, "loop/second.parquet")
    _wait(
        lambda: "missing key 'annulus.outer_diameter_m'" in _text(dash_duo, "#data-message"),
        what="the message",
    )
    assert "loop/well.toml" in _text(dash_duo, "#data-message")
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_library_bad_well.png"))
    assert [e for e in dash_duo.get_logs() if e.get("level") == "SEVERE"] == []

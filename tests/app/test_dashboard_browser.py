"""Real headless Chromium: load a bundled log, run the diagnosis, move a slider, click an event row,
upload a broken file, and keep the console clean. Each test saves screenshots of the views it visits."""

from __future__ import annotations

import time

import pytest
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

pytestmark = pytest.mark.browser
TIMEOUT = 40


#: Counts each review plot's redraws (plotly_afterplot fires once per Plotly.react of a patch).
COUNT_DRAWS_JS = """
window.__draws = {};
for (const id of ['fig-measured', 'fig-params', 'fig-stats']) {
  window.__draws[id] = 0;
  document.querySelector('#' + id + ' .js-plotly-plot').on('plotly_afterplot', () => window.__draws[id]++);
}
"""
#: The statistics plot's cursor (shape 0) in minutes, once it is visible.
CURSOR_JS = """
const c = document.querySelector('#fig-stats .js-plotly-plot').layout.shapes[0];
return c && c.visible ? c.x0 : null;
"""


def _wait(predicate, timeout: float = TIMEOUT, what: str = "condition"):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def _x_range(dash_duo, graph: str):
    return dash_duo.driver.execute_script(
        f"const g = document.querySelector('#{graph} .js-plotly-plot');"
        " return g && g._fullLayout && g.data && g.data.length ? g._fullLayout.xaxis.range : null;"
    )


def _open_tab(dash_duo, label: str) -> None:
    dash_duo.driver.find_element(
        By.XPATH, f"//*[contains(@class, 'tab') and normalize-space()='{label}']"
    ).click()


def _severe(dash_duo) -> list:
    return [e for e in dash_duo.get_logs() if e.get("level") == "SEVERE"]


def _start(dash_duo, dash_app, free_port, path: str = "/") -> None:
    dash_duo.start_server(dash_app, port=free_port)
    if path != "/":
        dash_duo.driver.get(dash_duo.server_url + path)


def _ready(dash_duo) -> None:
    dash_duo.wait_for_contains_text("#run-status", "Diagnosis ready", timeout=TIMEOUT)
    _wait(lambda: _x_range(dash_duo, "fig-stats"), what="the review plots")


def test_open_a_case_review_it_and_jump_to_an_event(dash_duo, dash_app, free_port, screenshot_dir):
    _start(dash_duo, dash_app, free_port)
    dash_duo.wait_for_text_to_equal(".case h3", "Lost circulation in segment 2", timeout=TIMEOUT)
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_landing.png"))
    dash_duo.find_element(".case button").click()
    _ready(dash_duo)
    assert "log=loss_demo" in dash_duo.driver.current_url, "the address carries the log"
    assert "cal=0%3A600" in dash_duo.driver.current_url
    full = _x_range(dash_duo, "fig-stats")
    row = dash_duo.find_element(".event-row")
    assert "Lost circulation" in row.text and "L/min" in row.text
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_review.png"))

    dash_duo.driver.execute_script(COUNT_DRAWS_JS)
    row.click()
    moved = _wait(lambda: (r := _x_range(dash_duo, "fig-stats")) != full and r, what="the plots to move")
    assert moved[0] < 20.0 < 25.0 < moved[1], f"range {moved} should frame the 20-25 min event"
    assert moved[1] - moved[0] < (full[1] - full[0]) / 2, "and zoom in on it"
    _wait(lambda: _x_range(dash_duo, "fig-measured") == moved, what="all plots to follow")
    cursor = _wait(lambda: dash_duo.driver.execute_script(CURSOR_JS), what="the cursor on the event")
    assert 20.0 < cursor < 25.0, f"cursor at {cursor} min should sit on the 20-25 min event"
    time.sleep(1.0)  # a second redraw, if any, would come within the next poll
    draws = dash_duo.driver.execute_script("return window.__draws")
    assert draws == {g: 1 for g in ("fig-measured", "fig-params", "fig-stats")}, (
        f"one redraw of each plot for the row's range and cursor together, got {draws}"
    )
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_review_event.png"))

    # A zoom (as a mouse drag would do) brings back the data of that minute at full detail.
    dash_duo.driver.execute_script(
        "Plotly.relayout(document.querySelector('#fig-stats .js-plotly-plot'), {'xaxis.range': [21, 22]})"
    )
    shown = _wait(
        lambda: dash_duo.driver.execute_script(
            # _fullData: plotly.js decodes the zoom patch's typed arrays there (data keeps their spec).
            "const x = document.querySelector('#fig-measured .js-plotly-plot')._fullData[0].x;"
            " return x[0] > 20.9 && x[x.length - 1] < 22.1 ? x.length : 0"
        ),
        what="re-downsampled data",
    )
    assert shown >= 590, "one minute at 10 Hz is 600 samples, all shown once zoomed in"

    _open_tab(dash_duo, "Schematic")
    dash_duo.wait_for_contains_text("#schematic-time", "Lost circulation at position 2", timeout=TIMEOUT)
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_schematic.png"))
    assert _severe(dash_duo) == []


def test_tuning_slider_moves_threshold_and_detection_probability(
    dash_duo, dash_app, free_port, screenshot_dir
):
    _start(dash_duo, dash_app, free_port, "/?log=loss_demo&cal=0:600")
    _ready(dash_duo)
    _open_tab(dash_duo, "Tuning")
    dash_duo.wait_for_element("#ro-h", timeout=TIMEOUT)
    _wait(
        lambda: dash_duo.driver.execute_script(
            "const g = document.querySelector('#fig-weibull .js-plotly-plot');"
            " return g && g.data && g.data.length"
        ),
        what="the Weibull plot",
    )
    h0, pd0 = dash_duo.find_element("#ro-h").text, dash_duo.find_element("#ro-pd").text
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_tuning.png"))

    handle = dash_duo.find_element("#pfa-slider [role=slider]")
    handle.click()
    for _ in range(30):  # 30 steps of 0.1 in log10 P_FA: 1e-6 -> 1e-3
        handle.send_keys(Keys.ARROW_RIGHT)
    _wait(lambda: dash_duo.find_element("#ro-h").text != h0, what="h to change")
    assert float(dash_duo.find_element("#ro-h").text) < float(h0), "a larger P_FA gives a lower threshold"
    assert dash_duo.find_element("#ro-pd").text != "-" and pd0 != "-"
    threshold_x = dash_duo.driver.execute_script(
        "return document.querySelector('#fig-weibull .js-plotly-plot').layout.shapes[0].x0"
    )
    assert threshold_x == pytest.approx(float(dash_duo.find_element("#ro-h").text), rel=1e-3)
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_tuning_moved.png"))
    assert _severe(dash_duo) == []


def test_a_broken_upload_is_explained_in_the_page(dash_duo, dash_app, free_port, tmp_path, screenshot_dir):
    broken = tmp_path / "broken.csv"
    broken.write_text("depth_m,rop\n1,2\n3,4\n")
    _start(dash_duo, dash_app, free_port)
    dash_duo.wait_for_element(".case h3", timeout=TIMEOUT)
    dash_duo.find_element("#upload input[type=file]").send_keys(str(broken))
    dash_duo.wait_for_contains_text("#data-message", "broken.csv", timeout=TIMEOUT)
    message = dash_duo.find_element("#data-message").text
    assert "required column" in message and "Traceback" not in dash_duo.driver.page_source
    assert "error" in dash_duo.find_element("#data-message").get_attribute("class")
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_upload_error.png"))
    assert _severe(dash_duo) == []


def test_dragging_the_strip_sets_the_calibration_interval_and_the_link(dash_duo, dash_app, free_port):
    from selenium.webdriver.common.action_chains import ActionChains

    _start(dash_duo, dash_app, free_port, "/?log=loss_demo&cal=0:600")
    _ready(dash_duo)
    strip = dash_duo.find_element("#overview .nsewdrag")
    width = strip.size["width"]
    # From 20 % to 50 % of the 40-minute strip: about 8 to 20 minutes.
    ActionChains(dash_duo.driver).move_to_element_with_offset(
        strip, int(-0.3 * width), 0
    ).click_and_hold().move_by_offset(int(0.15 * width), 0).move_by_offset(
        int(0.15 * width), 0
    ).release().perform()
    start = _wait(
        lambda: (v := dash_duo.find_element("#cal-start").get_attribute("value")) not in ("0", "") and v,
        what="the interval to follow the drag",
    )
    end = float(dash_duo.find_element("#cal-end").get_attribute("value"))
    assert 300 < float(start) < 700 < 1000 < end < 1400
    _wait(lambda: f"cal={start}%3A" in dash_duo.driver.current_url, what="the link to carry the new interval")
    assert _severe(dash_duo) == []


def test_a_long_diagnosis_shows_progress_and_can_be_cancelled(dash_duo, sample_dir, tmp_path, free_port):
    from app_fakes import FakeCore
    from drilldiag_app import create_app

    app = create_app(sample_dir, tmp_path / "slow-cache", core=FakeCore(delay_s=60.0))
    _start(dash_duo, app, free_port, "/?log=loss_demo&cal=0:600")
    cancel = dash_duo.find_element("#cancel-button")
    _wait(lambda: cancel.is_enabled(), what="the run to start")
    assert not dash_duo.find_element("#run-button").is_enabled(), "no second run while one is going"
    dash_duo.wait_for_contains_text("#run-progress", "Diagnosing: ", timeout=TIMEOUT)
    dash_duo.driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", cancel)
    cancel.click()
    _wait(lambda: dash_duo.find_element("#run-button").is_enabled(), what="the run to stop")
    assert "Diagnosis ready" not in dash_duo.find_element("#run-status").text
    assert _severe(dash_duo) == []


def test_a_failed_run_clears_the_previous_plots_and_shows_the_failure(
    dash_duo, dash_app, free_port, screenshot_dir
):
    """A run that fails (here: a calibration interval past the log's end) must not leave the previous
    run's plots and shading on the page as if they were this run's."""
    _start(dash_duo, dash_app, free_port, "/?log=loss_demo&cal=0:600")
    _ready(dash_duo)
    # One edit, one run (the field commits on Enter): 600 -> 6000 s, past the end of the 40-minute log.
    dash_duo.find_element("#cal-end").send_keys(Keys.END, "0", Keys.ENTER)
    dash_duo.wait_for_contains_text("#review-range", "failed", timeout=3 * TIMEOUT)
    assert "outside the log" in dash_duo.find_element("#run-status").text
    assert "error" in dash_duo.find_element("#run-status").get_attribute("class")
    for graph in ("fig-measured", "fig-params", "fig-stats"):
        drawn = _wait(
            lambda graph=graph: dash_duo.driver.execute_script(
                f"const g = document.querySelector('#{graph} .js-plotly-plot');"
                " return g && g.data ? [g.data.length, (g.layout.shapes || []).length] : null"
            ),
            what=f"{graph} to be redrawn",
        )
        assert drawn == [0, 0], f"{graph} still shows {drawn[0]} traces and {drawn[1]} shapes"
    assert dash_duo.find_elements(".event-row") == []
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_failed_run.png"))
    assert _severe(dash_duo) == []

"""Real headless Chromium: label an event and write a note in the review view, then find it in the
History view with its false-alarm rate; the console stays clean. Saves dashboard_history.png."""

from __future__ import annotations

import pytest
from drilldiag_app import create_app
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import WebDriverWait

pytestmark = pytest.mark.browser
TIMEOUT = 40


def test_label_an_event_then_find_it_in_history(
    dash_duo, sample_dir, tmp_path, fake_core, free_port, screenshot_dir
):
    app = create_app(
        sample_dir, tmp_path / "cache", core=fake_core, db_url=f"sqlite:///{tmp_path / 'r.sqlite'}"
    )
    dash_duo.start_server(app, port=free_port)
    driver = dash_duo.driver
    dash_duo.wait_for_text_to_equal(".case h3", "Lost circulation in segment 2", timeout=TIMEOUT)
    dash_duo.find_element(".case button").click()
    dash_duo.wait_for_contains_text("#run-status", "Diagnosis ready", timeout=TIMEOUT)
    wait = WebDriverWait(driver, TIMEOUT)
    # A row click zooms every plot: wait until they are drawn, as an operator would see them.
    wait.until(
        lambda d: d.execute_script(
            "const g = document.querySelector('#fig-stats .js-plotly-plot');"
            " return g && g.data && g.data.length;"
        )
    )
    row = dash_duo.find_element(".event-row")
    assert "Not reviewed" in row.text

    row.find_element(By.CSS_SELECTOR, ".event-label").click()
    wait.until(lambda d: d.find_elements(By.XPATH, "//*[normalize-space()='False alarm']"))
    [o for o in driver.find_elements(By.XPATH, "//*[normalize-space()='False alarm']") if o.is_displayed()][
        -1
    ].click()
    status = '[id*="event-review-status"]'
    dash_duo.wait_for_contains_text(status, "Saved:", timeout=TIMEOUT)
    note = row.find_element(By.CSS_SELECTOR, "input.event-note, .event-note input")
    note.send_keys("choke plugged, not a loss", Keys.ENTER)
    wait.until(lambda _: app.engine.reviews.events()[0].note == "choke plugged, not a loss")

    driver.save_screenshot(str(screenshot_dir / "dashboard_review_labelled.png"))
    driver.find_element(By.XPATH, "//*[contains(@class, 'tab') and normalize-space()='History']").click()
    dash_duo.wait_for_contains_text("#history-table", "False alarm", timeout=TIMEOUT)
    table = dash_duo.find_element("#history-table").text
    assert "choke plugged, not a loss" in table and "loss_demo.csv" in table
    assert "1 false alarm in" in dash_duo.find_element("#history-rate").text
    driver.save_screenshot(str(screenshot_dir / "dashboard_history_fake.png"))
    severe = [e["message"] for e in dash_duo.get_logs() if e.get("level") == "SEVERE"]
    assert severe == [], severe

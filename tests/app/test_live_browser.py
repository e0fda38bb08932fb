"""Real headless Chromium on the real core: replay the bundled lost-circulation case at 50× in the Live
view, see the alarm banner with the truth file's type and position, and acknowledge it."""

from __future__ import annotations

import json

import pytest
from drilldiag_app import DEFAULT_SAMPLE_DIR, create_app
from drilldiag_app.views.live.ids import LiveIds
from selenium.webdriver.common.by import By

pytestmark = [pytest.mark.browser, pytest.mark.slow]
CASE = "lost_circulation"
#: Calibration (~15 CPU-seconds) and 700 s of log through the stream, on a 2-core machine that may be
#: shared: a guard against a hang, not a timing assertion.
ALARM_TIMEOUT_S = 900
PAGE_TIMEOUT_S = 120


def test_a_bundled_incident_replayed_fast_raises_the_banner(dash_duo, free_port, tmp_path, screenshot_dir):
    first = json.loads((DEFAULT_SAMPLE_DIR / f"{CASE}.truth.json").read_text())["incidents"][0]
    title = next(
        c["title"] for c in json.loads((DEFAULT_SAMPLE_DIR / "index.json").read_text()) if c["name"] == CASE
    )
    dash_duo.start_server(create_app(cache_dir=tmp_path / "cache"), port=free_port)
    dash_duo.wait_for_element(".case button", timeout=PAGE_TIMEOUT_S)
    dash_duo.driver.find_element(
        By.XPATH, "//*[contains(@class, 'tab') and normalize-space()='Live']"
    ).click()
    dash_duo.select_dcc_dropdown(f"#{LiveIds.SOURCE}", value=title)
    dash_duo.driver.find_element(By.XPATH, "//label[normalize-space()='50×']").click()
    dash_duo.find_element(f"#{LiveIds.START}").click()

    dash_duo.wait_for_element(".live-banner-alarm", timeout=ALARM_TIMEOUT_S)
    banner = dash_duo.find_element(f"#{LiveIds.BANNER}").text
    assert (
        "ALARM" in banner.upper() and "Lost circulation" in banner and "since 0:11:" in banner
    )  # from 700 s
    # At its confirmation the event may not be located yet; its position follows within seconds of log.
    dash_duo.wait_for_contains_text(
        f"#{LiveIds.BANNER}", f"position {first['position']} (", timeout=PAGE_TIMEOUT_S
    )
    assert "Rig state: circulating" in dash_duo.find_element(f"#{LiveIds.RIG_STATE}").text
    dash_duo.wait_for_element(f"#{LiveIds.FIGURE} .js-plotly-plot", timeout=PAGE_TIMEOUT_S)
    dash_duo.driver.save_screenshot(str(screenshot_dir / "dashboard_live.png"))

    dash_duo.find_element(f"#{LiveIds.ACKNOWLEDGE}").click()
    dash_duo.wait_for_element(".live-banner-acknowledged", timeout=PAGE_TIMEOUT_S)
    assert "acknowledged" in dash_duo.find_element(f"#{LiveIds.BANNER}").text.lower()
    assert not [e for e in dash_duo.get_logs() or [] if e.get("level") == "SEVERE"]

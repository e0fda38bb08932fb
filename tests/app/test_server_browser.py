"""Real headless Chromium against the protected app: the review view renders a bundled case with no
Content-Security-Policy violation in the console, and a file over the upload limit is refused with
words in the panel instead of vanishing."""

from __future__ import annotations

import time

import pytest
from drilldiag_app import create_app
from drilldiag_app.server import ServerLimits
from selenium.webdriver.common.by import By

pytestmark = pytest.mark.browser
TIMEOUT = 40
UPLOAD_LIMIT_MB = 0.05


def _wait(predicate, what: str):
    end = time.monotonic() + TIMEOUT
    while time.monotonic() < end:
        if value := predicate():
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def _csp_violations(logs: list[dict]) -> list[dict]:
    return [
        e for e in logs if "Content Security Policy" in e.get("message", "") or "CSP" in e.get("message", "")
    ]


@pytest.fixture
def limited_app(sample_dir, tmp_path, fake_core):
    return create_app(sample_dir, tmp_path / "cache", core=fake_core, limits=ServerLimits(UPLOAD_LIMIT_MB))


def test_the_review_view_renders_under_the_content_security_policy(dash_duo, limited_app, free_port):
    dash_duo.start_server(limited_app, port=free_port)
    dash_duo.wait_for_text_to_equal(".case h3", "Lost circulation in segment 2", timeout=TIMEOUT)
    dash_duo.find_element(".case button").click()
    dash_duo.wait_for_contains_text("#run-status", "Diagnosis ready", timeout=TIMEOUT)
    _wait(
        lambda: dash_duo.driver.execute_script(
            "return document.querySelectorAll('#fig-stats .js-plotly-plot .trace').length"
        ),
        "the review plots",
    )
    for label in ("Tuning", "Schematic", "Review"):
        dash_duo.driver.find_element(
            By.XPATH, f"//*[contains(@class, 'tab') and normalize-space()='{label}']"
        ).click()
        time.sleep(1)
    logs = dash_duo.get_logs()
    assert _csp_violations(logs) == [], logs
    assert [e for e in logs if e.get("level") == "SEVERE"] == []


def test_a_file_over_the_upload_limit_is_refused_with_words(dash_duo, limited_app, free_port, sample_dir):
    dash_duo.start_server(limited_app, port=free_port)
    dash_duo.wait_for_contains_text(".upload", f"up to {UPLOAD_LIMIT_MB:g} MB", timeout=TIMEOUT)
    big = sample_dir / "loss_demo.csv"  # a few MB, over the 0.05 MB limit
    dash_duo.driver.find_element(By.CSS_SELECTOR, ".upload input[type=file]").send_keys(str(big))
    dash_duo.wait_for_contains_text("#data-message", "the upload limit is 0.05 MB", timeout=TIMEOUT)
    assert "loss_demo.csv is" in dash_duo.find_element("#data-message").text
    assert "error" in dash_duo.find_element("#data-message").get_attribute("class")

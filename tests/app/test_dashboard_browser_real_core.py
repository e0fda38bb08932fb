"""Real headless Chromium on the real core: open the bundled washout case from the landing view, wait for
its diagnosis, and read what an operator sees against the case's truth file."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from drilldiag_app import DEFAULT_SAMPLE_DIR, create_app
from drilldiag_app.views.review.ids import ReviewIds
from drilldiag_app.views.settings.ids import SettingsIds
from selenium.webdriver.common.by import By

pytestmark = [pytest.mark.browser, pytest.mark.slow]
TRUTH = DEFAULT_SAMPLE_DIR / "washout.truth.json"
#: The whole washout log through the real core (about 30 CPU-seconds), in a background process on a
#: 2-core machine that may be shared.
DIAGNOSIS_TIMEOUT_S = 600
PAGE_TIMEOUT_S = 120
#: Detection may lag the onset by this much: the leak grows over a 180 s ramp (truth "ramp_s").
START_DELAY_S = 60.0
MAGNITUDE_TOLERANCE = 0.05


def _seconds(clock: str) -> int:
    h, m, s = (int(part) for part in clock.split(":"))
    return 3600 * h + 60 * m + s


def _drawn_traces(dash_duo, graph: str) -> int:
    """How many traces plotly has drawn in a graph, once it has any (0 if none within PAGE_TIMEOUT_S)."""
    end = time.monotonic() + PAGE_TIMEOUT_S
    while time.monotonic() < end:
        n = dash_duo.driver.execute_script(
            f"const g = document.querySelector('#{graph} .js-plotly-plot');"
            " return g && g.data ? g.data.length : 0"
        )
        if n:
            return n
        time.sleep(0.2)
    return 0


def test_the_washout_case_is_diagnosed_as_its_truth_says(dash_duo, free_port, tmp_path: Path):
    (truth,) = json.loads(TRUTH.read_text())["incidents"]
    dash_duo.start_server(create_app(cache_dir=tmp_path / "cache"), port=free_port)
    dash_duo.wait_for_element(".case button", timeout=PAGE_TIMEOUT_S)
    dash_duo.driver.find_element(
        By.XPATH, "//div[contains(@class, 'case')][h3[starts-with(., 'Drillstring washout')]]//button"
    ).click()
    dash_duo.wait_for_contains_text(
        f"#{SettingsIds.RUN_STATUS}", "Diagnosis ready: 1 event.", timeout=DIAGNOSIS_TIMEOUT_S
    )

    (row,) = dash_duo.find_elements(".event-row")
    _, kind, position, start, _, magnitude, *_review = (
        td.text for td in row.find_elements(By.TAG_NAME, "td")
    )
    assert kind == "Drillstring washout"
    assert position.startswith(f"{truth['position']} (")
    assert truth["start_s"] <= _seconds(start) <= truth["start_s"] + START_DELAY_S, start
    value, unit = magnitude.split(" ", 1)
    assert unit == "L/min" and float(value) == pytest.approx(truth["magnitude"], rel=MAGNITUDE_TOLERANCE)
    for graph in ReviewIds.GRAPHS:
        assert _drawn_traces(dash_duo, graph) > 0, f"{graph} has no traces"
    assert [e for e in dash_duo.get_logs() if e.get("level") == "SEVERE"] == []

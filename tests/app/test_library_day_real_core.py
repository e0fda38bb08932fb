"""Real headless Chromium on the real core: a 24-hour 10 Hz Parquet log (864,000 rows) in a library folder,
opened with its own well file and its truth file's calibration interval, and its diagnosis shown in
percent as it runs.

A real-core diagnosis of the whole day costs about ten CPU-minutes on this machine (docs/testing.md), far
past a test's share of ``make test``: the test waits for the day's run to show a percentage (after the
real core's calibration) and then a higher one, then cancels it and checks that the page is ready for
another run. The review
of a day's diagnosis is drawn in tests/app/test_library_browser.py (stand-in core, a 6-hour log) and
timed in benchmarks/bench_dashboard.py (BENCH_DASHBOARD=day).
"""

from __future__ import annotations

import json
import re
import shutil

import pandas as pd
import pytest
from app_fakes import BUNDLED_WELL_TOML
from drilldiag_app import DEFAULT_SAMPLE_DIR, create_app
from selenium.webdriver.common.by import By
from test_dashboard_browser import _wait

from drilldiag.logs import columns
from drilldiag.pipeline.progress import STAGE_SHARES

pytestmark = [pytest.mark.browser, pytest.mark.slow]
DAY_ROWS = 864_000
#: The day's log is read in the page's first callback (the default interval, the notices) and again in
#: the run's process: seconds each for 864,000 rows on a shared 2-core machine, minutes at its worst.
PAGE_TIMEOUT_S = 240
HOUR = "incident_free_1h.parquet"


def _day_log(path) -> None:
    """The bundled incident-free hour 24 times over, time shifted: 864,000 rows at 10 Hz."""
    hour = pd.read_parquet(DEFAULT_SAMPLE_DIR / HOUR).iloc[:-1]
    period = float(hour[columns.TIME].iloc[1] - hour[columns.TIME].iloc[0])
    day = pd.concat([hour] * -(-DAY_ROWS // len(hour)), ignore_index=True).iloc[:DAY_ROWS]
    day[columns.TIME] = day.index.to_numpy() * period
    day.to_parquet(path, index=False)


@pytest.fixture
def day_library(tmp_path):
    """long/: the day's log with its own well file (the bundled loop's) and a truth file giving the
    calibration interval."""
    root = tmp_path / "library"
    (root / "long").mkdir(parents=True)
    _day_log(root / "long" / "day.parquet")
    shutil.copy(BUNDLED_WELL_TOML, root / "long" / "day.well.toml")
    (root / "long" / "day.truth.json").write_text(json.dumps({"calibration": [0.0, 600.0], "incidents": []}))
    return root


def _percent(dash_duo) -> int | None:
    found = re.search(r"Diagnosing: (\d+) %", dash_duo.find_element("#run-progress").text)
    return int(found.group(1)) if found else None


def test_a_days_log_opens_with_its_own_well_and_its_diagnosis_runs_in_percent(
    dash_duo, day_library, free_port, tmp_path
):
    dash_duo.start_server(
        create_app(tmp_path / "no-samples", tmp_path / "cache", library=day_library), port=free_port
    )
    dash_duo.wait_for_element(".case button", timeout=PAGE_TIMEOUT_S)
    dash_duo.driver.find_element(
        By.XPATH, "//div[contains(@class, 'case')][h3[.='long/day.parquet']]//button"
    ).click()
    _wait(
        lambda: "day.well.toml" in dash_duo.find_element("#well-text").text,
        timeout=PAGE_TIMEOUT_S,
        what="the day's own well",
    )
    assert dash_duo.find_element("#cal-start").get_attribute("value") == "0"
    assert dash_duo.find_element("#cal-end").get_attribute("value") == "600"

    # The real core's own progress (drilldiag.pipeline.progress, told every 10,000 rows of the observer):
    # a first percentage with its stage, then a higher one on this first run of the server (it was an
    # extrapolation that stalled near 11 % on a day), then the run is cancelled.
    _wait(lambda: _percent(dash_duo) is not None, timeout=PAGE_TIMEOUT_S, what="a percentage")
    first = _percent(dash_duo)
    assert 0 <= first < 100
    _wait(lambda: (_percent(dash_duo) or 0) > first, timeout=PAGE_TIMEOUT_S, what="the percentage to rise")
    stage = re.search(r"Diagnosing: \d+ % \((.+)\)", dash_duo.find_element("#run-progress").text)
    assert stage and stage.group(1) in dict(STAGE_SHARES), stage
    cancel = dash_duo.find_element("#cancel-button")
    dash_duo.driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", cancel)
    cancel.click()
    _wait(
        lambda: dash_duo.find_element("#run-button").is_enabled(),
        timeout=PAGE_TIMEOUT_S,
        what="the run to stop",
    )
    assert "Diagnosis ready" not in dash_duo.find_element("#run-status").text
    assert [e for e in dash_duo.get_logs() if e.get("level") == "SEVERE"] == []

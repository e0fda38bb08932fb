"""Real headless Chromium on the real core: a library folder with two wells (the bundled 1400 m loop, and
a 700 m loop whose annulus sensors sit at other depths, each as its folder's ``well.toml``), a log
simulated on each with a 0.5 bar pack-off in annulus segment 3 (600-900 m from the bit on the 1400 m
loop, 300-450 m on the 700 m one). Each log opened from its card is diagnosed with its own well, and its
events table places the pack-off in segment 3 in that well's metres.

The pack-off is chosen because its position is decided by thousands of nats (1847-2872 nats measured on
the 700 m loop for segments 2 and 3), so the test checks the page and the well, not the edge of the
localization rule. The stand-in-core tests (test_library_browser.py) check the rest of the library.
"""

from __future__ import annotations

import json

import pytest
from drilldiag_app import create_app
from selenium.webdriver.common.by import By
from test_dashboard_browser import _wait
from well_variants import write_well_file

from drilldiag.simulate import Incident, Scenario, simulate, write_log
from drilldiag.well import load_well

pytestmark = [pytest.mark.browser, pytest.mark.slow]
#: The real core calibrates and diagnoses a 1000 s log in about 6 CPU-seconds; a shared 2-core machine
#: may take many times that: a guard against a hang, not a timing assertion.
TIMEOUT_S = 300
SCENARIO = Scenario(
    duration_s=1000.0,
    pump_lpm=((0.0, 1300.0),),
    choke_setpoint_bar=((0.0, 15.0),),
    incidents=(Incident("pack_off", start_s=700.0, end_s=940.0, magnitude=0.5, position=3),),
    seed=11,
)


@pytest.fixture
def two_well_library(tmp_path):
    """{folder: segment 3's bounds in its well's metres}; each folder holds well.toml, packoff.csv and a
    truth file with the calibration interval."""
    root = tmp_path / "library"
    bounds = {}
    for folder, variant in (("loop_1400m", "bundled"), ("loop_700m", "loop_700m")):
        (root / folder).mkdir(parents=True)
        well_path = write_well_file(root / folder, variant).rename(root / folder / "well.toml")
        well = load_well(well_path)
        write_log(simulate(SCENARIO, well=well), root / folder / "packoff.csv")
        (root / folder / "packoff.truth.json").write_text(json.dumps({"calibration": [0.0, 600.0]}))
        bounds[folder] = well.segment_bounds_m[2]
    return root, bounds


def test_each_log_is_placed_in_its_own_wells_metres(dash_duo, two_well_library, free_port, tmp_path):
    root, bounds = two_well_library
    dash_duo.start_server(
        create_app(tmp_path / "no-samples", tmp_path / "cache", library=root), port=free_port
    )
    dash_duo.wait_for_element(".case button", timeout=TIMEOUT_S)
    for folder, (near, far) in bounds.items():
        dash_duo.driver.find_element(
            By.XPATH, "//*[contains(@class, 'tab') and normalize-space()='Cases']"
        ).click()
        dash_duo.driver.find_element(
            By.XPATH, f"//div[contains(@class, 'case')][h3[.='{folder}/packoff.csv']]//button"
        ).click()
        _wait(
            lambda folder=folder: f"{folder}/well.toml" in dash_duo.find_element("#well-text").text,
            timeout=TIMEOUT_S,
            what=f"{folder}'s own well",
        )
        _wait(  # the review of this log's run, not the one before it
            lambda folder=folder: f"{folder}/well.toml" in dash_duo.find_element("#review-notices").text,
            timeout=TIMEOUT_S,
            what=f"the review of {folder}",
        )
        _wait(
            lambda: "Diagnosis ready" in dash_duo.find_element("#run-status").text,
            timeout=TIMEOUT_S,
            what=f"the diagnosis of {folder}",
        )
        rows = _wait(
            lambda: dash_duo.driver.find_elements(By.CSS_SELECTOR, ".event-row"),
            timeout=TIMEOUT_S,
            what="the events",
        )
        cells = [td.text for td in rows[0].find_elements(By.TAG_NAME, "td")]
        assert "Pack-off" in cells[1], cells
        assert cells[2].startswith(f"3 ({near:g}-{far:g} m from the bit), "), cells  # then its margin

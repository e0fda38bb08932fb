"""Screenshots of each view for the docs, over the real core and a bundled case, in headless Chromium.

    .venv/bin/python -m drilldiag_app.screenshots docs/img [CASE [LIBRARY]]     (default case: washout)

Writes dashboard_landing.png, dashboard_review.png, dashboard_tuning.png, dashboard_schematic.png and
dashboard_live.png (the lost-circulation case replayed at 50× until its alarm banner shows); with a
LIBRARY folder (CASE then a library log id, e.g. library:rig_a/washout.csv) the same views of the
library, named dashboard_library_*.png.

    .venv/bin/python -m drilldiag_app.screenshots docs/img --evaluation FOLDER

writes dashboard_evaluation.png only: the Evaluation tab over FOLDER (an evaluate result or a batch output).
Needs the test extras (selenium) and Debian's chromium + chromium-driver (``make browser``).
"""

from __future__ import annotations

import sys
import tempfile
import threading
import time
from pathlib import Path

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
WAIT_S = 600.0
LIVE_CASE_TITLE = "Lost circulation of about 1000, 500 and 300 L/min at position 1"


def chromium_driver(profile_prefix: str = "shots-chromium-"):
    """Headless Debian Chromium through chromedriver, a fresh profile in a temporary folder (also used
    by benchmarks/bench_dashboard.py)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    options = Options()
    options.binary_location = CHROMIUM
    for flag in (
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--window-size=1400,1000",
        f"--user-data-dir={tempfile.mkdtemp(prefix=profile_prefix)}",
    ):
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


def _wait(predicate, pause: float = 1.5) -> None:
    end = time.monotonic() + WAIT_S
    while not predicate():
        if time.monotonic() > end:
            raise TimeoutError("the page did not get there in time")
        time.sleep(0.2)
    time.sleep(pause)  # let plotly finish its transitions before the picture


def evaluation_screenshot(out: Path, folder: str) -> None:
    """The Evaluation tab over ``folder``, as out/dashboard_evaluation.png."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from werkzeug.serving import make_server

    from . import create_app
    from .views.evaluation.ids import EvaluationIds

    server = make_server("127.0.0.1", 0, create_app().server, threaded=True)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    driver = chromium_driver()
    driver.set_window_size(1400, 1900)
    try:
        driver.get(f"http://127.0.0.1:{server.server_port}/")
        _wait(lambda: driver.find_elements(By.CSS_SELECTOR, ".case button"), pause=1)
        tab = "//*[contains(@class, 'tab') and normalize-space()='Evaluation']"
        driver.find_element(By.XPATH, tab).click()
        box = driver.find_element(By.ID, EvaluationIds.FOLDER)
        box.send_keys(folder, Keys.ENTER)
        drawn = f"#{EvaluationIds.ROC} .scatterlayer .trace, #{EvaluationIds.FLEET} .barlayer .trace"
        _wait(lambda: driver.find_elements(By.CSS_SELECTOR, drawn), pause=4)
        driver.save_screenshot(str(out / "dashboard_evaluation.png"))
    finally:
        driver.quit()
        server.shutdown()


def main(argv: list[str]) -> int:
    if len(argv) == 3 and argv[1] == "--evaluation":
        Path(argv[0]).mkdir(parents=True, exist_ok=True)
        evaluation_screenshot(Path(argv[0]), argv[2])
        print(f"screenshot of the evaluation view in {argv[0]}")
        return 0
    from selenium.webdriver.common.by import By
    from werkzeug.serving import make_server

    from . import create_app
    from .views.schematic.ids import SchematicIds
    from .views.settings.ids import SettingsIds
    from .views.tuning.ids import TuningIds

    out = Path(argv[0] if argv else "docs/img")
    case = argv[1] if len(argv) > 1 else "washout"
    library = argv[2] if len(argv) > 2 else None
    name = "dashboard_library_" if library else "dashboard_"
    out.mkdir(parents=True, exist_ok=True)
    server = make_server("127.0.0.1", 0, create_app(library=library).server, threaded=True)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    driver = chromium_driver()
    url = f"http://127.0.0.1:{server.server_port}/"

    def tab(label: str) -> None:
        driver.find_element(By.XPATH, f"//*[contains(@class, 'tab') and normalize-space()='{label}']").click()

    try:
        driver.get(url)
        _wait(lambda: driver.find_elements(By.CSS_SELECTOR, ".case button"), pause=3)
        _wait(lambda: driver.find_elements(By.CSS_SELECTOR, "#upload input[type=file]"), pause=3)
        driver.save_screenshot(str(out / f"{name}landing.png"))
        driver.get(f"{url}?log={case}")
        _wait(
            lambda: (
                "Diagnosis ready"
                in "".join(e.text for e in driver.find_elements(By.ID, SettingsIds.RUN_STATUS))
            ),
            pause=0,
        )
        _wait(lambda: driver.find_elements(By.CSS_SELECTOR, "#fig-measured .scatterlayer .trace"), pause=4)
        driver.save_screenshot(str(out / f"{name}review.png"))
        rows = driver.find_elements(By.CSS_SELECTOR, ".event-row")
        if rows:
            rows[0].click()
            time.sleep(3)
        tab("Tuning")
        _wait(lambda: driver.find_elements(By.ID, TuningIds.READOUT_H), pause=4)
        driver.save_screenshot(str(out / f"{name}tuning.png"))
        tab("Schematic")
        _wait(lambda: "Time" in driver.find_element(By.ID, SchematicIds.TIME_TEXT).text, pause=3)
        driver.save_screenshot(str(out / f"{name}schematic.png"))
        if not library:
            tab("Live")
            _live(driver, out)
    finally:
        driver.quit()
        server.shutdown()
    print(f"screenshots of {case} in {out}")
    return 0


def _live(driver, out: Path, title: str = LIVE_CASE_TITLE) -> None:
    """Replay a case at 50× in the Live view until its alarm banner shows, then take the picture."""
    from selenium.webdriver.common.by import By

    from .views.live.ids import LiveIds

    driver.find_element(By.ID, LiveIds.SOURCE).click()
    _wait(lambda: driver.find_elements(By.CSS_SELECTOR, ".dash-dropdown-option"), pause=0.5)
    next(o for o in driver.find_elements(By.CSS_SELECTOR, ".dash-dropdown-option") if o.text == title).click()
    driver.find_element(By.XPATH, "//label[normalize-space()='50×']").click()
    driver.find_element(By.ID, LiveIds.START).click()
    _wait(lambda: driver.find_elements(By.CSS_SELECTOR, ".live-banner-alarm"), pause=12)
    driver.save_screenshot(str(out / "dashboard_live.png"))


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

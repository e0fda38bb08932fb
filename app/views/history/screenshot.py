"""Screenshots of the review log in the dashboard, over the real core and a review log of real diagnoses.

    .venv/bin/python -m drilldiag_app.views.history.screenshot docs/img DB_URL [CASE]   (default: washout)

Opens CASE (its recorded review shows in the events table), saves dashboard_review_labelled.png, then the
History tab, dashboard_history.png. Fill DB_URL first with ``drilldiag diagnose LOG --calibration A:B --db
DB_URL`` and ``drilldiag review label``. Needs what app/screenshots.py needs (selenium, Debian chromium).
"""

from __future__ import annotations

import sys
import tempfile
import threading
from pathlib import Path


def main(argv: list[str]) -> int:
    from selenium.webdriver.common.by import By
    from werkzeug.serving import make_server

    from ... import create_app
    from ...screenshots import _wait, chromium_driver
    from ..settings.ids import SettingsIds
    from .ids import HistoryIds

    out, db_url = Path(argv[0]), argv[1]
    case = argv[2] if len(argv) > 2 else "washout"
    out.mkdir(parents=True, exist_ok=True)
    app = create_app(cache_dir=Path(tempfile.mkdtemp(prefix="history-shots-")), db_url=db_url)
    server = make_server("127.0.0.1", 0, app.server, threaded=True)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    driver = chromium_driver("history-shots-chromium-")
    try:
        driver.get(f"http://127.0.0.1:{server.server_port}/?log={case}")
        _wait(lambda: "Diagnosis ready" in driver.find_element(By.ID, SettingsIds.RUN_STATUS).text, pause=4)
        driver.save_screenshot(str(out / "dashboard_review_labelled.png"))
        driver.find_element(By.XPATH, "//*[contains(@class, 'tab') and normalize-space()='History']").click()
        _wait(lambda: driver.find_elements(By.CSS_SELECTOR, f"#{HistoryIds.TABLE} table"), pause=2)
        driver.save_screenshot(str(out / "dashboard_history.png"))
    finally:
        driver.quit()
        server.shutdown()
    print(f"screenshots of the review log {app.engine.reviews.where} in {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

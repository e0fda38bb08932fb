"""Dashboard speed in a real browser (headless Chromium): a 2 h log (72,000 samples × 13 channels).

Figures printed:
* diagnosis time of the 2 h log with the real core (off the request thread in the app; cached after);
* review view: time from "Diagnosis ready" in the page to all three review plots drawn with data;
* threshold slider: time from one key press on the P_FA slider to the new h in the read-outs and the
  threshold line moved on the Weibull plot (median and worst of 10 moves);
* server-side build time of the three review figures and the figure JSON size.

The 2 h log is the bundled one-hour incident-free log followed by the washout and lost-circulation
logs (time shifted; the joins are steps, which the diagnosis may flag: that is fine for a speed test).
Run: .venv/bin/python -m benchmarks bench_dashboard
"""

from __future__ import annotations

import json
import statistics
import tempfile
import threading
import time
from pathlib import Path

import pandas as pd
from drilldiag_app import create_app
from drilldiag_app.figures import review
from drilldiag_app.screenshots import chromium_driver

from drilldiag.logs import columns
from drilldiag.pipeline.settings import DiagnoserSettings

REPO = Path(__file__).resolve().parents[1]
SAMPLES = REPO / "sample_data"
PARTS = ("incident_free_1h.parquet", "washout.csv", "lost_circulation.csv")
SAMPLES_2H = 72_000
#: 12 canonical columns (time and 11 measurements) and one reference channel: 13 channels.
REFERENCE = "ref_q_loss_lpm"
SLIDER_MOVES = 10


def two_hour_log(folder: Path) -> Path:
    frames, offset = [], 0.0
    for name in PARTS:
        path = SAMPLES / name
        frame = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
        frame = frame[[*columns.canonical(4), REFERENCE]].iloc[:-1].copy()
        frame[columns.TIME] = frame[columns.TIME] - frame[columns.TIME].iloc[0] + offset
        offset = float(frame[columns.TIME].iloc[-1]) + 0.1
        frames.append(frame)
    log = pd.concat(frames, ignore_index=True).iloc[:SAMPLES_2H]
    folder.mkdir(parents=True, exist_ok=True)
    log.to_parquet(folder / "two_hours.parquet", index=False)
    (folder / "index.json").write_text(
        json.dumps(
            [{"name": "two_hours", "file": "two_hours.parquet", "title": "Two hours", "story": "benchmark"}]
        )
    )
    print(f"log: {len(log)} samples x {log.shape[1]} channels")
    return folder


def _until(predicate, timeout: float = 120.0, poll: float = 0.01):
    end = time.perf_counter() + timeout
    while time.perf_counter() < end:
        value = predicate()
        if value:
            return time.perf_counter(), value
        time.sleep(poll)
    raise TimeoutError("benchmark condition not reached")


# Timings are taken inside the page (performance.now()), so webdriver round trips do not count.
WATCH_REVIEW_JS = """
window.__bench = {};
const drawn = () => ['fig-measured', 'fig-params', 'fig-stats'].every(id => {
  const g = document.querySelector('#' + id + ' .js-plotly-plot');
  return g && g.data && g.data.length > 2 && g.querySelector('.scatterlayer .trace'); });
const tick = () => {
  const b = window.__bench, status = document.getElementById('run-status');
  if (!b.ready && status && status.textContent.includes('Diagnosis ready')) b.ready = performance.now();
  if (b.ready && !b.drawn && drawn()) b.drawn = performance.now();
  if (!b.drawn) requestAnimationFrame(tick);
};
requestAnimationFrame(tick);
"""
WATCH_SLIDER_JS = """
const before = document.getElementById('ro-h').textContent;
window.__move = {};
const handle = document.querySelector('#pfa-slider [role=slider]');
handle.addEventListener('keydown', () => { window.__move.start = performance.now(); },
                        {once: true, capture: true});
const tick = () => {
  const m = window.__move, h = document.getElementById('ro-h').textContent;
  const g = document.querySelector('#fig-weibull .js-plotly-plot');
  const x0 = g && g.layout.shapes[0].x0;
  const moved = Math.abs(x0 - parseFloat(h)) <= 1e-3 * parseFloat(h);
  if (m.start && h !== before && moved) m.end = performance.now();
  else requestAnimationFrame(tick);
};
requestAnimationFrame(tick);
"""


def main() -> None:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from werkzeug.serving import make_server

    work = Path(tempfile.mkdtemp(prefix="bench-dashboard-"))
    sample_dir = two_hour_log(work / "samples")
    app = create_app(sample_dir, work / "cache")
    engine = app.engine
    interval = (0.0, 600.0)
    start = time.perf_counter()
    key = engine.run("two_hours", interval, DiagnoserSettings())
    print(f"diagnosis of the 2 h log (real core, once; then cached): {time.perf_counter() - start:.1f} s")

    result, log = engine.result(key), engine.log("two_hours")
    builds = []
    for _ in range(3):
        start = time.perf_counter()
        figs = [
            review.measured_figure(log, result.diagnosis),
            review.parameters_figure(log, result.diagnosis, result.h0_band),
            review.statistics_figure(result.diagnosis),
        ]
        builds.append(time.perf_counter() - start)
    size = sum(len(f.to_json()) for f in figs) / 1e6
    print(f"server build of the three review figures: {min(builds) * 1000:.0f} ms, JSON {size:.2f} MB")

    server = make_server("127.0.0.1", 0, app.server, threaded=True)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    driver = chromium_driver("bench-chromium-")
    try:
        driver.get(f"http://127.0.0.1:{server.server_port}/?log=two_hours&cal=0:600")
        _until(lambda: driver.find_elements(By.ID, "run-status"))
        driver.execute_script(WATCH_REVIEW_JS)
        _, bench = _until(lambda: driver.execute_script("return window.__bench.drawn && window.__bench"))
        print(
            f"review view drawn {(bench['drawn'] - bench['ready']) / 1000:.2f} s after 'Diagnosis ready'"
            " (target < 3 s)"
        )

        driver.find_element(By.XPATH, "//*[contains(@class, 'tab') and normalize-space()='Tuning']").click()
        _until(lambda: driver.find_elements(By.ID, "ro-h"))
        handle = driver.find_element(By.CSS_SELECTOR, "#pfa-slider [role=slider]")
        handle.click()
        time.sleep(1.0)
        moves = []
        for _ in range(SLIDER_MOVES):
            driver.execute_script(WATCH_SLIDER_JS)
            handle.send_keys(Keys.ARROW_RIGHT)
            _, move = _until(lambda: driver.execute_script("return window.__move.end && window.__move"))
            moves.append((move["end"] - move["start"]) / 1000)
            time.sleep(0.3)
        print(
            f"threshold slider move -> new h and line: median {statistics.median(moves) * 1000:.0f} ms, "
            f"worst {max(moves) * 1000:.0f} ms over {SLIDER_MOVES} moves (target < 300 ms)"
        )
    finally:
        driver.quit()
        server.shutdown()

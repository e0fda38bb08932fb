"""Dashboard speed in a real browser (headless Chromium): a 2 h log (72,000 samples × 13 channels), and a
24 h log at 10 Hz (864,000 samples) opened from a library folder.

Figures printed for the 2 h log (BENCH_DASHBOARD=2h for this part only):
* diagnosis time of the 2 h log with the real core (off the request thread in the app; cached after);
* review view: time from "Diagnosis ready" in the page to all three review plots drawn with data;
* threshold slider: time from one key press on the P_FA slider to the new h in the read-outs and the
  threshold line moved on the Weibull plot (median and worst of 10 moves);
* server-side build time of the three review figures and the figure JSON size.

The 2 h log is the bundled one-hour incident-free log followed by the washout and lost-circulation
logs (time shifted; the joins are steps, which the diagnosis may flag: that is fine for a speed test).

Figures printed for the 24 h log (BENCH_DASHBOARD=day for this part only), a Parquet file in a library
folder under /tmp with a folder well.toml and a truth file giving the calibration interval, opened by
its link as a user would (the diagnosis runs in the page's background callback, cold):
* the progress percentages the page showed while diagnosing, and the diagnosis time;
* review view: time from "Diagnosis ready" to all three review plots drawn with data;
* zoom: time from a zoom on the statistics plot (Plotly.relayout, as a drag does) to all three plots
  showing the new range with re-downsampled data (median and worst of 5);
* an events-table row click and an h:mm:ss jump, to all three plots on the new range.

The 24 h log tiles the bundled logs (incident-free hour, washout, lost circulation, gas influx, ...),
time shifted, until 864,000 rows. BENCH_DAY_CORE=stand-in diagnoses it with the tests' stand-in core
(tests/app/app_fakes.py: a Diagnosis of the same shape, 864,000 rows of estimates and statistics, in
seconds instead of the real core's tens of CPU-minutes), to time what the page does with a day's
diagnosis on a machine too loaded for the real one.
Run: .venv/bin/python -m benchmarks bench_dashboard
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import sys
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


DAY_PARTS = (
    "incident_free_1h.parquet",
    "washout.csv",
    "lost_circulation.csv",
    "gas_influx_a.csv",
    "bit_plugging.csv",
    "pack_off.csv",
)
SAMPLES_24H = 864_000
ZOOMS = 5


def tiled_log(parts: tuple[str, ...], rows: int) -> pd.DataFrame:
    """The bundled logs one after another, time shifted, repeated until ``rows`` rows."""
    frames, offset, n = [], 0.0, 0
    while n < rows:
        for name in parts:
            path = SAMPLES / name
            frame = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
            frame = frame[[*columns.canonical(4), REFERENCE]].iloc[:-1].copy()
            frame[columns.TIME] = frame[columns.TIME] - frame[columns.TIME].iloc[0] + offset
            offset = float(frame[columns.TIME].iloc[-1]) + 0.1
            frames.append(frame)
            n += len(frame)
    return pd.concat(frames, ignore_index=True).iloc[:rows]


def two_hour_log(folder: Path) -> Path:
    log = tiled_log(PARTS, SAMPLES_2H)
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
    parts = os.environ.get("BENCH_DASHBOARD", "2h,day").split(",")
    if "2h" in parts:
        two_hours()
    if "day" in parts:
        one_day()


def day_library(folder: Path) -> Path:
    """A library folder with the 24 h Parquet log, a folder well.toml (the bundled loop's file) and a
    truth file whose calibration interval the page takes."""
    day = folder / "rig" / "day.parquet"
    day.parent.mkdir(parents=True)
    log = tiled_log(DAY_PARTS, SAMPLES_24H)
    log.to_parquet(day, index=False)
    shutil.copy(REPO / "drilldiag" / "data" / "flow_loop.toml", day.parent / "well.toml")
    (day.parent / "day.truth.json").write_text(json.dumps({"calibration": [0.0, 600.0], "incidents": []}))
    print(
        f"24 h log: {len(log)} samples x {log.shape[1]} channels, {day.stat().st_size / 1e6:.0f} MB Parquet"
    )
    return folder


# Zoom and jumps: the time from the action until all three plots show the range with their data patched.
WATCH_RANGE_JS = """
window.__range = {start: performance.now()};
const [lo, hi] = arguments[0];
const ids = ['fig-measured', 'fig-params', 'fig-stats'];
const shown = () => ids.every(id => {
  const g = document.querySelector('#' + id + ' .js-plotly-plot');
  const r = g && g.layout.xaxis.range, x = g && g._fullData && g._fullData[0].x;
  return r && Math.abs(r[0] - lo) < 0.05 && Math.abs(r[1] - hi) < 0.05 && x.length > 10
    && x[0] >= lo - 0.5 && x[x.length - 1] <= hi + 0.5; });
const tick = () => { if (shown()) window.__range.end = performance.now(); else requestAnimationFrame(tick); };
requestAnimationFrame(tick);
"""


# The page's callback requests between "Diagnosis ready" and the review drawn: where the time goes.
REQUESTS_JS = """
const [ready, drawn] = arguments;
return performance.getEntriesByType('resource')
  .filter(e => e.name.includes('_dash-update-component') && e.startTime >= ready - 50 && e.startTime < drawn)
  .map(e => [e.startTime - ready, e.responseEnd - e.startTime, e.transferSize]);
"""


def _print_requests(driver, bench: dict) -> None:
    requests = driver.execute_script(REQUESTS_JS, bench["ready"], bench["drawn"])
    last = max((start + took for start, took, _ in requests), default=0.0)
    print(
        f"  {len(requests)} callback requests after 'Diagnosis ready'; the last answered at"
        f" {last / 1000:.2f} s, the plots drawn {(bench['drawn'] - bench['ready'] - last) / 1000:.2f} s"
        " after it; longest:"
    )
    for start, took, size in sorted(requests, key=lambda r: -r[1])[:4]:
        print(f"    sent at {start / 1000:.2f} s, {took / 1000:.2f} s to answer, {size / 1e3:.0f} kB")


def _range_time(driver, minutes: tuple[float, float], act) -> float:
    driver.execute_script(WATCH_RANGE_JS, list(minutes))
    act()
    _, done = _until(lambda: driver.execute_script("return window.__range.end && window.__range"))
    return (done["end"] - done["start"]) / 1000


def one_day() -> None:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from werkzeug.serving import make_server

    work = Path(tempfile.mkdtemp(prefix="bench-dashboard-day-"))
    library = day_library(work / "library")
    core = None
    if os.environ.get("BENCH_DAY_CORE") == "stand-in":
        sys.path.insert(0, str(REPO / "tests" / "app"))
        from app_fakes import FakeCore

        core = FakeCore()
        print("24 h log diagnosed by the stand-in core (the page's timings; not the core's)")
    app = create_app(work / "no-samples", work / "cache", library=library, core=core)
    server = make_server("127.0.0.1", 0, app.server, threaded=True)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    driver = chromium_driver("bench-chromium-")
    try:
        start = time.perf_counter()
        driver.get(f"http://127.0.0.1:{server.server_port}/?log=library:rig/day.parquet")
        _until(lambda: driver.find_elements(By.ID, "run-status"))
        driver.execute_script(WATCH_REVIEW_JS)
        seen: list[str] = []
        end = time.perf_counter() + 7200
        while time.perf_counter() < end:
            text = driver.find_element(By.ID, "run-progress").text
            if text and (not seen or seen[-1] != text):
                seen.append(text)
            if driver.execute_script("return window.__bench.ready"):
                break
            time.sleep(1.0)
        diagnosed = time.perf_counter() - start
        percents = [t for t in seen if "%" in t]
        print(
            f"diagnosis of the 24 h log in the page (cold): {diagnosed:.0f} s; progress shown: "
            f"{len(percents)} percentages, {percents[:1]} ... {percents[-1:]}"
        )
        _, bench = _until(lambda: driver.execute_script("return window.__bench.drawn && window.__bench"))
        print(
            f"24 h review view drawn {(bench['drawn'] - bench['ready']) / 1000:.2f} s after 'Diagnosis ready'"
            " (target < 3 s)"
        )
        print(f"status: {driver.find_element(By.ID, 'run-status').text}")
        _print_requests(driver, bench)
        time.sleep(2.0)
        zooms = []
        for i in range(ZOOMS):
            lo = 60.0 + 200.0 * i
            zooms.append(
                _range_time(
                    driver,
                    (lo, lo + 30.0),
                    lambda lo=lo: driver.execute_script(
                        "Plotly.relayout(document.querySelector('#fig-stats .js-plotly-plot'),"
                        " {'xaxis.range[0]': arguments[0], 'xaxis.range[1]': arguments[1]});",
                        lo,
                        lo + 30.0,
                    ),
                )
            )
            time.sleep(0.5)
        print(
            f"24 h zoom -> three plots on the new range: median {statistics.median(zooms):.2f} s, "
            f"worst {max(zooms):.2f} s over {ZOOMS} zooms (target < 1 s)"
        )
        rows = driver.find_elements(By.CSS_SELECTOR, ".event-row")
        if rows:
            cells = rows[len(rows) // 2].find_elements(By.TAG_NAME, "td")
            h, m, sec = (int(v) for v in cells[3].text.split(":"))
            event_s = 3600 * h + 60 * m + sec
            duration = float(cells[4].text.split()[0])
            pad = max(60.0, duration)
            window = ((event_s - pad) / 60.0, (event_s + duration + pad) / 60.0)
            took = _range_time(driver, window, rows[len(rows) // 2].click)
            print(
                f"24 h events table: {len(rows)} rows; a row click -> three plots on the event: {took:.2f} s"
            )
        box = driver.find_element(By.ID, "jump-time")

        def jump() -> None:
            box.clear()
            box.send_keys("12:00:00", Keys.ENTER)

        jumped = _range_time(driver, (715.0, 725.0), jump)
        print(f"24 h jump to 12:00:00 -> three plots on 11:55:00-12:05:00: {jumped:.2f} s")
    finally:
        driver.quit()
        server.shutdown()


def two_hours() -> None:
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

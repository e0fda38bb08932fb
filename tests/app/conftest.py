"""Fixtures for the dashboard tests: a stand-in core, the app on a synthetic sample folder, a
browserless callback caller, and Debian's chromium + chromedriver for dash_duo (offline).

Browser tests are marked ``browser``. Where chromium is missing they are skipped locally, but under CI
(any truthy CI: true, 1, yes, on, in any case) they fail: a missing install step must not hide behind a
skip.
"""

from __future__ import annotations

import atexit
import json
import os
import shutil
import socket
import tempfile
from pathlib import Path

import pytest
from app_fakes import FakeCore, write_sample_dir
from browser_policy import missing_browser_outcome
from drilldiag_app import create_app

CHROMIUM = os.environ.get("DRILLDIAG_CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("DRILLDIAG_CHROMEDRIVER", "/usr/bin/chromedriver")
COMMON_FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
# Point selenium straight at the driver: Selenium Manager would otherwise try the internet first.
os.environ.setdefault("SE_CHROMEDRIVER", CHROMEDRIVER)
os.environ.setdefault("SE_OFFLINE", "true")

_profiles: list[str] = []
atexit.register(lambda: [shutil.rmtree(p, ignore_errors=True) for p in _profiles])


def browser_available() -> bool:
    return bool(shutil.which(CHROMIUM) and shutil.which(CHROMEDRIVER))


def pytest_runtest_setup(item):
    if item.get_closest_marker("browser") is None or browser_available():
        return
    message = f"needs {CHROMIUM} and {CHROMEDRIVER} (make browser: apt-get install chromium chromium-driver)"
    if missing_browser_outcome(os.environ.get("CI")) == "fail":
        pytest.fail(f"browser test cannot run under CI: {message}", pytrace=False)
    pytest.skip(message)


def pytest_setup_options():
    """dash.testing hook: the selenium Options handed to webdriver.Chrome()."""
    from selenium.webdriver.chrome.options import Options

    options = Options()
    options.binary_location = CHROMIUM
    for flag in ["--headless", *COMMON_FLAGS, "--window-size=1400,1000"]:
        options.add_argument(flag)
    profile = tempfile.mkdtemp(prefix="chromium-profile-")
    _profiles.append(profile)
    options.add_argument(f"--user-data-dir={profile}")
    return options


@pytest.fixture
def sample_dir(tmp_path: Path) -> Path:
    return write_sample_dir(tmp_path / "sample_data")


@pytest.fixture
def fake_core() -> FakeCore:
    return FakeCore()


@pytest.fixture
def dash_app(sample_dir: Path, tmp_path: Path, fake_core: FakeCore):
    return create_app(sample_dir, tmp_path / "cache", core=fake_core)


@pytest.fixture
def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def screenshot_dir(tmp_path_factory) -> Path:
    """Where browser tests save a screenshot of each view (DRILLDIAG_SCREENSHOT_DIR, e.g. docs/img)."""
    chosen = os.environ.get("DRILLDIAG_SCREENSHOT_DIR")
    folder = Path(chosen) if chosen else tmp_path_factory.mktemp("dashboard-screenshots")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def callback_body(app, output: str, values: dict, changed: list[str]) -> dict:
    """The JSON a browser posts to /_dash-update-component for the callback of ``app`` whose output id
    contains ``output``; ``values``: {"id.prop": value}; ``changed``: the triggering "id.prop"s."""
    matches = [c for c in app._callback_list if output in c["output"]]
    assert len(matches) == 1, f"{len(matches)} callbacks match {output!r}"
    cb = matches[0]

    def fill(specs):
        return [{**s, "value": values.get(f"{s['id']}.{s['property']}")} for s in specs]

    outputs = [
        {"id": part.rsplit(".", 1)[0], "property": part.rsplit(".", 1)[1].split("@")[0]}
        for part in cb["output"].strip(".").split("...")
    ]
    return {
        "output": cb["output"],
        "outputs": outputs if len(outputs) > 1 else outputs[0],
        "inputs": fill(cb["inputs"]),
        "state": fill(cb["state"]),
        "changedPropIds": changed,
    }


class CallbackCaller:
    """Calls a registered callback through Dash's own HTTP endpoint, without a browser."""

    def __init__(self, app) -> None:
        self.app = app
        self.client = app.server.test_client()

    def __call__(self, output: str, values: dict, changed: list[str]) -> dict:
        """Arguments as :func:`callback_body`'s. Returns {id: {prop: value}} of the response."""
        body = callback_body(self.app, output, values, changed)
        response = self.client.post("/_dash-update-component", json=body)
        if response.status_code == 204:
            return {}
        assert response.status_code == 200, response.get_data(as_text=True)[-2000:]
        return json.loads(response.get_data(as_text=True))["response"]


@pytest.fixture
def call(dash_app) -> CallbackCaller:
    return CallbackCaller(dash_app)


@pytest.fixture
def chromium():
    """Headless Chromium (selenium, no server) for pages opened from file://, with its console log."""
    from selenium import webdriver

    options = pytest_setup_options()
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(options=options)
    yield driver
    driver.quit()

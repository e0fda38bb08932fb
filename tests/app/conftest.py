"""Fixtures for the dashboard tests: a stand-in core, the app on a synthetic sample folder, a
browserless callback caller, and Debian's chromium + chromedriver for dash_duo (offline).

Browser tests are marked ``browser``. Where chromium is missing they are skipped locally, but under CI
(any truthy CI: true, 1, yes, on, in any case) they fail: a missing install step must not hide behind a
skip.
"""

from __future__ import annotations

import atexit
import os
import shutil
import socket
import tempfile
from pathlib import Path

import pytest
from app_fakes import FakeCore, write_sample_dir
from browser_policy import missing_browser_outcome
from dash_calls import CallbackCaller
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

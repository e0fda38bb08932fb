"""`drilldiag app` as a real server in a subprocess, for the tests that must go over HTTP (auth,
headers, body limits, SIGTERM): started on a free port, waited for, and spoken to with urllib; and the
body of a "Run diagnosis" click."""

from __future__ import annotations

import base64
import contextlib
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from dataclasses import dataclass
from email.message import Message
from pathlib import Path

from dash_calls import callback_body
from drilldiag_app.engine import BUNDLED_WELL, NO_MAPPING
from drilldiag_app.views.settings.ids import SETTING_CONTROLS

from drilldiag.pipeline.settings import DiagnoserSettings

DRILLDIAG = Path(sys.executable).with_name("drilldiag")
START_TIMEOUT_S = 90.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_diagnosis_body(app, log_id: str, start_s: float, end_s: float) -> dict:
    """The body of a click on "Run diagnosis" (default settings) for ``app``'s endpoint."""
    values = {f"{c}.value": getattr(DiagnoserSettings(), n) for n, c in SETTING_CONTROLS.items()}
    values |= {
        "run-button.n_clicks": 1,
        "log.value": log_id,
        "cal-start.value": start_s,
        "cal-end.value": end_s,
        # the log's own well and mapping, as the panel shows them for a bundled case
        "well.value": BUNDLED_WELL,
        "mapping.value": NO_MAPPING,
    }
    return callback_body(app, "run-status", values, ["run-button.n_clicks"])


@dataclass
class Reply:
    status: int
    headers: Message  # case-insensitive, as HTTP headers are
    body: bytes


@dataclass
class Dashboard:
    process: subprocess.Popen
    url: str

    def request(
        self,
        path: str,
        auth: tuple[str, str] | None = None,
        data: bytes | None = None,
        headers: dict[str, str] | None = None,
    ) -> Reply:
        headers = dict(headers or {})
        if auth is not None:
            headers["Authorization"] = "Basic " + base64.b64encode(":".join(auth).encode()).decode()
        if data is not None:
            headers.setdefault("Content-Type", "application/json")
        req = urllib.request.Request(self.url + path, data=data, headers=headers)
        try:
            with urllib.request.urlopen(req, timeout=60) as response:
                return Reply(response.status, response.headers, response.read())
        except urllib.error.HTTPError as error:
            return Reply(error.code, error.headers, error.read())


@contextlib.contextmanager
def running_dashboard(sample_dir: Path, cache_dir: Path, *args: str):
    """`drilldiag app` on 127.0.0.1:<free port> over ``sample_dir``; stopped (SIGTERM) at the end."""
    port = free_port()
    command = [str(DRILLDIAG), "app", "--no-warm", "--port", str(port), "--sample-dir", str(sample_dir)]
    process = subprocess.Popen(
        [*command, "--cache-dir", str(cache_dir), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    dashboard = Dashboard(process, f"http://127.0.0.1:{port}")
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while True:
            if process.poll() is not None:
                raise AssertionError(f"the server ended: {process.stdout.read().decode()[-2000:]}")
            with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), timeout=1):
                break
            if time.monotonic() > deadline:
                raise AssertionError("the server did not start listening")
            time.sleep(0.2)
        yield dashboard
    finally:
        process.terminate()
        try:
            process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()

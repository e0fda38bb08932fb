"""The WSGI server: waitress, not Flask's development server; no banner naming Python; the request
body capped before it is read; the answers waitress writes itself (413, 400) with the security headers;
on SIGTERM (or Ctrl-C) every child process (background diagnoses) ends with the server.
"""

from __future__ import annotations

import contextlib
import ipaddress
import signal
import sys

import psutil
import waitress.server
from waitress.channel import HTTPChannel
from waitress.task import ErrorTask

from drilldiag.errors import DrilldiagError

from .headers import error_headers
from .jobs import start_job_server

IDENT = "drilldiag"
THREADS = 8
CHILD_GRACE_S = 3.0


def is_loopback(host: str) -> bool:
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False  # a host name: it may resolve to anything


def check_exposure(host: str, has_credentials: bool, debug: bool) -> None:
    """Refuse what would open the dashboard to others: no credentials, or debug mode, off loopback."""
    if is_loopback(host):
        return
    if debug:
        raise DrilldiagError(
            f"--debug is refused on {host}: debug mode shows tracebacks and server internals to whoever "
            "reaches the page; use it on 127.0.0.1 only"
        )
    if not has_credentials:
        raise DrilldiagError(
            f"refusing to serve on {host} without credentials: anyone who can reach it could use the "
            "dashboard. Give --auth-file FILE (lines user:password, or user:HASH from "
            "'drilldiag app --hash-password'), or serve on 127.0.0.1"
        )


def end_children(grace_s: float = CHILD_GRACE_S) -> None:
    """Terminate every descendant process, then kill those still there after ``grace_s``."""
    children = psutil.Process().children(recursive=True)
    for child in children:
        with contextlib.suppress(psutil.NoSuchProcess):
            child.terminate()
    _, alive = psutil.wait_procs(children, timeout=grace_s)
    for child in alive:
        with contextlib.suppress(psutil.NoSuchProcess):
            child.kill()


class _HeadedErrorTask(ErrorTask):
    """Waitress's own error answer (a body over max_request_body_size, a malformed request), with the
    headers every answer of the app carries (headers.py)."""

    def execute(self) -> None:
        self.response_headers.extend(error_headers())
        super().execute()


class _Channel(HTTPChannel):
    error_task_class = _HeadedErrorTask


def _stop(signum, frame) -> None:
    raise SystemExit(128 + signum)


def serve(wsgi_app, host: str, port: int, max_body_bytes: int) -> None:
    """Serve until SIGTERM or Ctrl-C; the children go with it."""
    previous = signal.signal(signal.SIGTERM, _stop)
    try:
        sockets: dict = {}
        server = waitress.server.create_server(
            wsgi_app,
            sockets,
            host=host,
            port=port,
            ident=IDENT,
            threads=THREADS,
            max_request_body_size=max_body_bytes,
            clear_untrusted_proxy_headers=True,
        )
        # One listening server per address the host resolves to, each registered in the map.
        for listening in sockets.values():
            if isinstance(listening, waitress.server.BaseWSGIServer):
                listening.channel_class = _Channel  # waitress's seam for its own error answers
        start_job_server()
        server.run()
    finally:
        signal.signal(signal.SIGTERM, previous)
        end_children()
        sys.stdout.flush()

"""The dashboard server over real HTTP (`drilldiag app` in a subprocess): Basic authentication on
every route class, the security headers, the body limit before the body is read, and SIGTERM ending
the server and every process it started."""

from __future__ import annotations

import base64
import contextlib
import hashlib
import json
import re
import signal
import socket
import sys

import psutil
import pytest
from app_fakes import write_sample_dir
from dash_calls import callback_body
from drilldiag_app import create_app
from drilldiag_app.server.auth import hash_password
from http_dashboard import run_diagnosis_body, running_dashboard

from drilldiag import cli

PLAIN = ("ana", "plain pass:with colon")
HASHED = ("bo", "hashed-secret")
MEGABYTE = 1024 * 1024


@pytest.fixture(scope="module")
def sample_dir(tmp_path_factory):
    return write_sample_dir(tmp_path_factory.mktemp("samples"))


@pytest.fixture(scope="module")
def local_app(sample_dir, tmp_path_factory):
    """The same app in this process: it gives the callbacks' ids for the bodies posted to the server."""
    return create_app(sample_dir, tmp_path_factory.mktemp("local-cache"))


@pytest.fixture(scope="module")
def dashboard(sample_dir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("auth")
    auth_file = folder / "users"
    auth_file.write_text(f"# who may look\n{PLAIN[0]}:{PLAIN[1]}\n\n{HASHED[0]}:{hash_password(HASHED[1])}\n")
    cache = folder / "cache"
    with running_dashboard(sample_dir, cache, "--auth-file", str(auth_file), "--max-upload-mb", "1") as d:
        yield d


def _upload_body(local_app, sample_dir) -> bytes:
    head = "".join((sample_dir / "loss_demo.csv").read_text().splitlines(keepends=True)[:3000])
    data = base64.b64encode(head.encode()).decode()  # well under the server's 1 MB
    values = {"upload.contents": f"data:text/csv;base64,{data}", "upload.filename": "mine.csv"}
    return json.dumps(callback_body(local_app, "data-message", values, ["upload.contents"])).encode()


def _routes(dashboard, local_app, sample_dir) -> dict[str, tuple[str, bytes | None]]:
    """One route of each class: page, layout, dependencies, a component script, an asset, the favicon,
    a callback and an upload (the scripts' paths are fingerprinted, so read from the page)."""
    page = dashboard.request("/", auth=PLAIN).body.decode()
    script = next(s for s in re.findall(r'<script src="([^"]+)"', page) if "_dash-component-suites" in s)
    query = callback_body(local_app, "query.data", {"log.value": "loss_demo"}, ["log.value"])
    return {
        "page": ("/", None),
        "layout": ("/_dash-layout", None),
        "dependencies": ("/_dash-dependencies", None),
        "component script": (script, None),
        "asset": ("/assets/drilldiag.css", None),
        "favicon": ("/_favicon.ico", None),
        "callback": ("/_dash-update-component", json.dumps(query).encode()),
        "upload": ("/_dash-update-component", _upload_body(local_app, sample_dir)),
    }


def test_every_route_needs_the_right_credentials(dashboard, local_app, sample_dir):
    for name, (path, data) in _routes(dashboard, local_app, sample_dir).items():
        for auth in (None, (PLAIN[0], "wrong"), ("nobody", PLAIN[1]), (HASHED[0], HASHED[1] + "x")):
            reply = dashboard.request(path, auth=auth, data=data)
            assert reply.status == 401, (name, auth, reply.status)
            assert reply.headers["WWW-Authenticate"].startswith('Basic realm="drilldiag"'), name
            assert b"loss_demo" not in reply.body, name
        for auth in (PLAIN, HASHED):
            assert dashboard.request(path, auth=auth, data=data).status == 200, (name, auth)


def test_every_response_carries_the_security_headers_and_no_python_banner(dashboard):
    for auth in (None, PLAIN):
        headers = dashboard.request("/", auth=auth).headers
        assert headers["X-Content-Type-Options"] == "nosniff"
        assert headers["Referrer-Policy"] == "same-origin"
        csp = dict(d.strip().split(" ", 1) for d in headers["Content-Security-Policy"].split(";"))
        assert csp["frame-ancestors"] == "'none'"
        assert "'unsafe-inline'" not in csp["script-src"] and "'unsafe-eval'" not in csp["script-src"]
        assert re.search(r"'sha256-[A-Za-z0-9+/=]{44}'", csp["script-src"])
        assert headers["Server"] == "drilldiag" and "python" not in str(headers).lower()


def test_the_page_inline_scripts_are_the_ones_the_policy_allows(dashboard):
    """Each inline <script> of the page (not the JSON config) has its hash in script-src."""
    reply = dashboard.request("/", auth=PLAIN)
    allowed = reply.headers["Content-Security-Policy"]
    page = re.sub(r"<!--.*?-->", "", reply.body.decode(), flags=re.S)  # IE's conditional comment
    inline = re.findall(r"<script(?![^>]*\bsrc=)(?![^>]*application/json)[^>]*>(.*?)</script>", page, re.S)
    assert inline
    for script in inline:
        digest = base64.b64encode(hashlib.sha256(script.encode()).digest()).decode()
        assert f"'sha256-{digest}'" in allowed


def _raw_post(url: str, declared_bytes: int, sent_bytes: int, auth=PLAIN) -> bytes:
    """A POST that declares ``declared_bytes`` and sends ``sent_bytes`` of them; the server's answer."""
    host, port = url.removeprefix("http://").split(":")
    token = base64.b64encode(":".join(auth).encode()).decode()
    head = (
        f"POST /_dash-update-component HTTP/1.1\r\nHost: {host}\r\nAuthorization: Basic {token}\r\n"
        f"Content-Type: application/json\r\nContent-Length: {declared_bytes}\r\n\r\n"
    ).encode()
    with socket.create_connection((host, int(port)), timeout=60) as s:
        s.sendall(head)
        chunk = b"x" * MEGABYTE
        answer = b""
        # The server may answer and close as soon as it has read the headers: then sending fails.
        with contextlib.suppress(OSError):
            for _ in range(sent_bytes // MEGABYTE):
                s.sendall(chunk)
            s.shutdown(socket.SHUT_WR)
        with contextlib.suppress(OSError):
            while data := s.recv(65536):
                answer += data
    return answer


def _answer_headers(answer: bytes) -> dict[str, str]:
    head = answer.split(b"\r\n\r\n", 1)[0].decode("latin-1").split("\r\n")[1:]
    return dict(line.split(": ", 1) for line in head)


def _assert_secured(answer: bytes) -> None:
    """The answer (waitress's own, written without the app) carries the security headers."""
    headers = _answer_headers(answer)
    assert headers["X-Content-Type-Options"] == "nosniff", headers
    assert headers["X-Frame-Options"] == "DENY"
    assert "frame-ancestors 'none'" in headers["Content-Security-Policy"]
    assert headers["Server"] == "drilldiag" and "python" not in str(headers).lower()


def test_the_page_config_does_not_name_the_python_version(dashboard):
    page = dashboard.request("/", auth=PLAIN).body.decode()
    config = json.loads(
        re.search(r'<script id="_dash-config" type="application/json">(.*?)</script>', page).group(1)
    )
    assert "python_version" not in config and sys.version not in page
    assert config["requests_pathname_prefix"] == "/"  # the rest of the config is still there


def test_a_malformed_request_is_answered_400_with_the_security_headers(dashboard):
    host, port = dashboard.url.removeprefix("http://").split(":")
    with socket.create_connection((host, int(port)), timeout=60) as s:
        s.sendall(b"GET / HTTP/1.1\r\nHost: x\r\nContent-Length: many\r\n\r\n")
        answer = b""
        with contextlib.suppress(OSError):
            while data := s.recv(65536):
                answer += data
    assert answer.startswith(b"HTTP/1.1 400"), answer[:200]
    _assert_secured(answer)


def test_a_forged_large_post_is_refused_before_it_is_held_in_memory(dashboard):
    """143 MB declared, 20 MB sent, limit 1 MB (1.3 MB of request body): 413, and the server's memory
    does not grow by the body (issue 16 saw +770 MB)."""
    server = psutil.Process(dashboard.process.pid)
    before = server.memory_info().rss
    answer = _raw_post(dashboard.url, 143 * MEGABYTE, 20 * MEGABYTE)
    assert answer.startswith(b"HTTP/1.1 413"), answer[:200]
    _assert_secured(answer)
    assert server.memory_info().rss - before < 20 * MEGABYTE
    assert dashboard.request("/", auth=PLAIN).status == 200, "the server still serves"


def test_an_upload_over_the_limit_is_answered_413(dashboard):
    """An honest 3 MB body (over 1 MB × 4/3 + 1 MB); sent raw, since the server may answer and close
    before the client has finished sending."""
    answer = _raw_post(dashboard.url, 3 * MEGABYTE, 3 * MEGABYTE)
    assert answer.startswith(b"HTTP/1.1 413")
    _assert_secured(answer)


def test_the_app_refuses_an_open_network_address_without_credentials(capsys, tmp_path):
    assert cli.main(["app", "--no-warm", "--host", "0.0.0.0", "--cache-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: refusing to serve on 0.0.0.0 without credentials") and "--auth-file" in err


def test_debug_is_refused_off_loopback(capsys, tmp_path):
    auth_file = tmp_path / "users"
    auth_file.write_text("ana:secret\n")
    argv = ["app", "--no-warm", "--host", "0.0.0.0", "--debug", "--auth-file", str(auth_file)]
    assert cli.main(argv) == 2
    assert "--debug is refused on 0.0.0.0" in capsys.readouterr().err


def test_a_malformed_auth_file_names_its_line(capsys, tmp_path):
    auth_file = tmp_path / "users"
    auth_file.write_text("ana:secret\n# fine\nbo\n")
    assert cli.main(["app", "--no-warm", "--host", "0.0.0.0", "--auth-file", str(auth_file)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: auth file {auth_file}, line 3: expected 'user:password'")


def test_sigterm_ends_the_server_and_every_child(local_app, sample_dir, tmp_path):
    """A diagnosis runs in a background process; SIGTERM to `drilldiag app` ends it and the server."""
    with running_dashboard(sample_dir, tmp_path / "cache") as dashboard:
        body = run_diagnosis_body(local_app, "loss_demo", 0.0, 600.0)
        reply = dashboard.request("/_dash-update-component", data=json.dumps(body).encode())
        assert reply.status == 200, reply.body[-500:]
        server = psutil.Process(dashboard.process.pid)
        descendants = server.children(recursive=True)
        assert descendants, "the diagnosis runs in a child process"
        dashboard.process.send_signal(signal.SIGTERM)
        _, alive = psutil.wait_procs([server, *descendants], timeout=10)
        assert not alive, f"still running after SIGTERM: {alive}"

"""A 12 MB CSV (a 2-hour log is about 10.5 MB) uploaded over real HTTP to `drilldiag app` with its
default upload limit (200 MB): it becomes a log choice, kept under its content hash, read by the server.

Issue 12: "an upload of a 12 MB CSV works". The body is what the browser's upload component posts (the
file as a base64 data URL, 16 MB), through the server's body limit and Dash's callback endpoint.
"""

from __future__ import annotations

import base64
import hashlib
import json

from app_fakes import synthetic_frame, write_sample_dir
from dash_calls import callback_body
from drilldiag_app import create_app
from http_dashboard import running_dashboard

MEGABYTE = 1024 * 1024


def test_a_12_mb_csv_upload_becomes_a_log(tmp_path):
    sample_dir = write_sample_dir(tmp_path / "samples")
    csv = synthetic_frame(duration_s=6400.0).to_csv(index=False).encode()
    assert 12 * MEGABYTE <= len(csv) < 13 * MEGABYTE, len(csv)
    local_app = create_app(sample_dir, tmp_path / "local-cache")  # gives the callback's ids
    url = "data:text/csv;base64," + base64.b64encode(csv).decode()
    values = {"upload.contents": url, "upload.filename": "two_hours.csv"}
    body = json.dumps(callback_body(local_app, "..log.value...log.options", values, ["upload.contents"]))
    cache = tmp_path / "cache"
    with running_dashboard(sample_dir, cache) as dashboard:
        reply = dashboard.request("/_dash-update-component", data=body.encode())
    assert reply.status == 200, reply.body[:500]
    out = json.loads(reply.body)["response"]
    log_id = out["log"]["value"]
    assert log_id.startswith("upload:"), out
    assert {"label": "Uploaded: two_hours.csv", "value": log_id} in out["log"]["options"]
    assert out["data-message"]["children"].startswith("Loaded."), out["data-message"]
    # Read by the server: the default H0 interval is the core's automatic choice on this log's rows.
    assert out["cal-start"]["value"] is not None and out["cal-end"]["value"] > out["cal-start"]["value"]
    # Kept under its content hash (the engine's digest of the bytes), never under the browser's name.
    assert log_id == "upload:" + hashlib.sha256(csv + b"\0").hexdigest()[:24]

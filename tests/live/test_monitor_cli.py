"""`drilldiag monitor` in a real subprocess: a log written while it follows gives the batch events; a saved
calibration restarts it; truncation and replacement are said; SIGTERM and Ctrl-C end it cleanly."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from live_case import CALIBRATION

from drilldiag import cli

#: Longest wait for the subprocess to get somewhere (a guard against a hang, not a timing assertion).
PATIENCE_S = 900.0
CONTRACT_FIELDS = ("type", "position", "start_s", "end_s", "magnitude", "magnitude_unit")


@pytest.fixture(autouse=True, scope="module")
def _ctrl_c_reaches_the_monitor():
    """A background job of a non-interactive shell (``make test &``, ``nohup``) starts with SIGINT
    ignored, and a child inherits an ignored signal through exec: the monitor started here would never
    see the Ctrl-C these tests send it, and would wait for ever (seen twice in whole-suite runs started
    in the background). A Python handler in this process is reset to the default in the child, where
    Python installs its own; so each child starts as from a terminal."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _start(tmp_path: Path, *args: str) -> tuple[subprocess.Popen, Path]:
    err = tmp_path / "stderr.txt"
    command = [sys.executable, "-m", "drilldiag.cli", "monitor", *args]
    with open(err, "w") as handle:
        proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=handle)
    return proc, err


def _wait_for(proc: subprocess.Popen, done, what: str) -> None:
    end = time.monotonic() + PATIENCE_S
    while not done():
        if proc.poll() is not None:
            pytest.fail(f"monitor exited ({proc.returncode}) before {what}")
        if time.monotonic() > end:
            proc.kill()
            pytest.fail(f"monitor never got to {what}")
        time.sleep(0.2)


def _changes(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.endswith("}")]


def _final(changes: list[dict]) -> list[dict]:
    """The last reported state of each event, in order of id."""
    last = {c["id"]: c for c in changes}
    return [last[k] for k in sorted(last)]


def _all_ended(out: Path, n: int):
    return lambda: len([c for c in _changes(out) if c["kind"] == "end"]) >= n


def _assert_batch_events(changes: list[dict], batch: list[dict]) -> None:
    final = _final(changes)
    assert [(c["type"], c["position"], c["start_s"]) for c in final] == [
        (e["type"], e["position"], e["start_s"]) for e in batch
    ]
    for c, e in zip(final, batch, strict=True):
        assert c["kind"] == "end" and c["end_s"] == e["end_s"]
        assert c["magnitude"] == pytest.approx(e["magnitude"], rel=1e-9)  # medians, summed in another order
    for c in changes:
        assert c["kind"] in ("start", "update", "end") and set(CONTRACT_FIELDS) <= set(c)
    assert [c["kind"] for c in changes if c["kind"] == "start"] == ["start"] * len(batch)


def test_a_log_written_while_monitor_follows_it_gives_the_batch_events(
    tmp_path, incident_lines, incident_batch
):
    _, batch, _ = incident_batch
    assert batch, "the cut log must hold an incident"
    log, out = tmp_path / "growing.csv", tmp_path / "events.jsonl"
    log.write_text("")
    proc, err = _start(tmp_path, str(log), "--calibration", CALIBRATION, "--follow", "--jsonl", str(out))
    text = ("\n".join(incident_lines) + "\n").encode()
    step = 48_611  # bytes per write: cuts fall inside lines, so partial last lines are met throughout
    with open(log, "ab") as handle:
        for k in range(0, len(text), step):
            handle.write(text[k : k + step])
            handle.flush()
            time.sleep(0.05)
    _wait_for(proc, _all_ended(out, len(batch)), "the end of every batch event")
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(60) == 0
    stderr = err.read_text()
    assert "Traceback" not in stderr
    assert "note: calibrated on 0:600 s" in stderr
    assert stderr.rstrip().splitlines()[-1].startswith("monitor stopped (terminated) after ")
    _assert_batch_events(_changes(out), batch)


def test_a_saved_calibration_restarts_monitoring_and_ctrl_c_ends_it(tmp_path, incident_batch):
    log, batch, saved = incident_batch
    out = tmp_path / "events.jsonl"
    proc, err = _start(tmp_path, str(log), "--calibration-file", str(saved), "--follow", "--jsonl", str(out))
    _wait_for(proc, _all_ended(out, len(batch)), "the end of every batch event")
    proc.send_signal(signal.SIGINT)
    assert proc.wait(60) == 130
    stderr = err.read_text()
    assert "Traceback" not in stderr and "calibrated on" not in stderr
    assert "note: the saved calibration, made on 0:600 s; monitoring" in stderr
    assert stderr.rstrip().splitlines()[-1].startswith("monitor stopped (interrupted) after ")
    _assert_batch_events(_changes(out), batch)


def test_a_truncated_then_replaced_log_is_said_and_followed_again(
    tmp_path, tmp_log, log_frame, incident_batch
):
    saved = incident_batch[2]
    log = tmp_log(log_frame(n=300), name="short.csv")
    proc, err = _start(tmp_path, str(log), "--calibration-file", str(saved), "--follow")
    _wait_for(proc, lambda: "monitoring" in err.read_text(), "monitoring")
    log_frame(n=100, seed=1).to_csv(log, index=False)  # the same file, shorter
    _wait_for(proc, lambda: "was truncated" in err.read_text(), "the truncation")
    replacement = tmp_path / "new.csv"
    log_frame(n=400, seed=2).to_csv(replacement, index=False)
    os.replace(replacement, log)
    _wait_for(proc, lambda: "was replaced" in err.read_text(), "the replacement")
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(60) == 0
    stderr = err.read_text()
    assert "Traceback" not in stderr and "error:" not in stderr
    assert f"note: {log} was truncated" in stderr and "reading it again from its start" in stderr


def test_a_bad_row_is_an_error_naming_file_row_and_line(tmp_log, log_frame, incident_batch, capsys):
    frame = log_frame(n=300).astype(object)
    frame.loc[250, "q_c_lpm"] = "abc"
    log = tmp_log(frame, name="bad.csv")
    assert cli.main(["monitor", str(log), "--calibration-file", str(incident_batch[2])]) == 2
    err = capsys.readouterr().err
    assert "error: bad.csv: " in err and "row 251 (line 252 of the file)" in err and "q_c_lpm" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--calibration", "auto"], "--calibration auto needs the whole log"),
        (["--calibration", "600:0"], "--calibration END must be after START"),
        (["--calibration", "0:600", "--follow", "--jsonl", "/no/such/folder/x.jsonl"], "does not exist"),
    ],
)
def test_bad_options_are_one_line_errors(tmp_log, log_frame, capsys, args, message):
    assert cli.main(["monitor", str(tmp_log(log_frame())), *args]) == 2
    assert message in capsys.readouterr().err


def test_follow_needs_a_csv_and_the_log_must_exist(tmp_path, tmp_log, log_frame, capsys):
    parquet = tmp_log(log_frame(), name="log.parquet")
    assert cli.main(["monitor", str(parquet), "--calibration", "0:600", "--follow"]) == 2
    assert "--follow reads a CSV log" in capsys.readouterr().err
    assert cli.main(["monitor", str(tmp_path / "none.csv"), "--calibration", "0:600"]) == 2
    assert "none.csv: cannot read the file" in capsys.readouterr().err


def test_a_calibration_of_another_sampling_period_is_refused(tmp_log, log_frame, incident_batch, capsys):
    log = tmp_log(log_frame(n=100, period_s=0.2), name="slow.csv")
    assert cli.main(["monitor", str(log), "--calibration-file", str(incident_batch[2])]) == 2
    assert (
        "slow.csv: rows are 0.2 s apart, the calibration was made on rows 0.1 s apart"
        in capsys.readouterr().err
    )


def test_a_followed_file_is_a_live_source_that_restarts_when_replaced(tmp_path, log_frame, incident_batch):
    from drilldiag.live.incremental import LogMonitor
    from drilldiag.live.replay import FollowedFile
    from drilldiag.pipeline.diagnoser import Diagnoser
    from drilldiag.pipeline.serialize import load_calibration
    from drilldiag.well import load_well

    calibration = load_calibration(incident_batch[2])
    path = tmp_path / "rig.csv"
    frame = log_frame(n=300)
    lines = frame.to_csv(index=False).splitlines()
    path.write_text("\n".join(lines[:101]) + "\n")
    monitor = LogMonitor(Diagnoser(load_well(), calibration.settings), "rig.csv", calibration=calibration)
    source = FollowedFile(str(path), monitor)
    assert source.thresholds is None and not source.done
    first = source.advance(1.0, 600)
    assert [s.time_s for s in first.steps] == list(frame.time_s[:100])
    assert source.thresholds == tuple(calibration.thresholds[k] for k in ("det_t", "loc_t"))
    with open(path, "a") as handle:
        handle.write("\n".join(lines[101:201]) + "\n")
    assert [s.time_s for s in source.advance(1.0, 600).steps] == list(frame.time_s[100:200])
    replacement = tmp_path / "new.csv"
    log_frame(n=50, seed=3).to_csv(replacement, index=False)
    os.replace(replacement, path)
    again = source.advance(1.0, 600)
    assert [s.time_s for s in again.steps] == list(log_frame(n=50).time_s)  # from the new file's start
    assert monitor.rows == 50

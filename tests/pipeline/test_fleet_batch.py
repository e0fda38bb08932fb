"""`drilldiag batch`: on a Dask cluster the same events as `drilldiag diagnose` per log, failures reported.

The logs are the pipeline tests' shared loss log (conftest.py), written to files; the batch runs on a
local cluster of two worker processes, and once on a cluster started here whose address is passed.
"""

from __future__ import annotations

import csv
import json
import shutil

import pytest

from drilldiag.cli import main
from drilldiag.logs import write_log

SETTINGS = ["--window-localization", "200"]  # the shared log's settings (conftest.py)


def _summary(out) -> dict[str, dict]:
    with (out / "summary.csv").open(encoding="utf-8") as f:
        return {row["log"].rsplit("/", 1)[-1]: row for row in csv.DictReader(f)}


def _diagnosed_events(tmp_path, log_path, calibration: str) -> list[dict]:
    out = tmp_path / f"{log_path.stem}.diagnose.json"
    assert main(["diagnose", str(log_path), "--calibration", calibration, "--json", str(out), *SETTINGS]) == 0
    return json.loads(out.read_text())["events"]


@pytest.fixture(scope="module")
def library(tmp_path_factory, loss_log, loss_case):
    """truth.csv (truth file: calibration and the loss), auto.csv (no sidecar), and two that fail."""
    start_s, loss_lpm, _ = loss_case
    root = tmp_path_factory.mktemp("library")
    write_log(loss_log, root / "truth.csv")
    incident = {"type": "lost_circulation", "position": None, "start_s": start_s, "end_s": 820.0}
    incident |= {"magnitude": loss_lpm, "magnitude_unit": "L/min"}
    truth = {"calibration": [0.0, 600.0], "incidents": [incident]}
    (root / "truth.truth.json").write_text(json.dumps(truth), encoding="utf-8")
    shutil.copy(root / "truth.csv", root / "auto.csv")
    (root / "broken.csv").write_text("time_s,nothing\n0,1\n", encoding="utf-8")
    shutil.copy(root / "truth.csv", root / "badtruth.csv")
    (root / "badtruth.truth.json").write_text("{not json", encoding="utf-8")
    return root


@pytest.fixture(scope="module")
def batch_out(library, tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    code = main(["batch", str(library), "--out", str(out), "--workers", "2", "--quiet", *SETTINGS])
    return code, out


@pytest.fixture(scope="module")
def truth_events(library, tmp_path_factory) -> list[dict]:
    """``drilldiag diagnose``'s events of truth.csv on 0:600 s, which both batch runs must give."""
    return _diagnosed_events(tmp_path_factory.mktemp("diagnose"), library / "truth.csv", "0:600")


def test_batch_on_two_local_workers_gives_the_events_of_diagnose(batch_out, library, truth_events, tmp_path):
    _, out = batch_out
    rows = _summary(out)
    assert rows["truth.csv"]["status"] == rows["auto.csv"]["status"] == "ok"
    assert truth_events == json.loads((out / "truth.json").read_text())["events"]
    auto = json.loads((out / "auto.json").read_text())
    assert auto["settings"]["calibration_chosen"].startswith("auto: ")
    assert _diagnosed_events(tmp_path, library / "auto.csv", "auto") == auto["events"]
    assert "calibration_chosen" not in json.loads((out / "truth.json").read_text())["settings"]


def test_the_summary_scores_logs_with_a_truth_file_by_the_evaluation_rules(batch_out):
    _, out = batch_out
    rows = _summary(out)
    truth, auto = rows["truth.csv"], rows["auto.csv"]
    events = json.loads((out / "truth.json").read_text())["events"]
    assert int(truth["events"]) == len(events) >= 1
    assert (truth["incidents"], truth["detected"]) == ("1", "1")
    # Rule 7: every event starting outside the incident window and the calibration is a false alarm;
    # the loss starts at 700 s and its window lasts to the log's end, so none can be one here.
    assert truth["false_alarms"] == "0" and float(truth["monitored_h"]) > 0
    assert truth["calibration"] == "0:600 (truth)" and auto["calibration"].endswith("(auto)")
    assert auto["incidents"] == auto["detected"] == auto["false_alarms"] == ""
    assert float(truth["runtime_s"]) > 0


def test_a_failing_log_is_reported_and_the_others_go_on(batch_out):
    code, out = batch_out
    rows = _summary(out)
    assert code == 1  # some log failed
    assert set(rows) == {"truth.csv", "auto.csv", "broken.csv", "badtruth.csv"}
    assert rows["broken.csv"]["status"] == rows["badtruth.csv"]["status"] == "failed"
    assert "broken.csv" in rows["broken.csv"]["error"]
    assert "badtruth.truth.json" in rows["badtruth.csv"]["error"] and "JSON" in rows["badtruth.csv"]["error"]
    assert not (out / "broken.json").exists() and not (out / "badtruth.json").exists()
    assert rows["broken.csv"]["json"] == ""


def test_batch_runs_on_the_cluster_whose_scheduler_address_it_is_given(library, truth_events, tmp_path):
    from dask.distributed import LocalCluster

    one = tmp_path / "one"
    one.mkdir()
    shutil.copy(library / "truth.csv", one / "truth.csv")
    shutil.copy(library / "truth.truth.json", one / "truth.truth.json")
    out = tmp_path / "out"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        args = ["batch", str(one), "--out", str(out), "--scheduler", cluster.scheduler_address, "--quiet"]
        assert main([*args, *SETTINGS]) == 0
    assert _summary(out)["truth.csv"]["status"] == "ok"
    assert json.loads((out / "truth.json").read_text())["events"] == truth_events  # one/truth.csv: a copy


def test_an_unreachable_scheduler_and_an_empty_folder_are_plain_errors(tmp_path, capsys):
    assert main(["batch", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "no log files" in capsys.readouterr().err
    (tmp_path / "a.csv").write_text("x\n", encoding="utf-8")
    nowhere = ["--scheduler", "tcp://127.0.0.1:9"]
    assert main(["batch", str(tmp_path), "--out", str(tmp_path / "o"), *nowhere]) == 2
    assert "cannot reach" in capsys.readouterr().err

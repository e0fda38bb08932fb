"""`drilldiag diagnose`: docs/contracts.md §3 JSON, the human table, and plain errors with exit status 2."""

import json

import numpy as np

from drilldiag.cli import main
from drilldiag.logs import write_log
from drilldiag.pipeline.stored import SUFFIX, load_samples


def test_diagnose_writes_the_design_json_and_a_table(tmp_path, loss_log, capsys):
    log_path = write_log(loss_log, tmp_path / "loss.csv")
    out = tmp_path / "events.json"
    code = main(
        [
            "diagnose",
            str(log_path),
            "--calibration",
            "0:600",
            "--window-localization",
            "200",
            "--json",
            str(out),
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "lost circulation" in printed and "L/min" in printed
    payload = json.loads(out.read_text())
    assert set(payload) >= {"events", "settings", "thresholds"}
    (event,) = [e for e in payload["events"] if e["type"] == "lost_circulation"]
    assert set(event) >= {"type", "position", "start_s", "end_s", "magnitude", "magnitude_unit"}
    assert payload["settings"]["calibration"] == [0.0, 600.0]
    assert payload["settings"]["window_localization"] == 200
    assert payload["thresholds"]["det_t"] > 0
    # The per-sample results beside it, and nothing else left behind (the run's working folder is gone).
    samples = load_samples(tmp_path / f"events{SUFFIX}")
    np.testing.assert_allclose(samples["time_s"], loss_log.time_s, rtol=0, atol=1e-9)  # through the CSV
    assert samples["alarm"].any()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["events.json", f"events{SUFFIX}", "loss.csv"]


def test_bad_interval_and_short_calibration_are_plain_errors(tmp_path, loss_log, capsys):
    log_path = write_log(loss_log, tmp_path / "loss.csv")
    assert main(["diagnose", str(log_path), "--calibration", "0-600"]) == 2
    assert "START:END" in capsys.readouterr().err
    assert main(["diagnose", str(log_path), "--calibration", "0:60"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "Traceback" not in err and "loss.csv" in err
    assert main(["diagnose", str(tmp_path / "missing.csv"), "--calibration", "0:600"]) == 2


def test_diagnose_db_records_once_and_other_settings_inherit_the_review(tmp_path, loss_log, capsys):
    log_path = write_log(loss_log, tmp_path / "loss.csv")
    db = f"sqlite:///{tmp_path / 'reviews.sqlite'}"
    args = ["diagnose", str(log_path), "--calibration", "0:600", "--window-localization", "200", "--db", db]

    def listed() -> list[dict]:
        capsys.readouterr()
        assert main(["review", "list", "--db", db, "--json"]) == 0
        return json.loads(capsys.readouterr().out)

    assert main(args) == 0 and main(args) == 0
    first = listed()
    assert first and {e["log"] for e in first} == {"loss.csv"}
    loss = next(e for e in first if e["type"] == "lost_circulation")
    assert main(["review", "label", str(loss["id"]), "confirmed", "--by", "ana", "--db", db]) == 0
    assert main([*args[:-2], "--window-detection", "250", "--db", db]) == 0
    again = [e for e in listed() if e["id"] not in {f["id"] for f in first}]
    inherited = [e for e in again if e["type"] == "lost_circulation" and e["start_s"] <= loss["end_s"]]
    assert inherited and all(
        e["label"] == "confirmed" and e["inherited"] and e["by"] == "ana" for e in inherited
    )

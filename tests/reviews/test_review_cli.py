"""`drilldiag review list/label` on a temporary SQLite file, and two writers at once from two real
processes (SQLite WAL, busy timeout, BEGIN IMMEDIATE, retries)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

from drilldiag.cli import main
from drilldiag.pipeline.results import Event
from drilldiag.reviews import DiagnosisRecord, ReviewStore

JSON_KEYS = {
    "id",
    "log",
    "type",
    "position",
    "start_s",
    "end_s",
    "magnitude",
    "magnitude_unit",
    "label",
    "note",
}


def _record(**settings) -> DiagnosisRecord:
    return DiagnosisRecord(
        "well_7.csv",
        "f" * 64,
        1800.0,
        "loop",
        "<bundled loop.toml>",
        settings or {"window_detection": 200},
        (0.0, 600.0),
        (Event("lost_circulation", 1, 1207.3, 1499.1, 296.0, "lpm"),),
    )


def test_review_list_and_label_round_trip(tmp_path, capsys):
    db = f"sqlite:///{tmp_path / 'reviews.sqlite'}"
    ReviewStore(db).record(_record())
    assert main(["review", "list", "--db", db, "--json"]) == 0
    (listed,) = json.loads(capsys.readouterr().out)
    assert JSON_KEYS | {"inherited", "by", "at"} <= set(listed)
    assert (listed["log"], listed["type"], listed["position"], listed["start_s"], listed["label"]) == (
        "well_7.csv",
        "lost_circulation",
        1,
        1207.3,
        None,
    )
    assert (
        main(
            [
                "review",
                "label",
                str(listed["id"]),
                "false_alarm",
                "--note",
                "trip tank",
                "--by",
                "ana",
                "--db",
                db,
            ]
        )
        == 0
    )
    assert "false_alarm by ana" in capsys.readouterr().out
    assert main(["review", "list", "--db", db, "--json"]) == 0
    (labelled,) = json.loads(capsys.readouterr().out)
    assert (labelled["label"], labelled["note"], labelled["by"], labelled["inherited"]) == (
        "false_alarm",
        "trip tank",
        "ana",
        False,
    )
    assert labelled["at"].startswith("20")
    assert main(["review", "list", "--db", db]) == 0
    table = capsys.readouterr().out
    assert (
        "lost circulation" in table and "false_alarm" in table and "trip tank" in table and "0:20:07" in table
    )


def test_an_unknown_id_is_an_error_naming_it(tmp_path, capsys):
    db = str(tmp_path / "reviews.sqlite")  # a plain path is a SQLite file
    assert main(["review", "label", "4711", "confirmed", "--db", db]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "4711" in err and "Traceback" not in err


def test_the_default_database_is_in_the_user_data_folder(capsys):
    # tests/conftest.py points XDG_DATA_HOME at a temporary folder for the whole run.
    store = ReviewStore()
    assert store.url.endswith("/drilldiag/reviews.sqlite")
    assert main(["review", "list", "--json"]) == 0
    json.loads(capsys.readouterr().out)


WRITER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from drilldiag.pipeline.results import Event
    from drilldiag.reviews import DiagnosisRecord, ReviewStore

    url, name, go, runs = sys.argv[1], sys.argv[2], Path(sys.argv[3]), int(sys.argv[4])
    store = ReviewStore(url)
    store.events()  # schema ready before the race starts
    while not go.exists():
        time.sleep(0.01)
    for i in range(runs):
        events = tuple(Event("washout", 2, 100.0 * k, 100.0 * k + 50, 40.0, "lpm") for k in range(5))
        record = DiagnosisRecord(name, name * 8, 3600.0, "loop", "w", {"run": i}, (0.0, 600.0), events)
        run = store.record(record)
        store.label(store.events(run)[0].id, "confirmed", note=f"{name} {i}", by=name)
    """
)


def test_two_writers_at_once_both_succeed(tmp_path):
    db = f"sqlite:///{tmp_path / 'shared.sqlite'}"
    go = tmp_path / "go"
    runs = 25
    writers = [
        subprocess.Popen(
            [sys.executable, "-c", WRITER, db, name, str(go), str(runs)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for name in ("cli", "app")
    ]
    go.touch()
    for writer in writers:
        _, err = writer.communicate(timeout=300)
        assert writer.returncode == 0, err
    events = ReviewStore(db).events()
    assert len(events) == 2 * runs * 5
    labelled = [e for e in events if e.label is not None]
    assert len(labelled) == 2 * runs and {e.by for e in labelled} == {"cli", "app"}
    assert {e.note for e in labelled} == {f"{n} {i}" for n in ("cli", "app") for i in range(runs)}

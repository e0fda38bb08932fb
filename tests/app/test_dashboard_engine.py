"""The engine seam: bundled cases, uploads, the disk cache per (log, interval, settings), session isolation
(the tuning read-outs are checked on the real core in test_readouts_derived.py)."""

from __future__ import annotations

import dataclasses
import json
import multiprocessing
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
import pytest
from app_fakes import FakeCore, synthetic_frame
from drilldiag_app.engine import ORPHAN_SAMPLES_AGE_S, Engine
from drilldiag_app.urlstate import ViewState, parse_query
from drilldiag_app.views.review.navigation import NO_ZOOM, event_window, range_from_relayout
from drilldiag_app.views.schematic.state import schematic_state
from drilldiag_app.views.settings.parsing import parse_settings

from drilldiag.errors import ConfigError, DrilldiagError, LogError
from drilldiag.pipeline.results import Event
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.pipeline.stored import SAMPLE_FIELDS, SUFFIX


@pytest.fixture
def engine(sample_dir, tmp_path, fake_core):
    return Engine(sample_dir, tmp_path / "cache", core=fake_core)


def test_cases_come_from_the_index_with_their_story(engine):
    (case,) = engine.cases()
    assert case.name == "loss_demo" and "120 L/min" in case.story
    interval = engine.default_interval("loss_demo")
    assert (interval.start_s, interval.end_s) == (0.0, 600.0) and not interval.automatic
    with pytest.raises(LogError, match="no bundled log named 'nope'"):
        engine.log("nope")


def test_a_diagnosis_is_computed_once_per_log_interval_and_settings(engine, fake_core, tmp_path, sample_dir):
    s = DiagnoserSettings()
    key = engine.run("loss_demo", (0.0, 600.0), s)
    assert engine.run("loss_demo", (0.0, 600.0), s) == key and fake_core.diagnoses == 1
    # A second server process (another worker) finds it in the shared disk cache.
    other = Engine(sample_dir, tmp_path / "cache", core=FakeCore())
    assert other.result(key).diagnosis.events == engine.result(key).diagnosis.events
    changed = engine.run("loss_demo", (0.0, 600.0), dataclasses.replace(s, window_detection=100))
    assert changed != key and fake_core.diagnoses == 2
    assert engine.run("loss_demo", (0.0, 500.0), s) not in (key, changed)


def test_a_cached_diagnosis_reads_its_per_sample_results_from_disk(engine, tmp_path, sample_dir):
    key = engine.run("loss_demo", (0.0, 600.0), DiagnoserSettings())
    made = engine.result(key).diagnosis
    read = Engine(sample_dir, tmp_path / "cache", core=FakeCore()).result(key).diagnosis
    assert read.events == made.events and read.thresholds == made.thresholds
    for name in SAMPLE_FIELDS:
        a, b = getattr(made, name), getattr(read, name)
        if name in ("estimates", "statistics"):
            pd.testing.assert_frame_equal(a, b)
        else:
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    samples = tmp_path / "cache" / "samples" / f"{key}{SUFFIX}"
    samples.unlink()
    with pytest.raises(DrilldiagError, match=f"{samples}: per-sample results file not found"):
        Engine(sample_dir, tmp_path / "cache", core=FakeCore()).result(key)


def test_the_results_file_of_a_run_the_cache_dropped_is_removed_once_old(engine, tmp_path, sample_dir):
    key = engine.run("loss_demo", (0.0, 600.0), DiagnoserSettings())
    kept = tmp_path / "cache" / "samples" / f"{key}{SUFFIX}"
    orphan = kept.with_name(f"{'0' * len(key)}{SUFFIX}")  # a run the cache has evicted
    young = kept.with_name(f"{'1' * len(key)}{SUFFIX}")  # a run between its file and its cache entry
    orphan.write_bytes(b"x")
    young.write_bytes(b"x")
    old = time.time() - 2 * ORPHAN_SAMPLES_AGE_S
    os.utime(orphan, (old, old))
    os.utime(kept, (old, old))
    assert engine.remove_orphan_samples() == [orphan]
    assert kept.exists() and young.exists() and not orphan.exists()
    other = Engine(sample_dir, tmp_path / "cache", core=FakeCore())  # reads the run from disk
    assert other.result(key).diagnosis.events == engine.result(key).diagnosis.events


def test_two_sessions_on_different_logs_get_their_own_results(engine):
    data = synthetic_frame(1800.0, seed=7).to_csv(index=False).encode()
    upload_id, _ = engine.add_upload("mine.csv", data)
    a = engine.run("loss_demo", (0.0, 600.0), DiagnoserSettings())
    b = engine.run(upload_id, (0.0, 600.0), DiagnoserSettings())
    assert a != b
    assert len(engine.result(a).diagnosis.time_s) == 24000 and len(engine.result(b).diagnosis.time_s) == 18000
    assert engine.result(b).log_id == upload_id and engine.label(upload_id) == "Uploaded: mine.csv"


def test_bad_uploads_and_intervals_raise_plain_errors(engine):
    with pytest.raises(LogError, match=r"bad\.csv: required column 'time_s' is missing"):
        engine.add_upload("bad.csv", b"a,b\n1,2\n")
    with pytest.raises(DrilldiagError, match=r"calibration interval 600\.0:100\.0 s is empty"):
        engine.run("loss_demo", (600.0, 100.0), DiagnoserSettings())
    with pytest.raises(DrilldiagError, match="run it again"):
        engine.result("no-such-key")


def test_settings_from_the_page_name_the_wrong_field():
    s = parse_settings(150, "400", "1e-6", "0.0001", "gaussian", "paper")
    assert (s.window_localization, s.p_fa_detection, s.detector) == (400, 1e-6, "gaussian")
    with pytest.raises(ConfigError, match="P_FA,D must be a number, got 'abc'"):
        parse_settings(150, 400, "abc", "1e-4", "t", "likelihood")
    with pytest.raises(ConfigError, match="Window N_D must be a whole number"):
        parse_settings(150.5, 400, "1e-6", "1e-4", "t", "likelihood")
    with pytest.raises(ConfigError, match="p_fa_localization"):
        parse_settings(150, 400, "1e-6", "2", "t", "likelihood")


def test_the_query_string_round_trips_and_ignores_garbage():
    view = ViewState("loss_demo", (0.0, 600.0), {**DiagnoserSettings().to_dict(), "window_detection": 99})
    back = parse_query(view.to_query())
    assert back.log == "loss_demo" and back.calibration_s == (0.0, 600.0)
    assert back.settings["window_detection"] == 99 and back.settings["p_fa_detection"] == 1e-6
    assert parse_query("?log=x&cal=oops&nd=many").settings is None
    assert parse_query("") == ViewState()


def test_zoom_events_are_told_from_autosize():
    assert range_from_relayout({"autosize": True}) is NO_ZOOM
    assert range_from_relayout(None) is NO_ZOOM
    assert range_from_relayout({"xaxis2.range[0]": 1.0, "xaxis2.range[1]": 2.0}) == (60.0, 120.0)
    assert range_from_relayout({"xaxis.autorange": True}) is None
    assert range_from_relayout({"yaxis.range[0]": 1.0, "yaxis.range[1]": 2.0}) is NO_ZOOM


def test_an_event_is_shown_with_context_inside_the_log():
    e = Event("washout", 3, 1000.0, 1030.0, 50.0, "lpm")
    assert event_window(e, (0.0, 2400.0)) == (940.0, 1090.0)
    assert event_window(e, (990.0, 1050.0)) == (990.0, 1050.0)


def test_schematic_state_follows_events_and_is_normal_outside(engine):
    d = engine.result(engine.run("loss_demo", (0.0, 600.0), DiagnoserSettings())).diagnosis
    e = d.events[0]
    inside = schematic_state(d, (e.start_s + e.end_s) / 2)
    assert (inside.kind, inside.position, inside.magnitude) == (e.type, e.position, e.magnitude)
    assert schematic_state(d, 100.0).kind is None


def test_warming_diagnoses_each_bundled_case_once(engine, fake_core):
    assert engine.warm() == []
    assert fake_core.diagnoses == 1
    engine.run("loss_demo", (0.0, 600.0), DiagnoserSettings())
    assert fake_core.diagnoses == 1, "the demo's first click finds the warmed result"


def test_app_command_arguments():
    import argparse

    from drilldiag.commands import app as command

    parser = argparse.ArgumentParser()
    command.add_arguments(parser)
    args = parser.parse_args(["--port", "8123", "--no-warm", "--sample-dir", "x"])
    assert (args.host, args.port, args.no_warm, str(args.sample_dir), args.debug) == (
        "127.0.0.1",
        8123,
        True,
        "x",
        False,
    )


def test_an_upload_opens_with_the_automatic_interval_and_says_so(engine):
    """No truth file: the core's rule (the first 10 minutes of steady circulation; the synthetic log pumps
    steadily from its first row, so after the 30 s settling and 30 s re-referencing), never a silent
    first quarter; a log too short to calibrate gets no interval and the reason."""
    upload_id, _ = engine.add_upload("mine.csv", synthetic_frame(1800.0, seed=7).to_csv(index=False).encode())
    interval = engine.default_interval(upload_id)
    assert (interval.start_s, interval.end_s) == pytest.approx((60.0, 660.0)) and interval.automatic
    assert interval.describe().startswith(
        "Calibration interval 60-660 s: the first 600 s of steady circulation"
    )
    short_id, _ = engine.add_upload("short.csv", synthetic_frame(150.0, seed=8).to_csv(index=False).encode())
    none = engine.default_interval(short_id)
    assert none.start_s is None and none.end_s is None
    assert none.describe().startswith("No calibration interval chosen: ") and "long enough" in none.source


def test_callbacks_asking_for_a_new_run_at_once_load_it_once(engine, sample_dir, tmp_path, fake_core):
    """A new run's table and its plots ask for it at the same moment: one unpickling of the diagnosis
    (seconds for a day's log), the other waits for it and gets the same object."""
    key = engine.run("loss_demo", (0.0, 600.0), DiagnoserSettings())
    fresh = Engine(sample_dir, tmp_path / "cache", core=fake_core)  # another process: empty memory
    loads = []
    real_get = fresh.cache.get

    def slow_get(name, *args, **kwargs):
        if name == f"run:{key}":
            loads.append(name)
            time.sleep(0.2)
        return real_get(name, *args, **kwargs)

    fresh.cache.get = slow_get
    with ThreadPoolExecutor(max_workers=3) as pool:
        results = list(pool.map(lambda _: fresh.result(key), range(3)))
    assert len(loads) == 1
    assert results[0] is results[1] is results[2]


def _read_in_fork(engine: Engine, done) -> None:
    done.put(len(engine.log("loss_demo")))


@pytest.mark.skipif(not hasattr(os, "fork"), reason="background jobs are forked only where fork exists")
def test_a_background_job_forked_while_a_log_is_being_read_reads_it_too(engine, fake_core):
    """Dash runs a background diagnosis in a fork of the server. When the fork happens while another
    server thread holds the lock of the item it reads (the overview strip reading the log with a newly
    chosen well), the job must not wait for ever on a lock that no thread of its own will release."""
    reading, release = threading.Event(), threading.Event()
    real_read = fake_core.read_log

    def held_read(*args, **kwargs):
        if threading.current_thread().name == "overview":
            reading.set()
            release.wait()
        return real_read(*args, **kwargs)

    fake_core.read_log = held_read
    holder = threading.Thread(target=engine.log, args=("loss_demo",), name="overview")
    holder.start()
    assert reading.wait(10)
    fork = multiprocessing.get_context("fork")
    done = fork.Queue()
    job = fork.Process(target=_read_in_fork, args=(engine, done))
    job.start()
    job.join(60)  # a hang guard, not a timing check: the job reads 2400 rows
    release.set()
    holder.join()
    if job.is_alive():
        job.kill()
    assert job.exitcode == 0, "the forked job waited on the lock its parent's thread held"
    assert done.get(timeout=10) == len(engine.log("loss_demo"))


def test_truth_incidents_are_the_truth_files_drawable_ones(engine, sample_dir):
    assert [i["type"] for i in engine.truth_incidents("loss_demo")] == ["lost_circulation"]
    truth = sample_dir / "loss_demo.truth.json"
    kept = truth.read_text()
    try:
        drawable = {"type": "gas_influx", "start_s": 10, "end_s": 20}
        truth.write_text(json.dumps({"incidents": [{"type": "washout"}, 3, drawable]}))
        assert [i["type"] for i in engine.truth_incidents("loss_demo")] == ["gas_influx"]
        truth.write_text("not json")
        assert engine.truth_incidents("loss_demo") == []
    finally:
        truth.write_text(kept)

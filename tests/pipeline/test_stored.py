"""Per-sample results on disk (drilldiag.pipeline.stored): a run that keeps them in an Arrow IPC file
gives the in-memory run's diagnosis bit for bit; the file round-trips through save/load_diagnosis and
plain pyarrow; a missing or damaged file is an error naming it."""

import json
from dataclasses import replace

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest
from model2 import Noise, Operation, simulate_model2

from drilldiag.errors import DrilldiagError
from drilldiag.friction_laws import physics_friction_model
from drilldiag.hydraulics.model import nominal_theta
from drilldiag.pipeline.diagnoser import Diagnoser
from drilldiag.pipeline.serialize import load_diagnosis, save_diagnosis
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.pipeline.stored import (
    SAMPLE_FIELDS,
    SUFFIX,
    ColumnFile,
    Scratch,
    attached,
    detached,
    load_samples,
    save_samples,
)

SETTINGS = DiagnoserSettings(window_localization=200)


def _loss(t: float) -> float:
    return 0.0 if t < 700.0 else min(1.0, (t - 700.0) / 20.0) * 150.0


@pytest.fixture(scope="module")
def runs(well, tmp_path_factory):
    """One log with a loss, diagnosed in memory in one chunk and on disk in chunks of 300 rows."""
    op = Operation(pump_lpm=lambda t: 1200.0, choke_setpoint_bar=lambda t: 15.0, loss_lpm=_loss)
    log = simulate_model2(
        well, physics_friction_model(well), nominal_theta(well), op, 820.0, noise=Noise(0.03, 3.0), seed=1
    )
    diagnoser = Diagnoser(well, SETTINGS)
    calibration = diagnoser.calibrate(log, (0.0, 600.0))
    in_memory = Diagnoser(well, SETTINGS, chunk_rows=len(log)).run(log, calibration)
    folder = tmp_path_factory.mktemp("samples")
    path = folder / f"run{SUFFIX}"
    on_disk = Diagnoser(well, SETTINGS, chunk_rows=300).run(log, calibration, samples_file=path)
    return in_memory, on_disk, path


def assert_same(a, b):
    """Every per-sample array equal, NaN for NaN, with its dtype; every other field equal."""
    for name in SAMPLE_FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, pd.DataFrame):
            assert list(x.columns) == list(y.columns), name
            for c in x.columns:
                u, v = x[c].to_numpy(), y[c].to_numpy()
                assert u.dtype == v.dtype and np.array_equal(u, v, equal_nan=u.dtype.kind == "f"), (name, c)
        elif isinstance(x, pd.Categorical):
            assert list(x.categories) == list(y.categories) and np.array_equal(x.codes, y.codes), name
        else:
            assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name
    for name in ("events", "thresholds", "settings", "notes", "warnings", "sensor_faults"):
        assert getattr(a, name) == getattr(b, name), name


def test_a_run_on_disk_equals_the_run_in_memory(runs):
    in_memory, on_disk, path = runs
    assert any(e.type == "lost_circulation" for e in in_memory.events) and in_memory.alarm.any()
    assert_same(on_disk, in_memory)
    # Its arrays are the file's, memory-mapped; the run's working folder is gone.
    assert not on_disk.estimates["theta_d"].to_numpy().flags.writeable
    assert [p.name for p in path.parent.iterdir()] == [path.name]
    assert_same(attached(detached(on_disk), path), in_memory)


def test_a_diagnosis_round_trips_through_its_files(runs, tmp_path):
    in_memory, _, _ = runs
    table, meta = save_diagnosis(in_memory, tmp_path / "run")
    assert (table.name, meta.name) == (f"run{SUFFIX}", "run.json")
    assert_same(load_diagnosis(tmp_path / "run"), in_memory)
    # Any Arrow reader reads the columns (booleans as 0/1, names as codes over the metadata's names).
    read = pa.ipc.open_file(str(table)).read_all()
    assert np.array_equal(
        read["estimates/theta_d"].to_numpy(), in_memory.estimates["theta_d"], equal_nan=True
    )
    assert np.array_equal(read["alarm"].to_numpy().astype(bool), in_memory.alarm)
    names = json.loads(read.schema.metadata[b"drilldiag"])["rig_state"]
    assert list(np.asarray(names)[read["rig_state"].to_numpy()]) == list(in_memory.rig_state)


def test_a_diagnosis_saved_as_parquet_by_an_older_drilldiag_still_loads(runs, tmp_path):
    in_memory, _, _ = runs
    save_diagnosis(in_memory, tmp_path / "run")
    d = in_memory
    # The per-sample Parquet table as save_diagnosis wrote it up to this version.
    pd.concat(
        [
            pd.DataFrame({"time_s": d.time_s}),
            d.estimates.drop(columns=["time_s"], errors="ignore"),
            d.statistics,
            pd.DataFrame(
                {
                    "alarm": d.alarm,
                    "isolated_type": d.isolated_type.astype(str),
                    "position": d.position,
                    "monitoring": d.monitoring,
                    "rig_state": d.rig_state.astype(str),
                }
            ),
        ],
        axis=1,
    ).to_parquet(tmp_path / "run.parquet", index=False)
    (tmp_path / f"run{SUFFIX}").unlink()
    assert_same(load_diagnosis(tmp_path / "run"), in_memory)


def test_a_missing_or_damaged_results_file_is_named(runs, tmp_path):
    in_memory, _, _ = runs
    path = save_samples(in_memory, tmp_path / f"run{SUFFIX}")
    data = path.read_bytes()
    with pytest.raises(
        DrilldiagError, match=f"{tmp_path / 'gone'}{SUFFIX}: per-sample results file not found"
    ):
        load_samples(tmp_path / f"gone{SUFFIX}")
    for broken in (data[: len(data) // 2], data[:-100], b"", b"not arrow at all"):
        path.write_bytes(broken)
        with pytest.raises(DrilldiagError, match=f"{path}: not a .*per-sample results file"):
            load_samples(path)
    save_samples(in_memory, tmp_path / "run")  # a diagnosis's json without its samples file
    path.unlink()
    with pytest.raises(DrilldiagError, match=f"{path}: per-sample results file not found"):
        attached(detached(in_memory), path)


def test_a_results_file_replaced_while_mapped_leaves_the_reader_its_rows(runs, tmp_path):
    in_memory, _, _ = runs
    path = save_samples(in_memory, tmp_path / f"run{SUFFIX}")
    before = load_samples(path)
    save_samples(replace(in_memory, time_s=in_memory.time_s + 1.0), path)
    assert np.array_equal(before["time_s"], in_memory.time_s)  # the old file, still mapped
    assert np.array_equal(load_samples(path)["time_s"], in_memory.time_s + 1.0)
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no part file left


def test_a_column_file_holds_rows_of_several_values_booleans_and_no_rows(tmp_path):
    layout = {"g": (np.dtype(float), ()), "uni": (np.dtype(float), (3,)), "ok": (np.dtype(bool), ())}
    layout |= {"start": (np.dtype(np.int32), ()), "code": (np.dtype(np.int8), ())}
    file = ColumnFile.create(tmp_path / "a.arrow", 5, layout, {"note": "x"})
    rng = np.random.default_rng(0)
    values = {"g": rng.normal(size=5), "uni": rng.normal(size=(5, 3)), "ok": rng.normal(size=5) > 0}
    values |= {"start": np.arange(5, dtype=np.int32) - 1, "code": np.array([0, 3, -1, 2, 1], np.int8)}
    values["g"][2] = np.nan
    for name, v in values.items():
        file.columns[name][1:] = v[1:]  # in place, in two pieces, as chunks write them
        file.columns[name][:1] = v[:1]
    file.release()
    again = ColumnFile.open(tmp_path / "a.arrow")
    assert again.meta["note"] == "x"
    for name, v in values.items():
        got = again.columns[name]
        assert got.dtype == v.dtype and got.shape == v.shape and np.array_equal(got, v, equal_nan=True), name
    empty = ColumnFile.open(ColumnFile.create(tmp_path / "b.arrow", 0, layout).path)
    assert {name: c.shape for name, c in empty.columns.items()} == {
        n: (0, 3) if n == "uni" else (0,) for n in layout
    }


def test_scratch_is_in_memory_without_a_folder_and_removed_with_one(tmp_path):
    layout = {"g": (np.dtype(float), (2,))}
    in_memory = Scratch().arrays("x", 4, layout)["g"]
    assert in_memory.shape == (4, 2) and in_memory.base is None  # its own memory, no file
    scratch = Scratch(tmp_path)
    g = scratch.arrays("x", 4, layout)["g"]
    g[...] = 1.5
    scratch.release()
    assert g.sum() == 12.0 and len(list(tmp_path.iterdir())) == 1
    scratch.close()
    assert list(tmp_path.iterdir()) == []

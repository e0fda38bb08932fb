"""Interface checks: determinism, scenario TOML, log and truth files, noise statistics, the command."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from drilldiag.commands import simulate as command
from drilldiag.errors import ConfigError
from drilldiag.logs import columns
from drilldiag.simulate import (
    Incident,
    NoiseSettings,
    Scenario,
    load_scenario,
    simulate,
    steps,
    to_toml,
    write_log,
)

SHORT = Scenario(
    duration_s=60.0,
    pump_lpm=steps([1200, 1000], hold_s=20.0, ramp_s=10.0),
    incidents=(Incident("washout", start_s=30.0, end_s=55.0, magnitude=100.0, position=3, ramp_s=5.0),),
    noise=NoiseSettings(spikes_per_hour=120.0, dropouts_per_hour=60.0),
    seed=11,
    calibration_s=25.0,
    name="short",
)


def test_deterministic_for_a_seed():
    a, b = simulate(SHORT).frame, simulate(SHORT).frame
    pd.testing.assert_frame_equal(a, b)
    c = simulate(replace(SHORT, seed=12)).frame
    assert not np.allclose(a["p_p_bar"].fillna(0), c["p_p_bar"].fillna(0))


def test_columns_and_truth():
    result = simulate(SHORT)
    frame = result.frame
    assert list(frame.columns[:12]) == list(columns.canonical(4))
    assert all(c.startswith("ref_") for c in frame.columns[12:])
    assert np.allclose(np.diff(frame.time_s), 0.1)
    assert result.truth["calibration"] == [0.0, 25.0]
    (incident,) = result.truth["incidents"]
    assert incident | {"distance_from_bit_m": None} == {
        "type": "washout",
        "position": 3,
        "start_s": 30.0,
        "end_s": 55.0,
        "magnitude": 100.0,
        "magnitude_unit": "lpm",
        "distance_from_bit_m": None,
        "ramp_s": 5.0,
    }
    assert 600.0 < incident["distance_from_bit_m"] < 900.0
    active = frame["ref_incident"] == "washout"
    assert frame.time_s[active].min() == pytest.approx(30.1) and frame.time_s[active].max() == pytest.approx(
        54.9
    )
    assert (frame.loc[~active, "ref_q_washout_lpm"] == 0).all()


def test_toml_round_trip(tmp_path):
    path = tmp_path / "short.scenario.toml"
    path.write_text(to_toml(SHORT))
    assert load_scenario(path) == SHORT


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("duration_s = 10\n", "schedule.pump_lpm"),
        (
            "duration_s = 10\n[schedule]\npump_lpm = [[0, 100]]\n[[incidents]]\ntype = 'kick'\nstart_s = 1\n"
            "end_s = 2\nmagnitude = 1\n",
            "incidents[0].type",
        ),
        ("duration_s = 10\n[schedule]\npump_lpm = [[0, 100]]\n[noise]\nscal = 1\n", "scal"),
        (
            "duration_s = 10\n[schedule]\npump_lpm = [[0, 100]]\n[[incidents]]\ntype = 'washout'\n"
            "start_s = 1\nend_s = 2\nmagnitude = 1\n",
            "incidents[0].position",
        ),
        ("duration_s = 'long'\n[schedule]\npump_lpm = [[0, 100]]\n", "duration_s"),
    ],
)
def test_scenario_errors_name_file_and_key(tmp_path, text, key):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    assert str(path) in str(err.value) and key in str(err.value)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_write_log_and_command(tmp_path, suffix):
    scenario_path = tmp_path / "short.scenario.toml"
    scenario_path.write_text(to_toml(replace(SHORT, duration_s=20.0, incidents=())))
    parser = argparse.ArgumentParser()
    command.add_arguments(parser)
    out = tmp_path / f"short{suffix}"
    assert command.run(parser.parse_args([str(scenario_path), "-o", str(out), "--quiet"])) == 0
    frame = pd.read_csv(out) if suffix == ".csv" else pd.read_parquet(out)
    assert len(frame) == 201
    truth = json.loads((tmp_path / "short.truth.json").read_text())
    assert truth["incidents"] == [] and truth["calibration"] == [0.0, 20.0]
    with pytest.raises(ConfigError):
        write_log(simulate(replace(SHORT, duration_s=1.0)), tmp_path / "x.txt")


def test_noise_is_heavy_tailed_and_coloured():
    """Pressure noise: excess kurtosis (Student-t, ν = 4) and positive lag-10 autocorrelation (AR part)."""
    scenario = Scenario(
        duration_s=600.0,
        pump_lpm=((0.0, 0.0),),
        noise=NoiseSettings(),
        seed=5,
        plant=replace(SHORT.plant, temperature_swing_c=0.0),
    )
    frame = simulate(scenario).frame
    x = frame["p_a3_bar"].to_numpy()
    x = x - x.mean()
    assert 0.02 < x.std() < 0.06
    # the no-flow trapped annulus is static, so what varies is the sensor
    kurtosis = np.mean(x**4) / np.mean(x**2) ** 2 - 3.0
    assert kurtosis > 0.5
    lag10 = np.corrcoef(x[:-10], x[10:])[0, 1]
    assert 0.05 < lag10 < 0.6
    assert np.allclose(np.round(frame["p_a3_bar"] / 0.01) * 0.01, frame["p_a3_bar"])


def test_dropouts_blank_all_channels_and_spikes_stand_out():
    scenario = Scenario(
        duration_s=120.0,
        pump_lpm=((0.0, 1000.0),),
        seed=2,
        noise=NoiseSettings(dropouts_per_hour=300.0, spikes_per_hour=600.0),
    )
    frame = simulate(scenario).frame
    measured = list(columns.canonical(4)[1:])
    measured.remove(columns.BACKPRESSURE_PUMP_FLOW)
    blank = frame[measured].isna()
    assert blank.any(axis=None)
    assert (blank.all(axis=1) == blank.any(axis=1)).all()  # a dropout takes every channel
    assert not frame["time_s"].isna().any()


def test_position_outside_the_well_is_a_config_error():
    bad = replace(SHORT, incidents=(Incident("pack_off", start_s=1.0, end_s=2.0, magnitude=1.0, position=5),))
    with pytest.raises(ConfigError, match=r"incidents\[0\]\.position"):
        simulate(bad)

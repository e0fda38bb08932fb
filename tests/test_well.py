"""Well configuration: the bundled flow loop is sound, and each broken file names file, key and value."""

from __future__ import annotations

import dataclasses
import itertools
import math
import tomllib
from importlib import resources
from pathlib import Path

import pytest

from drilldiag.errors import ConfigError, DrilldiagError
from drilldiag.well import load_well

BUNDLED = tomllib.loads((resources.files("drilldiag") / "data" / "flow_loop.toml").read_text())
#: Every number in a well file carries its unit in its key; these are the suffixes in use.
UNIT_SUFFIXES = ("_m", "_m2", "_kg_m3", "_pa_s", "_bar", "_pct", "_lpm_per_sqrt_bar", "_kg_m4")
DIMENSIONLESS = {"discharge_coefficient"}


def _toml(value: object) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def _write(tmp_path: Path, raw: dict) -> Path:
    lines = [f"{k} = {_toml(v)}" for k, v in raw.items() if not isinstance(v, dict)]
    for table, entries in raw.items():
        if isinstance(entries, dict):
            lines += [f"[{table}]", *(f"{k} = {_toml(v)}" for k, v in entries.items())]
    path = tmp_path / "well.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _edited(**changes: object) -> dict:
    raw = {k: dict(v) if isinstance(v, dict) else v for k, v in BUNDLED.items()}
    for dotted, value in changes.items():
        table, key = dotted.split("__")
        if value is None:
            del raw[table][key]
        else:
            raw[table][key] = value
    return raw


def test_bundled_flow_loop_is_sound():
    well = load_well()
    assert well.n_annulus == 4
    for conduit in (well.drillstring, well.annulus):
        assert conduit.length_m > 0 and conduit.area_m2 > 0 and conduit.volume_m3 > 0
        assert conduit.bulk_modulus_bar > 0
    assert math.isclose(well.drillstring.volume_m3, 1400 * math.pi / 4 * 0.124**2, rel_tol=1e-12)
    positions = well.annulus_sensor_positions_m
    assert all(b > a for a, b in itertools.pairwise(positions))
    assert positions[-1] < well.annulus.length_m
    g = well.choke.coefficient_lpm_per_sqrt_bar
    assert all(b >= a for a, b in itertools.pairwise(g))
    assert well.choke.opening_pct[0] == 0 and well.choke.opening_pct[-1] == 100
    assert well.inertia_kg_m4 > 0


def test_round_trip_through_the_test_writer(tmp_path):
    path = _write(tmp_path, BUNDLED)
    assert load_well(path) == dataclasses.replace(load_well(), source=str(path))


def test_every_number_states_its_unit():
    for table, entries in BUNDLED.items():
        if not isinstance(entries, dict):
            continue
        for key, value in entries.items():
            if isinstance(value, int | float | list):
                assert key in DIMENSIONLESS or key.endswith(UNIT_SUFFIXES), f"[{table}] {key} has no unit"


def test_hydrostatic_terms_follow_heights():
    well = load_well()
    rho_g = 998.0 * 9.80665 / 1e5
    assert well.G_d_bar == pytest.approx(rho_g * 3.0)  # pump at 0 m, bit at -3 m
    assert well.G_a_bar == pytest.approx(rho_g * (1.0 - -3.0))
    assert sum(well.G_ai_bar) == pytest.approx(well.G_a_bar)  # p_a1 - p_c, summed over segments


@pytest.mark.parametrize(
    ("changes", "fragments"),
    [
        ({"drillstring__length_m": 0.0}, ["'drillstring.length_m'", "positive", "0.0"]),
        ({"annulus__length_m": -5.0}, ["'annulus.length_m'", "positive", "-5.0"]),
        ({"drillstring__inner_diameter_m": -0.1}, ["'drillstring.inner_diameter_m'", "-0.1"]),
        ({"annulus__bulk_modulus_bar": 0}, ["'annulus.bulk_modulus_bar'", "positive"]),
        ({"fluid__density_kg_m3": "heavy"}, ["'fluid.density_kg_m3'", "finite number", "'heavy'"]),
        ({"fluid__viscosity_pa_s": None}, ["missing key 'fluid.viscosity_pa_s'"]),
        ({"annulus__inner_diameter_m": 0.2}, ["'annulus.inner_diameter_m' (0.2)", "outer_diameter_m"]),
        (
            {"annulus_sensors__positions_m": [2.0, 600.0, 350.0, 900.0]},
            ["positions_m", "increase", "600.0, 350.0"],
        ),
        ({"annulus_sensors__positions_m": [2.0, 350.0, 350.0, 900.0]}, ["positions_m", "increase"]),
        ({"annulus_sensors__positions_m": [2.0, 350.0, 600.0, 1500.0]}, ["1500.0", "choke", "1400.0"]),
        ({"annulus_sensors__heights_m": [0.0, 0.0]}, ["heights_m' has 2 values", "positions_m' has 4"]),
        (
            {
                "choke__opening_pct": [0.0, 50.0, 40.0, 100.0],
                "choke__coefficient_lpm_per_sqrt_bar": [0, 1, 2, 3],
            },
            ["'choke.opening_pct'", "strictly increase", "50.0, 40.0"],
        ),
        (
            {"choke__opening_pct": [0.0, 50.0, 120.0], "choke__coefficient_lpm_per_sqrt_bar": [0, 1, 2]},
            ["0-100", "120.0"],
        ),
        (
            {"choke__opening_pct": [0.0, 50.0, 100.0], "choke__coefficient_lpm_per_sqrt_bar": [0, 500, 400]},
            ["coefficient_lpm_per_sqrt_bar", "monotone", "500.0, 400.0"],
        ),
        ({"choke__coefficient_lpm_per_sqrt_bar": [0.0, 1.0]}, ["same length", "14 and 2"]),
        ({"choke__opening_pct": [float("nan")] * 14}, ["'choke.opening_pct'", "nan"]),
    ],
)
def test_broken_well_files_name_file_key_and_value(tmp_path, changes, fragments):
    path = _write(tmp_path, _edited(**changes))
    with pytest.raises(ConfigError) as info:
        load_well(path)
    message = str(info.value)
    assert str(path) in message
    for fragment in fragments:
        assert fragment in message, message


def test_unreadable_and_invalid_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read well file"):
        load_well(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("[fluid\n")
    with pytest.raises(ConfigError, match=r"bad\.toml: not valid TOML"):
        load_well(tmp_path / "bad.toml")
    assert issubclass(ConfigError, DrilldiagError)


@pytest.mark.parametrize(
    ("key", "value", "shown"),
    [
        ("drillstring.inner_diameter_m", 124.0, "0.02-1 m"),  # in mm
        ("annulus.outer_diameter_m", 155.0, "0.02-1 m"),
        ("drillstring.length_m", 45_932.0, "10-20000 m"),  # 14 000 m in ft
        ("fluid.density_kg_m3", 1.2, "500-2500 kg/m³"),  # in g/cm³
        ("bit.discharge_coefficient", 95.0, "0.5-1 for"),  # in percent
    ],
)
def test_a_well_in_the_wrong_units_is_called_implausible(tmp_path, key, value, shown):
    """A value no well has is a unit slip: the error says the well is implausible and names the key."""
    path = _write(tmp_path, _edited(**{key.replace(".", "__"): value}))
    message = rf"well\.toml: the well is implausible: key '{key}' = {value:g} lies outside "
    with pytest.raises(ConfigError, match=message):
        load_well(path)
    with pytest.raises(ConfigError, match=shown):
        load_well(path)

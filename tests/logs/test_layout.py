"""Sensor layouts read from a log's channels: which friction parts are identified, and the reader's rules
(p_d and the annulus pressures optional; the annulus columns exactly the well's sensors)."""

from __future__ import annotations

from pathlib import Path

import pytest

import drilldiag
from drilldiag.errors import LogError
from drilldiag.logs import columns
from drilldiag.logs.layout import SensorLayout, keep_first_sensors, layout_of
from drilldiag.logs.reader import read_log
from drilldiag.well import load_well

ALL = [*columns.canonical(4)]
FLOW_LOOP = Path(drilldiag.__file__).parent / "data" / "flow_loop.toml"


@pytest.mark.parametrize(
    ("drop", "name", "groups", "channels", "positions"),
    [
        ([], "full", ((0,), (1,), (2,)), ("theta_d", "theta_b", "theta_a", "dq_hat"), True),
        (["p_d_bar"], "no_bit_pressure", ((0, 1), (2,)), ("theta_db", "theta_a", "dq_hat"), True),
        (
            ["p_d_bar", "p_a2_bar", "p_a3_bar", "p_a4_bar"],
            "pwd",
            ((0, 1), (2,)),
            ("theta_db", "theta_a", "dq_hat"),
            False,
        ),
        (
            ["p_d_bar", "p_a1_bar", "p_a2_bar", "p_a3_bar", "p_a4_bar"],
            "surface",
            ((0, 1, 2),),
            ("theta_dba", "dq_hat"),
            False,
        ),
        (
            ["p_a1_bar", "p_a2_bar", "p_a3_bar", "p_a4_bar"],
            "bit_pressure_only",
            ((0,), (1, 2)),
            ("theta_d", "theta_ba", "dq_hat"),
            False,
        ),
    ],
)
def test_layout_is_a_function_of_the_channels(drop, name, groups, channels, positions):
    layout = layout_of([c for c in ALL if c not in drop], 4 - sum(c.startswith("p_a") for c in drop))
    assert layout.name == name
    assert layout.friction_groups == groups
    assert layout.detection_channels == channels
    assert layout.flow_channel == len(channels) - 1
    assert layout.has_positions is positions
    # Without segments the localization stage reads the annulus-side friction channel alone.
    assert layout.localization_channels == (
        tuple(f"theta_a{i}" for i in range(1, 5)) if positions else (channels[-2],)
    )


def test_a_log_without_bit_pressure_is_read(tmp_log, log_frame):
    frame = log_frame(50).drop(columns=[columns.BIT_PRESSURE])
    log = read_log(tmp_log(frame))
    assert log.layout == SensorLayout(bit_pressure=False, n_annulus=4)
    assert columns.BIT_PRESSURE not in log.frame


def test_a_surface_log_is_read_with_a_well_without_annulus_sensors(tmp_path, tmp_log, log_frame):
    well_file = tmp_path / "rig.toml"
    text = FLOW_LOOP.read_text()
    text = text.replace("positions_m = [2.0, 350.0, 600.0, 900.0]", "positions_m = []")
    text = text.replace("heights_m = [-3.0, -1.5, 0.5, -0.5]", "heights_m = []")
    well_file.write_text(text)
    well = load_well(well_file)
    assert well.n_annulus == 0 and well.segment_bounds_m == ()
    # G_a runs from the bit to the choke when there is no annulus sensor.
    assert well.G_a_bar == pytest.approx(well.hydrostatic_bar(well.height_choke_m, well.height_bit_m))
    frame = log_frame(50, n_annulus=0).drop(columns=[columns.BIT_PRESSURE])
    log = read_log(tmp_log(frame), well=well)
    assert log.layout.name == "surface"


def test_annulus_columns_that_disagree_with_the_well_name_both(tmp_log, log_frame):
    well = keep_first_sensors(load_well(), 1)
    with pytest.raises(LogError) as err:
        read_log(tmp_log(log_frame(50)), well=well)
    message = str(err.value)
    assert "p_a1_bar, p_a2_bar, p_a3_bar, p_a4_bar" in message
    assert "has 1 annulus sensors (p_a1_bar)" in message and "annulus_sensors" in message


def test_annulus_columns_with_a_well_without_sensors_say_none(tmp_log, log_frame):
    well = keep_first_sensors(load_well(), 0)
    with pytest.raises(LogError, match=r"none \(annulus_sensors is empty\)"):
        read_log(tmp_log(log_frame(50, n_annulus=1)), well=well)


def test_a_log_without_annulus_columns_for_a_well_with_sensors_is_refused(tmp_log, log_frame):
    frame = log_frame(50).drop(columns=list(columns.annulus_pressures(4)))
    with pytest.raises(LogError, match=r"0 annulus pressure column\(s\) \(none\) but .* 4 annulus"):
        read_log(tmp_log(frame))


def test_the_required_columns_no_longer_include_bit_pressure(tmp_log, log_frame):
    frame = log_frame(50).drop(columns=[columns.CHOKE_FLOW])
    with pytest.raises(LogError, match=r"missing required column\(s\) q_c_lpm;"):
        read_log(tmp_log(frame))
    assert columns.BIT_PRESSURE not in columns.REQUIRED


def test_a_log_reduces_to_a_smaller_layout_only(tmp_log, log_frame):
    log = read_log(tmp_log(log_frame(50)))
    pwd = log.reduced(SensorLayout(bit_pressure=False, n_annulus=1))
    assert pwd.layout.name == "pwd"
    assert [c for c in pwd.frame.columns if c.startswith("p_")] == ["p_p_bar", "p_c_bar", "p_a1_bar"]
    with pytest.raises(ValueError, match="cannot reduce"):
        pwd.reduced(SensorLayout(bit_pressure=True, n_annulus=1))

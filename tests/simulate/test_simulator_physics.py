"""Physics checks of the flow-loop simulator: steady profile against a hand calculation, mass balance,
incident directions, convergence when the internal step is halved."""

from __future__ import annotations

import math
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest

from drilldiag.simulate import Incident, NoiseSettings, PlantSettings, Scenario, simulate
from drilldiag.simulate.friction import churchill_friction_factor
from drilldiag.well import GRAVITY_M_S2, load_well

WELL = load_well()
#: Clean plant: no noise, no pump ripple, no temperature drift, so steady states are exact.
CLEAN = PlantSettings(pump_pulsation_fraction=0.0, temperature_swing_c=0.0)
#: No noise and no quantisation: the log carries the plant's values.
EXACT = NoiseSettings(
    scale=0.0, pressure_resolution_bar=0.0, flow_resolution_lpm=0.0, choke_opening_resolution_pct=0.0
)
PRESSURES = ["p_p_bar", "p_d_bar", "p_a1_bar", "p_a2_bar", "p_a3_bar", "p_a4_bar", "p_c_bar"]


def clean(duration_s: float, pump: float = 1300.0, incidents=(), setpoint: float = 15.0, **plant) -> Scenario:
    return Scenario(
        duration_s=duration_s,
        pump_lpm=((0.0, pump),),
        choke_setpoint_bar=((0.0, setpoint),),
        incidents=tuple(incidents),
        noise=EXACT,
        plant=replace(CLEAN, **plant),
    )


def mean(frame, columns, t0, t1):
    rows = (frame.time_s >= t0) & (frame.time_s < t1)
    return frame.loc[rows, columns].mean()


def hand_friction_bar(q_lpm, length, diameter, area, roughness):
    """Darcy–Weisbach over a whole conduit length with the Churchill factor, by hand (SI)."""
    rho, mu = WELL.fluid_density_kg_m3, WELL.fluid_viscosity_pa_s
    v = q_lpm / 60000.0 / area
    f = float(churchill_friction_factor(np.array([rho * v * diameter / mu]), roughness / diameter)[0])
    return f * length / diameter * rho * v * v / 2.0 / 1e5


@pytest.mark.parametrize("q", [300.0, 900.0, 1500.0])
def test_steady_profile_matches_hand_calculation(q):
    """Each sensor's steady pressure = p_c + friction between it and the choke + hydrostatics (+ bit)."""
    frame = simulate(clean(40.0, pump=q)).frame
    got = mean(frame, PRESSURES, 20.0, 40.0)
    rho, g = WELL.fluid_density_kg_m3, GRAVITY_M_S2
    ds, an = WELL.drillstring, WELL.annulus
    p_c = 15.0
    expected = {"p_c_bar": p_c}
    heights = WELL.annulus_sensor_heights_m
    for i, (s, h) in enumerate(zip(WELL.annulus_sensor_positions_m, heights, strict=True), start=1):
        friction = hand_friction_bar(q, an.length_m - s, an.hydraulic_diameter_m, an.area_m2, an.roughness_m)
        expected[f"p_a{i}_bar"] = p_c + friction + rho * g * (WELL.height_choke_m - h) / 1e5
    # bit: from annulus at the bit (s = 0), through the orifice, up the drillstring to the pump
    p_annulus_bit = (
        p_c
        + hand_friction_bar(q, an.length_m, an.hydraulic_diameter_m, an.area_m2, an.roughness_m)
        + rho * g * (WELL.height_choke_m - WELL.height_bit_m) / 1e5
    )
    q_si = q / 60000.0
    bit = rho * q_si**2 / (2 * WELL.bit.discharge_coefficient**2 * WELL.bit.nozzle_area_m2**2) / 1e5
    bit += hand_friction_bar(
        q, CLEAN.bit_inertia_length_m, ds.hydraulic_diameter_m, ds.area_m2, ds.roughness_m
    )
    expected["p_d_bar"] = p_annulus_bit + bit
    expected["p_p_bar"] = (
        expected["p_d_bar"]
        + hand_friction_bar(q, ds.length_m, ds.hydraulic_diameter_m, ds.area_m2, ds.roughness_m)
        - rho * g * (WELL.height_pump_m - WELL.height_bit_m) / 1e5
    )
    for name, value in expected.items():
        # 2 mbar: the choke's √ smoothing near zero (ε = 0.05 bar) shifts p_c by < 1e-4 bar; the rest is
        # the averaged pump-free steady state, so agreement is to rounding.
        assert got[name] == pytest.approx(value, abs=0.002), name


def test_friction_is_not_exactly_quadratic():
    """Reynolds-dependent friction: loss/q² falls with flow (the model mismatch the issue asks for)."""
    low = hand_friction_bar(300.0, 1400.0, 0.124, math.pi / 4 * 0.124**2, 4.5e-5) / 300.0**2
    high = hand_friction_bar(1500.0, 1400.0, 0.124, math.pi / 4 * 0.124**2, 4.5e-5) / 1500.0**2
    assert low / high > 1.1


@pytest.mark.parametrize("position", [1, 4])
def test_mass_balance_loss(position):
    """In steady state q_c − q_p = −q_loss (incompressible steady flow, one sink)."""
    loss = Incident(
        "lost_circulation", start_s=20.0, end_s=200.0, magnitude=400.0, position=position, ramp_s=5.0
    )
    frame = simulate(clean(140.0, incidents=[loss])).frame
    after = mean(frame, ["q_c_lpm", "q_p_lpm", "ref_q_loss_lpm"], 110.0, 140.0)
    assert after["ref_q_loss_lpm"] == pytest.approx(400.0, rel=1e-3)
    assert after["q_c_lpm"] - after["q_p_lpm"] == pytest.approx(-400.0, abs=0.5)


def change(incident, duration=150.0, before=(10.0, 20.0), after=(120.0, 150.0)):
    frame = simulate(clean(duration, incidents=[incident])).frame
    return mean(frame, [*PRESSURES, "q_c_lpm"], *after) - mean(frame, [*PRESSURES, "q_c_lpm"], *before), frame


def test_washout_lowers_pump_pressure_and_friction_below_the_leak():
    delta, frame = change(
        Incident("washout", start_s=25.0, end_s=400.0, magnitude=200.0, position=3, ramp_s=5.0)
    )
    assert mean(frame, ["ref_q_washout_lpm"], 120, 150).iloc[0] == pytest.approx(200.0, rel=0.01)
    assert delta["p_p_bar"] < -1.0
    # friction of segments 1 and 2 (below the leak at 750 m) falls; segment 4 (above it) does not change
    seg = lambda d, a, b: d[a] - d[b]  # noqa: E731
    assert seg(delta, "p_a1_bar", "p_a2_bar") < -0.01
    assert seg(delta, "p_a2_bar", "p_a3_bar") < -0.01
    assert abs(seg(delta, "p_a4_bar", "p_c_bar")) < 0.005
    assert delta["p_d_bar"] - delta["p_a1_bar"] < -1.0  # less flow through the bit
    assert abs(delta["q_c_lpm"]) < 0.5


def test_packoff_raises_only_pressures_upstream():
    delta, _ = change(Incident("pack_off", start_s=25.0, end_s=400.0, magnitude=3.0, position=2, ramp_s=5.0))
    for name in ["p_p_bar", "p_d_bar", "p_a1_bar", "p_a2_bar"]:
        assert delta[name] == pytest.approx(3.0, abs=0.05), name
    for name in ["p_a3_bar", "p_a4_bar", "p_c_bar"]:
        assert abs(delta[name]) < 0.02, name


def test_plugging_raises_only_pump_and_bit_pressure():
    delta, _ = change(Incident("bit_plugging", start_s=25.0, end_s=400.0, magnitude=0.3, ramp_s=5.0))
    # orifice: Δp_bit scales with 1/(1 − f)², so a 30 % plug roughly doubles the bit drop
    assert delta["p_d_bar"] > 5.0 and delta["p_p_bar"] == pytest.approx(delta["p_d_bar"], abs=0.02)
    for name in ["p_a1_bar", "p_a2_bar", "p_a3_bar", "p_a4_bar", "p_c_bar"]:
        assert abs(delta[name]) < 0.02, name


def test_gas_influx_raises_outflow_then_leaves_through_the_choke():
    gas = Incident("gas_influx", start_s=20.0, end_s=140.0, magnitude=150.0, ramp_s=5.0)
    frame = simulate(clean(900.0, incidents=[gas])).frame
    during = mean(frame, ["q_c_lpm", "q_p_lpm", "ref_gas_volume_l"], 100.0, 140.0)
    assert during["q_c_lpm"] - during["q_p_lpm"] > 50.0
    assert during["ref_gas_volume_l"] > 50.0
    # gas injected 700 m from the choke moves at ~1.4 m/s (C₀ v), so it starts leaving ~8 min later; the
    # 100 m cells still spread the slug, so most (not all) of it is out 12.5 min after injection stops
    assert frame["ref_gas_volume_l"].iloc[-1] < 0.2 * during["ref_gas_volume_l"]


def test_converges_when_the_internal_step_is_halved():
    """Transient with ramps, a set-point move and a loss: the sampled log at the default step 0.025 s, and
    at half of it, approach the log at a quarter step, the error halving with the step (first order)."""
    scenario = Scenario(
        duration_s=120.0,
        pump_lpm=((0.0, 1300.0), (30.0, 1300.0), (50.0, 800.0)),
        choke_setpoint_bar=((0.0, 15.0), (60.0, 15.0), (70.0, 18.0)),
        incidents=(
            Incident("lost_circulation", start_s=80.0, end_s=200.0, magnitude=300.0, position=2, ramp_s=5.0),
        ),
        noise=EXACT,
        plant=replace(CLEAN, temperature_swing_c=2.0),
    )

    def error(step_s, reference, names):
        frame = simulate(replace(scenario, plant=replace(scenario.plant, step_s=step_s))).frame
        return np.abs(frame[names].to_numpy() - reference[names].to_numpy())

    reference = simulate(replace(scenario, plant=replace(scenario.plant, step_s=0.00625))).frame
    coarse, fine = error(0.025, reference, PRESSURES), error(0.0125, reference, PRESSURES)
    assert coarse.max() < 0.05  # bar, on transients of several bar; sensor noise is 0.03 bar
    assert fine.max() < 0.6 * coarse.max()
    flows = ["q_c_lpm", "ref_q_bit_lpm"]
    assert error(0.0125, reference, flows).max() < 5.0  # L/min, during 25 L/min/s ramps
    # With the pump's stroke ripple (3.75 Hz at 1300 L/min) the phase error of the resolved ripple dominates
    # the largest difference, but the mean difference stays far below the sensor noise.
    rippled = replace(scenario, plant=replace(scenario.plant, pump_pulsation_fraction=0.02))
    reference = simulate(replace(rippled, plant=replace(rippled.plant, step_s=0.00625))).frame
    default = simulate(rippled).frame
    assert np.abs(default[PRESSURES].to_numpy() - reference[PRESSURES].to_numpy()).mean() < 0.02


def test_a_sensor_inside_a_faces_pack_off_does_not_see_another_pack_off(tmp_path):
    """p_a3 at 680 m lies inside the annulus face 600-700 m, whose pack-off (at its mid, 650 m) it
    reads as upstream (segment 2, 350-680 m); a pack-off elsewhere (150 m, segment 1) must leave p_a3
    where it is. The sensor
    model had subtracted the pack-off *in force* for any pack-off placed in the sensor's face, so during
    the second incident p_a3 fell by its 3 bar (segment 3 rose, segment 4 fell: a wrong position)."""
    text = (resources.files("drilldiag.data") / "flow_loop.toml").read_text(encoding="utf-8")
    text = text.replace(
        "positions_m = [2.0, 350.0, 600.0, 900.0]", "positions_m = [2.0, 350.0, 680.0, 900.0]"
    )
    path = tmp_path / "sensor_in_a_face.well.toml"
    path.write_text(text, encoding="utf-8")
    well = load_well(path)
    elsewhere = Incident(
        "pack_off", start_s=25.0, end_s=90.0, magnitude=3.0, position=1, ramp_s=5.0, distance_m=150.0
    )
    in_face = Incident(
        "pack_off", start_s=95.0, end_s=99.0, magnitude=3.0, position=2, ramp_s=1.0, distance_m=650.0
    )
    frame = simulate(clean(100.0, incidents=[elsewhere, in_face]), well).frame
    delta = mean(frame, PRESSURES, 60.0, 90.0) - mean(frame, PRESSURES, 10.0, 20.0)
    assert delta["p_a1_bar"] > 2.5  # the pack-off below p_a2 (2.8 bar here: the choke loop's answer)
    # Every segment above the pack-off keeps its pressure drop (the whole annulus above it moves with
    # the choke loop's answer, 0.05 bar here, alike).
    for upper, lower in [("p_a2_bar", "p_a3_bar"), ("p_a3_bar", "p_a4_bar"), ("p_a4_bar", "p_c_bar")]:
        assert abs(delta[upper] - delta[lower]) < 0.01, (upper, lower)

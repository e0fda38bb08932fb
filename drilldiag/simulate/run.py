"""simulate(): scenario in, log frame (docs/contracts.md §1 columns plus ``ref_`` truth) and truth out."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from drilldiag.errors import ConfigError
from drilldiag.logs import columns
from drilldiag.simulate.friction import pipe_friction_bar, water_viscosity_pa_s
from drilldiag.simulate.grid import annulus_height_m
from drilldiag.simulate.incidents import PlacedIncident, place
from drilldiag.simulate.plant import Inputs, Plant, Record
from drilldiag.simulate.scenario import NoiseSettings, Scenario
from drilldiag.simulate.sensors import additive_error, coloured, quantise, spikes_and_dropouts, student_t
from drilldiag.well import GRAVITY_M_S2, PA_PER_BAR, WellConfig, load_well


@dataclass(frozen=True)
class SimulationResult:
    """``frame``: the log; ``truth``: the docs/contracts.md §2 dict; ``scenario``: what produced them."""

    frame: pd.DataFrame
    truth: dict
    scenario: Scenario


def simulate(scenario: Scenario, well: WellConfig | None = None, progress: bool = False) -> SimulationResult:
    """Run the flow-loop plant through a scenario; deterministic for a given ``scenario.seed``."""
    well = well or load_well()
    s = scenario.plant
    placed = tuple(_place(inc, well, i, scenario) for i, inc in enumerate(scenario.incidents))
    plant = Plant(well, s, placed)
    n = round(scenario.duration_s / s.sample_period_s) + 1
    t = np.arange(n) * s.sample_period_s
    sub = round(s.sample_period_s / s.step_s)
    t_step = np.arange(n * sub) * (s.sample_period_s / sub)
    streams = iter(np.random.default_rng(np.random.SeedSequence(scenario.seed)).spawn(16))

    pump_mean = _interp(t_step, scenario.pump_lpm)
    pump_true = pump_mean * (1.0 + s.pump_pulsation_fraction * _triplex_pulsation(t_step, pump_mean, s))
    phase = next(streams).uniform(0, 2 * np.pi)
    temperature = s.temperature_c + s.temperature_swing_c * np.sin(
        2 * np.pi * t / s.temperature_period_s + phase
    )
    viscosity = (
        well.fluid_viscosity_pa_s * water_viscosity_pa_s(temperature) / water_viscosity_pa_s(s.temperature_c)
    )
    levels = np.array([[inc.level(tk) for inc in scenario.incidents] for tk in t]).reshape(n, -1)
    noise = scenario.noise
    pressure_errors = {
        name: additive_error(
            next(streams),
            n,
            noise.pressure_white_bar,
            noise.pressure_coloured_bar,
            noise.pressure_offset_bar,
            noise,
            s.sample_period_s,
        )
        for name in columns.pressures(well.n_annulus)
    }
    # Pump flow from the stroke counter: the mean displacement rate (no ripple) with a fixed volumetric
    # efficiency error and a little jitter.
    pump_rng = next(streams)
    efficiency = 1.0 + noise.scale * noise.pump_efficiency_error * pump_rng.standard_normal()
    pump_reading = (
        pump_mean[::sub]
        * efficiency
        * (1.0 + noise.scale * noise.pump_white_fraction * student_t(pump_rng, n, noise.tail_dof))
    )
    setpoint = _interp(t, scenario.choke_setpoint_bar)
    inputs = Inputs(
        pump_true,
        float(pump_mean[0]),
        quantise(pump_reading, noise.flow_resolution_lpm),
        setpoint,
        viscosity,
        levels,
        pressure_errors[columns.CHOKE_PRESSURE],
    )

    bar = _progress_bar(n, scenario.name) if progress else None
    record = plant.run(
        inputs, noise.pressure_resolution_bar, progress=(lambda k: bar.update(k - bar.n)) if bar else None
    )
    if bar:
        bar.close()

    true_pressure = sensor_pressures(plant, record, viscosity)
    data = {name: value + pressure_errors[name] for name, value in true_pressure.items()}
    # Coriolis meter, volumetric output (mass flow / measured density = mixture volume flow).
    flow_rng = next(streams)
    q_c = record.choke_flow_lpm
    flow_sigma = noise.scale * (noise.flow_white_fraction * np.abs(q_c) + noise.flow_floor_lpm)
    flow_colour = noise.scale * noise.flow_coloured_fraction * np.abs(q_c)
    data[columns.CHOKE_FLOW] = (
        q_c
        + noise.scale * noise.flow_offset_lpm * flow_rng.standard_normal()
        + flow_sigma * student_t(flow_rng, n, noise.tail_dof)
        + flow_colour * coloured(flow_rng, n, noise.correlation_time_s / s.sample_period_s)
    )
    data[columns.PUMP_FLOW] = pump_reading
    data[columns.CHOKE_OPENING] = (
        record.choke_opening_pct
        + noise.scale * noise.choke_opening_white_pct * student_t(next(streams), n, noise.tail_dof)
    )
    sigma = {name: noise.pressure_white_bar for name in true_pressure}
    sigma.update(
        {
            columns.CHOKE_FLOW: float(np.mean(flow_sigma)) or 1.0,
            columns.PUMP_FLOW: noise.pump_white_fraction * float(np.mean(pump_reading)) or 1.0,
            columns.CHOKE_OPENING: noise.choke_opening_white_pct,
        }
    )
    spikes_and_dropouts(next(streams), data, sigma, noise, s.sample_period_s)
    frame = _frame(t, data, record, inputs, temperature, scenario, well, noise)
    return SimulationResult(frame, truth(scenario, placed), scenario)


def _place(incident, well, index, scenario) -> PlacedIncident:
    try:
        return place(incident, well, Plant(well, scenario.plant, ()).grid, index)
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("<scenario>", scenario.name)) from None


def _interp(t: np.ndarray, points: tuple[tuple[float, float], ...]) -> np.ndarray:
    times, values = zip(*points, strict=True)
    return np.interp(t, times, values)


def _triplex_pulsation(t: np.ndarray, flow: np.ndarray, s) -> np.ndarray:
    """Flow ripple of a single-acting triplex pump, scaled to unit peak-to-peak: the sum of three
    half-wave rectified piston velocities 120° apart, relative to its mean 3/π."""
    strokes_per_s = flow / s.pump_displacement_l_per_stroke / 60.0
    angle = 2 * np.pi * np.cumsum(strokes_per_s) * (t[1] - t[0] if len(t) > 1 else 0.0)
    shape = sum(np.maximum(np.sin(angle - 2 * np.pi * k / 3), 0.0) for k in range(3)) * np.pi / 3 - 1.0
    return shape / (np.pi / 3 - np.pi / 3 * np.sqrt(3) / 2)


def sensor_pressures(plant: Plant, record: Record, viscosity: np.ndarray) -> dict[str, np.ndarray]:
    """True pressures at every sensor: pump, bit, choke nodes directly; annulus sensors between nodes
    from the upstream node less the share of the face's friction, the pack-off if it lies before the
    sensor, and the hydrostatic difference to the sensor's height."""
    g, well = plant.grid, plant.well
    p, q = record.p_bar, record.q_lpm
    out = {
        columns.PUMP_PRESSURE: p[:, g.drill_node(0)],
        columns.BIT_PRESSURE: p[:, g.drill_node(g.cells)],
        columns.CHOKE_PRESSURE: p[:, g.choke_node],
    }
    spacing = g.annulus_spacing_m
    for i, s in enumerate(well.annulus_sensor_positions_m, start=1):
        k = min(int(s // spacing), g.cells - 1)
        frac = (s - k * spacing) / spacing
        face = g.annulus_face(k)
        alpha = 0.5 * (record.gas_fraction[:, k] + record.gas_fraction[:, k + 1])
        rho = plant.rho * (1.0 - alpha)
        friction = pipe_friction_bar(
            q[:, face],
            spacing * frac,
            g.face_diameter_m[face],
            g.face_area_m2[face],
            g.face_roughness_m[face],
            rho,
            viscosity,
        )
        rise = annulus_height_m(well, s) - g.node_height_m[g.annulus_node(k)]
        value = p[:, g.annulus_node(k)] - friction - rho * GRAVITY_M_S2 * rise / PA_PER_BAR
        if any(placed.annulus_face == face and s > placed.distance_m for placed in plant.incidents):
            value = value - record.packoff_coefficient[face] * q[:, face] * np.abs(q[:, face])
        out[columns.annulus_pressure(i)] = value
    return out


def _frame(
    t,
    data,
    record: Record,
    inputs: Inputs,
    temperature,
    scenario: Scenario,
    well: WellConfig,
    noise: NoiseSettings,
) -> pd.DataFrame:
    pr = noise.pressure_resolution_bar
    frame = {columns.TIME: np.round(t, 3)}
    frame[columns.PUMP_FLOW] = quantise(data[columns.PUMP_FLOW], noise.flow_resolution_lpm)
    frame[columns.BACKPRESSURE_PUMP_FLOW] = np.zeros(len(t))
    frame[columns.CHOKE_OPENING] = quantise(
        np.clip(data[columns.CHOKE_OPENING], 0, 100), noise.choke_opening_resolution_pct
    )
    for name in columns.pressures(well.n_annulus):
        frame[name] = quantise(data[name], pr)
    frame[columns.CHOKE_FLOW] = quantise(data[columns.CHOKE_FLOW], noise.flow_resolution_lpm)
    ordered = {name: frame[name] for name in columns.canonical(well.n_annulus)}
    active = [""] * len(t)
    for j, inc in enumerate(scenario.incidents):
        for k in np.flatnonzero(inputs.levels[:, j] > 0):
            active[k] = inc.type if not active[k] else f"{active[k]}+{inc.type}"
    ordered.update(
        {
            "ref_q_pump_true_lpm": np.round(record.pump_lpm, 2),
            "ref_q_bit_lpm": np.round(record.q_lpm[:, scenario.plant.cells], 2),
            "ref_q_c_true_lpm": np.round(record.choke_flow_lpm, 2),
            "ref_q_loss_lpm": np.round(record.loss_lpm, 2),
            "ref_q_washout_lpm": np.round(record.washout_lpm, 2),
            "ref_q_gas_in_lpm": np.round(record.gas_in_lpm, 2),
            "ref_gas_volume_l": np.round(record.gas_volume_l, 2),
            "ref_bit_area_fraction": np.round(record.bit_plugged_fraction, 4),
            "ref_packoff_dp_bar": np.round(record.packoff_dp_bar, 3),
            "ref_p_c_setpoint_bar": np.round(inputs.setpoint_bar, 3),
            "ref_temperature_c": np.round(temperature, 3),
            "ref_incident": np.array(active, dtype=object),
        }
    )
    return pd.DataFrame(ordered)


def truth(scenario: Scenario, placed: tuple[PlacedIncident, ...]) -> dict:
    """The docs/contracts.md §2 truth dict, plus the distance from the bit of each incident."""
    return {
        "calibration": [0.0, float(min(scenario.calibration_s, scenario.duration_s))],
        "incidents": [
            {
                "type": p.incident.type,
                "position": p.position,
                "start_s": float(p.incident.start_s),
                "end_s": float(p.incident.end_s),
                "magnitude": float(p.incident.magnitude),
                "magnitude_unit": p.incident.magnitude_unit,
                "distance_from_bit_m": p.distance_m,
                "ramp_s": float(p.incident.ramp_s),
            }
            for p in placed
        ],
        "scenario": scenario.name,
        "seed": scenario.seed,
    }


def write_log(result: SimulationResult, path: str | Path) -> Path:
    """Write the log as CSV or Parquet (by suffix) and NAME.truth.json beside it; returns the log path."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise ConfigError(f"{path}: log file must end in .csv or .parquet, got '{path.suffix}'")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".csv":
        result.frame.to_csv(path, index=False, float_format="%.6g")
    else:
        result.frame.to_parquet(path, index=False, compression="zstd")
    truth_path = path.with_name(path.name[: -len(path.suffix)] + ".truth.json")
    truth_path.write_text(json.dumps(result.truth, indent=2) + "\n", encoding="utf-8")
    return path


def _progress_bar(total: int, name: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=f"simulating {name}", unit="sample", leave=False)

"""Scenario: what the simulated rig does (pump schedule, choke set-points), which incidents happen, how
noisy the sensors are, and the seed. Frozen dataclasses, built in code or read from TOML.

TOML layout (every table optional except ``[schedule]``)::

    name = "washout"
    duration_s = 1500.0
    seed = 7
    calibration_s = 600.0            # incident-free start, written to the truth file

    [schedule]
    pump_lpm = [[0, 1300], [900, 1300], [960, 1000]]   # (time_s, flow) breakpoints, linear ramps
    choke_setpoint_bar = [[0, 15]]                      # (time_s, bar) breakpoints

    [[incidents]]
    type = "washout"                 # lost_circulation | washout | gas_influx | bit_plugging | pack_off
    position = 3                     # annulus segment 1..N (omit for bit_plugging)
    distance_m = 750.0               # optional: distance from the bit, else the middle of the segment
    start_s = 700.0
    end_s = 1400.0
    ramp_s = 60.0
    magnitude = 150.0                # L/min, plugged area fraction, or bar (pack-off)

    [noise]
    scale = 1.0                      # multiplies every noise and offset magnitude; 0 gives clean data
    dropouts_per_hour = 0.0
    spikes_per_hour = 0.0

    [plant]                          # simulator-only numbers, documented in docs/simulator.md
    cells = 14
    step_s = 0.025
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from drilldiag.errors import ConfigError
from drilldiag.tomlfile import read_toml
from drilldiag.vocabulary import INCIDENT_TYPES, MAGNITUDE_UNITS


@dataclass(frozen=True)
class Incident:
    """One incident, active on [start_s, end_s]: linear ramp up over ``ramp_s`` after the start, full
    magnitude, linear ramp down over ``ramp_s`` before the end.

    ``magnitude`` means, by type: lost circulation — flow to the formation sink (L/min);
    washout — leak flow drillstring → annulus at the operating point when it starts (L/min; the orifice
    area is fixed from it, so the leak then follows the pressure difference); gas influx — gas volume rate
    at the injection point's pressure when it starts (L/min, a fixed mass rate); bit plugging — plugged
    fraction of the nozzle area (0-0.95); pack-off — pressure drop over the restriction at the flow when
    it starts (bar; a fixed orifice, so it then scales with q²).
    ``position`` is the annulus segment 1..N (None for bit plugging); ``distance_m`` (distance from the
    bit) overrides the default, the middle of the segment (for gas influx: the annulus midpoint).
    """

    type: str
    start_s: float
    end_s: float
    magnitude: float
    position: int | None = None
    ramp_s: float = 30.0
    distance_m: float | None = None

    def level(self, t: float) -> float:
        """Fraction 0..1 of full magnitude at time t."""
        if t <= self.start_s or t >= self.end_s:
            return 0.0
        ramp = max(self.ramp_s, 1e-9)
        return min(1.0, (t - self.start_s) / ramp, (self.end_s - t) / ramp)

    @property
    def magnitude_unit(self) -> str:
        return MAGNITUDE_UNITS[self.type]


@dataclass(frozen=True)
class NoiseSettings:
    """Sensor noise (docs/simulator.md, "Sensors"). ``scale`` multiplies all magnitudes (0: clean)."""

    scale: float = 1.0
    pressure_white_bar: float = 0.03
    pressure_coloured_bar: float = 0.015
    pressure_offset_bar: float = 0.02
    pressure_resolution_bar: float = 0.01
    flow_white_fraction: float = 0.003
    flow_coloured_fraction: float = 0.001
    flow_floor_lpm: float = 0.5
    flow_offset_lpm: float = 1.0
    flow_resolution_lpm: float = 0.1
    pump_white_fraction: float = 0.001
    pump_efficiency_error: float = 0.003
    choke_opening_white_pct: float = 0.05
    choke_opening_resolution_pct: float = 0.01
    tail_dof: float = 4.0
    correlation_time_s: float = 3.0
    spikes_per_hour: float = 0.0
    spike_size_sigma: float = 15.0
    dropouts_per_hour: float = 0.0
    dropout_duration_s: float = 2.0


@dataclass(frozen=True)
class PlantSettings:
    """Simulator-only numbers (not in the well file); defaults and sources in docs/simulator.md."""

    cells: int = 14
    step_s: float = 0.025
    sample_period_s: float = 0.1
    bit_inertia_length_m: float = 5.0
    pump_displacement_l_per_stroke: float = 20.0
    pump_pulsation_fraction: float = 0.02
    temperature_c: float = 20.0
    temperature_swing_c: float = 2.0
    temperature_period_s: float = 3600.0
    controller_gain_pct_per_bar: float = 2.0
    controller_integral_time_s: float = 4.0
    controller_feedforward: bool = True
    choke_time_constant_s: float = 1.0
    choke_rate_limit_pct_per_s: float = 10.0
    gas_distribution_coefficient: float = 1.2
    gas_drift_velocity_m_s: float = 0.05
    gas_temperature_k: float = 293.15


@dataclass(frozen=True)
class Scenario:
    """A complete simulation recipe; ``simulate(scenario)`` turns it into a log and its truth.

    ``pump_lpm`` and ``choke_setpoint_bar`` are (time_s, value) breakpoints, linearly interpolated and held
    after the last one. Build them with :func:`steps` for hold-and-ramp schedules.
    """

    duration_s: float
    pump_lpm: tuple[tuple[float, float], ...]
    choke_setpoint_bar: tuple[tuple[float, float], ...] = ((0.0, 15.0),)
    incidents: tuple[Incident, ...] = ()
    noise: NoiseSettings = field(default_factory=NoiseSettings)
    plant: PlantSettings = field(default_factory=PlantSettings)
    seed: int = 0
    calibration_s: float = 600.0
    name: str = "scenario"

    def __post_init__(self) -> None:
        validate(self, "<scenario>")


def steps(levels: Sequence[float], hold_s: float, ramp_s: float, start_s: float = 0.0) -> tuple:
    """Breakpoints holding each level for ``hold_s`` and ramping to the next over ``ramp_s``.

    ``steps([1000, 1500, 0, 1500], hold_s=300, ramp_s=30)`` is a pump schedule with a stop and restart.
    """
    points = [(start_s, float(levels[0]))]
    t = start_s
    for previous, level in itertools.pairwise(levels):
        t += hold_s
        points.append((t, float(previous)))
        t += ramp_s
        points.append((t, float(level)))
    return tuple(points)


def validate(scenario: Scenario, source: str) -> None:
    """Raise ConfigError naming ``source`` and the key for anything a simulation cannot run."""

    def bad(key: str, why: str) -> ConfigError:
        return ConfigError(f"{source}: key '{key}' {why}")

    if not (scenario.duration_s > 0 and math.isfinite(scenario.duration_s)):
        raise bad("duration_s", f"must be a positive number, got {scenario.duration_s!r}")
    for key, points in (
        ("schedule.pump_lpm", scenario.pump_lpm),
        ("schedule.choke_setpoint_bar", scenario.choke_setpoint_bar),
    ):
        if not points:
            raise bad(key, "needs at least one (time_s, value) pair")
        times = [p[0] for p in points]
        if any(b < a for a, b in itertools.pairwise(times)):
            raise bad(key, f"times must not decrease, got {times}")
        if any(p[1] < 0 for p in points):
            raise bad(key, "values must not be negative")
    if any(p[1] > 3000 for p in scenario.pump_lpm):
        raise bad("schedule.pump_lpm", "exceeds 3000 L/min, beyond the flow loop's pumps")
    if scenario.calibration_s < 0:
        raise bad("calibration_s", f"must not be negative, got {scenario.calibration_s!r}")
    for i, inc in enumerate(scenario.incidents):
        key = f"incidents[{i}]"
        if inc.type not in INCIDENT_TYPES:
            raise bad(f"{key}.type", f"must be one of {', '.join(INCIDENT_TYPES)}, got {inc.type!r}")
        if not inc.start_s < inc.end_s:
            raise bad(f"{key}.end_s", f"must be after start_s ({inc.start_s}), got {inc.end_s}")
        if inc.ramp_s < 0:
            raise bad(f"{key}.ramp_s", "must not be negative")
        if inc.magnitude < 0:
            raise bad(f"{key}.magnitude", "must not be negative")
        if inc.type == "bit_plugging":
            if inc.magnitude > 0.95:
                raise bad(
                    f"{key}.magnitude", f"plugged area fraction must be at most 0.95, got {inc.magnitude}"
                )
        elif inc.type != "gas_influx" and inc.position is None and inc.distance_m is None:
            raise bad(f"{key}.position", f"is needed for a {inc.type}")
        if inc.position is not None and inc.position < 1:
            raise bad(f"{key}.position", f"must be 1..N, got {inc.position}")
    if scenario.plant.cells < 4:
        raise bad("plant.cells", f"must be at least 4, got {scenario.plant.cells}")
    ratio = scenario.plant.sample_period_s / scenario.plant.step_s
    if scenario.plant.step_s <= 0 or abs(ratio - round(ratio)) > 1e-9:
        raise bad("plant.step_s", "must divide plant.sample_period_s into a whole number of steps")


# --- TOML ---------------------------------------------------------------------------------------------


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario TOML file (layout in this module's docstring)."""
    return scenario_from_dict(read_toml(path, "scenario file"), str(path))


def scenario_from_dict(raw: dict[str, Any], source: str = "<scenario>") -> Scenario:
    known = {"name", "duration_s", "seed", "calibration_s", "schedule", "incidents", "noise", "plant"}
    for key in raw:
        if key not in known:
            raise ConfigError(f"{source}: unknown key '{key}' (known: {', '.join(sorted(known))})")
    if "schedule" not in raw or "pump_lpm" not in raw["schedule"]:
        raise ConfigError(f"{source}: missing key 'schedule.pump_lpm'")
    schedule = raw["schedule"]
    incidents = []
    for i, item in enumerate(raw.get("incidents", [])):
        incidents.append(_table(Incident, item, f"{source}: incidents[{i}]"))
    try:
        scenario = Scenario(
            name=str(raw.get("name", Path(source).stem.removesuffix(".scenario"))),
            duration_s=_number(raw.get("duration_s"), f"{source}: key 'duration_s'"),
            seed=int(raw.get("seed", 0)),
            calibration_s=_number(raw.get("calibration_s", 600.0), f"{source}: key 'calibration_s'"),
            pump_lpm=_points(schedule["pump_lpm"], f"{source}: key 'schedule.pump_lpm'"),
            choke_setpoint_bar=_points(
                schedule.get("choke_setpoint_bar", [[0.0, 15.0]]),
                f"{source}: key 'schedule.choke_setpoint_bar'",
            ),
            incidents=tuple(incidents),
            noise=_table(NoiseSettings, raw.get("noise", {}), f"{source}: noise"),
            plant=_table(PlantSettings, raw.get("plant", {}), f"{source}: plant"),
        )
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("<scenario>", source)) from None
    return scenario


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where} must be a number, got {value!r}")
    return float(value)


def _points(value: Any, where: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list) or not all(isinstance(p, list) and len(p) == 2 for p in value):
        raise ConfigError(f"{where} must be a list of [time_s, value] pairs, got {value!r}")
    return tuple((_number(t, where), _number(v, where)) for t, v in value)


def _table(cls: type, raw: Any, where: str) -> Any:
    if not isinstance(raw, dict):
        raise ConfigError(f"{where} must be a table, got {raw!r}")
    names = {f.name: f for f in fields(cls)}
    for key in raw:
        if key not in names:
            raise ConfigError(f"{where}: unknown key '{key}' (known: {', '.join(names)})")
    values = {}
    for key, value in raw.items():
        kind = names[key].type
        if kind == "str":
            if not isinstance(value, str):
                raise ConfigError(f"{where}: key '{key}' must be text, got {value!r}")
            values[key] = value
        elif kind == "bool":
            if not isinstance(value, bool):
                raise ConfigError(f"{where}: key '{key}' must be true or false, got {value!r}")
            values[key] = value
        elif kind.startswith("int"):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"{where}: key '{key}' must be a whole number, got {value!r}")
            values[key] = value
        else:
            values[key] = _number(value, f"{where}: key '{key}'")
    required = [f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING]
    missing = [name for name in required if name not in raw]
    if missing:
        raise ConfigError(f"{where}: missing key(s) {', '.join(missing)}")
    return cls(**values)


def to_toml(scenario: Scenario) -> str:
    """The scenario as TOML text that :func:`load_scenario` reads back to an equal Scenario."""
    lines = [
        f"name = {_toml_value(scenario.name)}",
        f"duration_s = {_toml_value(scenario.duration_s)}",
        f"seed = {scenario.seed}",
        f"calibration_s = {_toml_value(scenario.calibration_s)}",
        "",
        "[schedule]",
        f"pump_lpm = {_toml_points(scenario.pump_lpm)}",
        f"choke_setpoint_bar = {_toml_points(scenario.choke_setpoint_bar)}",
    ]
    for inc in scenario.incidents:
        lines += ["", "[[incidents]]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in asdict(inc).items() if v is not None]
    for table, obj, default in (
        ("noise", scenario.noise, NoiseSettings()),
        ("plant", scenario.plant, PlantSettings()),
    ):
        changed = {k: v for k, v in asdict(obj).items() if v != getattr(default, k)}
        if changed:
            lines += ["", f"[{table}]"] + [f"{k} = {_toml_value(v)}" for k, v in changed.items()]
    return "\n".join(lines) + "\n"


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    return repr(float(v))


def _toml_points(points: Iterable[tuple[float, float]]) -> str:
    return "[" + ", ".join(f"[{_toml_value(t)}, {_toml_value(v)}]" for t, v in points) + "]"

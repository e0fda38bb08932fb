"""The evaluation specification: which scenarios to simulate and which Diagnoser variants to run on them.

A spec is a TOML file (bundled ones in ``drilldiag/evaluation/specs/``: ``small`` for the tests, ``full``
for ``make evaluate``). Incident logs form the grid seeds × incident types × positions × magnitudes ×
noise scales × operating points; incident-free (H0) logs with pump-rate steps, choke set-point moves and
a pump stop add up to ``[h0] hours``; ``[transient_incidents]`` (optional) adds incident logs whose onset
falls inside a pump ramp, amid pump steps, in a restart or a set-point move (``contexts`` from
ONSET_CONTEXTS, each grid's ``largest`` magnitudes). ``[variants]`` names the full Diagnoser runs
(detector/isolation) and the detection variants (detector × threshold method); ``[detectability]``
the N_D × P_FA grid.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

from drilldiag.errors import ConfigError, DrilldiagError
from drilldiag.evaluation.records import FullRun
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.tomlfile import parse_toml, read_toml
from drilldiag.vocabulary import DETECTORS, INCIDENT_TYPES, THRESHOLD_METHODS

BUNDLED = ("small", "full")
#: Where a transient incident log's onset falls (scenarios.transient_incident_runs): mid-way along a pump
#: ramp up or down, mid-way along one of pump steps every 90 s, 15 s after the pumps restart from a
#: stop, mid-way along a choke set-point move.
ONSET_CONTEXTS = ("ramp_up", "ramp_down", "steps", "restart", "setpoint")


@dataclass(frozen=True)
class OperatingPoint:
    """Steady drilling conditions: pump flow q_p and the MPD choke pressure set-point p_c."""

    name: str
    pump_flow_lpm: float
    choke_pressure_bar: float


@dataclass(frozen=True)
class IncidentGrid:
    """Positions and magnitudes simulated for one incident type (magnitude in the simulator's unit)."""

    type: str
    positions: tuple[int | None, ...]
    magnitudes: tuple[float, ...]


@dataclass(frozen=True)
class IncidentLogLayout:
    """Time line of an incident log: H0 calibration, then one incident with a ramp, then a quiet tail."""

    calibration_s: float
    onset_s: float
    duration_s: float
    ramp_s: float
    tail_s: float

    @property
    def length_s(self) -> float:
        return self.onset_s + self.duration_s + self.tail_s


@dataclass(frozen=True)
class TransientIncidents:
    """Incident logs whose onset falls inside an operating transient (issue 14): every context × every
    incident grid's first position × its ``largest`` largest magnitudes."""

    contexts: tuple[str, ...]
    largest: int


@dataclass(frozen=True)
class H0Plan:
    """Incident-free logs: total hours, hours per log, and the operational changes in each log."""

    hours: float
    log_hours: float
    calibration_s: float
    pump_steps: int
    choke_moves: int
    pump_stops: int


@dataclass(frozen=True)
class EvaluationSpec:
    """Everything ``drilldiag evaluate`` needs; see the module docstring and specs/*.toml.

    ``runs``: (detector, isolation) pairs diagnosed in full on every incident log (events with type,
    position and magnitude; Weibull thresholds at the base settings). ``detectors`` × ``threshold_methods``:
    the detection variants, scored from each detector's statistic g(k) against its calibrated threshold
    (trial.py). ``windows`` × ``p_fas``: the detectability grid (N_D, P_FA), Weibull thresholds.
    ``detection_only_window_localization`` (optional) replaces N_I on the incident-free logs, whose
    localization is not scored: detection never reads the localization GLRT, and a shorter N_I lets the
    calibration's localization statistics cost less.
    """

    name: str
    seeds: tuple[int, ...]
    noise_scales: tuple[float, ...]
    operating_points: tuple[OperatingPoint, ...]
    incidents: tuple[IncidentGrid, ...]
    incident_log: IncidentLogLayout
    h0: H0Plan
    settings: DiagnoserSettings
    runs: tuple[FullRun, ...]
    detectors: tuple[str, ...]
    threshold_methods: tuple[str, ...]
    windows: tuple[int, ...]
    p_fas: tuple[float, ...]
    detection_only_window_localization: int | None
    settle_s: float
    detection_target: float
    transient_incidents: TransientIncidents | None = None


def _require(table: dict, key: str, where: str) -> Any:
    if key not in table:
        raise ConfigError(f"{where}: missing key '{key}'")
    return table[key]


def _number(value: Any, key: str, where: str, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where}: key '{key}' must be a number, got {value!r}")
    if positive and not value > 0:
        raise ConfigError(f"{where}: key '{key}' must be positive, got {value!r}")
    return float(value)


def _numbers(value: Any, key: str, where: str) -> tuple[float, ...]:
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{where}: key '{key}' must be a non-empty list of numbers, got {value!r}")
    return tuple(_number(v, key, where) for v in value)


def _settings(overrides: dict, where: str) -> DiagnoserSettings:
    known = {f.name for f in fields(DiagnoserSettings)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise ConfigError(f"{where}: unknown Diagnoser setting(s) {', '.join(unknown)}")
    try:
        return DiagnoserSettings(**overrides)
    except DrilldiagError as exc:
        raise ConfigError(f"{where}: {exc}") from exc


def _choices(table: dict, key: str, allowed: tuple[str, ...], where: str) -> tuple[str, ...]:
    values = _require(table, key, where)
    if not isinstance(values, list) or not values or any(v not in allowed for v in values):
        raise ConfigError(
            f"{where}: key '{key}' must be a non-empty list from {', '.join(allowed)}, got {values!r}"
        )
    return tuple(values)


def _runs(table: dict, where: str) -> tuple[FullRun, ...]:
    out = []
    for name in _require(table, "runs", where):
        try:
            out.append(FullRun.parse(name))
        except ConfigError as exc:
            raise ConfigError(f"{where}: key 'runs': {exc}") from exc
    if not out:
        raise ConfigError(f"{where}: key 'runs' needs at least one detector/isolation pair")
    return tuple(out)


def _operating_points(doc: dict, source: str) -> tuple[OperatingPoint, ...]:
    points = []
    for i, p in enumerate(_require(doc, "operating_points", source)):
        where = f"{source} [[operating_points]] #{i + 1}"
        points.append(
            OperatingPoint(
                name=str(p.get("name", f"op{i + 1}")),
                pump_flow_lpm=_number(_require(p, "pump_flow_lpm", where), "pump_flow_lpm", where),
                choke_pressure_bar=_number(
                    _require(p, "choke_pressure_bar", where), "choke_pressure_bar", where
                ),
            )
        )
    return tuple(points)


def _incident_grids(doc: dict, source: str) -> tuple[IncidentGrid, ...]:
    grids = []
    for i, g in enumerate(_require(doc, "incidents", source)):
        where = f"{source} [[incidents]] #{i + 1}"
        kind = _require(g, "type", where)
        if kind not in INCIDENT_TYPES:
            raise ConfigError(f"{where}: key 'type' must be one of {', '.join(INCIDENT_TYPES)}, got {kind!r}")
        positions = tuple(None if p == 0 else int(p) for p in g.get("positions", [0]))
        grids.append(
            IncidentGrid(kind, positions, _numbers(_require(g, "magnitudes", where), "magnitudes", where))
        )
    return tuple(grids)


def _incident_log(doc: dict, source: str) -> IncidentLogLayout:
    where = f"{source} [incident_log]"
    log = _require(doc, "incident_log", source)
    layout = IncidentLogLayout(
        **{k: _number(_require(log, k, where), k, where) for k in ("calibration_s", "onset_s", "duration_s")},
        ramp_s=_number(log.get("ramp_s", 0.0), "ramp_s", where, positive=False),
        tail_s=_number(_require(log, "tail_s", where), "tail_s", where),
    )
    if not layout.calibration_s < layout.onset_s:
        raise ConfigError(f"{where}: 'calibration_s' must end before 'onset_s'")
    return layout


def _transient_incidents(doc: dict, source: str) -> TransientIncidents | None:
    if "transient_incidents" not in doc:
        return None
    where = f"{source} [transient_incidents]"
    table = doc["transient_incidents"]
    largest = table.get("largest", 1)
    if isinstance(largest, bool) or not isinstance(largest, int) or largest < 1:
        raise ConfigError(f"{where}: key 'largest' must be a whole number of at least 1, got {largest!r}")
    return TransientIncidents(_choices(table, "contexts", ONSET_CONTEXTS, where), largest)


def _h0_plan(doc: dict, source: str) -> H0Plan:
    where = f"{source} [h0]"
    h0 = _require(doc, "h0", source)
    plan = H0Plan(
        hours=_number(_require(h0, "hours", where), "hours", where, positive=False),
        log_hours=_number(_require(h0, "log_hours", where), "log_hours", where),
        calibration_s=_number(_require(h0, "calibration_s", where), "calibration_s", where),
        pump_steps=int(h0.get("pump_steps", 0)),
        choke_moves=int(h0.get("choke_moves", 0)),
        pump_stops=int(h0.get("pump_stops", 0)),
    )
    if plan.hours > 0 and plan.calibration_s >= plan.log_hours * 3600:
        raise ConfigError(f"{where}: 'calibration_s' must be shorter than 'log_hours'")
    return plan


def _detectability_grid(
    doc: dict, source: str, settings: DiagnoserSettings
) -> tuple[tuple[int, ...], tuple[float, ...]]:
    """N_D × P_FA of [detectability]: the base N_D and P_FA among them, each pair valid settings."""
    grid, where = doc.get("detectability", {}), f"{source} [detectability]"
    windows = tuple(int(w) for w in grid.get("windows", [settings.window_detection]))
    if settings.window_detection not in windows:
        raise ConfigError(
            f"{where}: key 'windows' must include the base N_D, window_detection = "
            f"{settings.window_detection} of [settings] (the full runs are made there)"
        )
    p_fas = _numbers(grid.get("p_fa", [settings.p_fa_detection]), "p_fa", where)
    if settings.p_fa_detection not in p_fas:
        raise ConfigError(
            f"{where}: key 'p_fa' must include the base P_FA, p_fa_detection = "
            f"{settings.p_fa_detection:g} of [settings] (the P_D figure and the ROC are drawn there)"
        )
    for window, p_fa in itertools.product(windows, p_fas):
        _settings({**settings.to_dict(), "window_detection": window, "p_fa_detection": p_fa}, where)
    return windows, p_fas


def parse_spec(doc: dict, source: str) -> EvaluationSpec:
    """Build and validate a spec from a parsed TOML document; errors name ``source`` and the key."""
    seeds = _require(doc, "seeds", source)
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) for s in seeds):
        raise ConfigError(f"{source}: key 'seeds' must be a non-empty list of integers, got {seeds!r}")
    # validated in the order of the file's tables, so the first error reported is the first in the file
    points, grids = _operating_points(doc, source), _incident_grids(doc, source)
    layout, plan = _incident_log(doc, source), _h0_plan(doc, source)
    metrics, where_m = doc.get("metrics", {}), f"{source} [metrics]"
    settings = _settings(doc.get("settings", {}), f"{source} [settings]")
    variants, where_v = _require(doc, "variants", source), f"{source} [variants]"
    windows, p_fas = _detectability_grid(doc, source, settings)
    return EvaluationSpec(
        name=str(doc.get("name", Path(source).stem)),
        seeds=tuple(seeds),
        noise_scales=_numbers(_require(doc, "noise_scales", source), "noise_scales", source),
        operating_points=points,
        incidents=grids,
        incident_log=layout,
        h0=plan,
        settings=settings,
        runs=_runs(variants, where_v),
        detectors=_choices(variants, "detectors", DETECTORS, where_v),
        threshold_methods=_choices(variants, "threshold_methods", THRESHOLD_METHODS, where_v),
        windows=windows,
        p_fas=p_fas,
        detection_only_window_localization=variants.get("detection_only_window_localization"),
        settle_s=_number(metrics.get("settle_s", 30.0), "settle_s", where_m, positive=False),
        detection_target=_number(metrics.get("detection_target", 0.9), "detection_target", where_m),
        transient_incidents=_transient_incidents(doc, source),
    )


def load_spec(name_or_path: str | Path | None = None) -> EvaluationSpec:
    """Load a bundled spec by name ("small", "full"; default "full") or a TOML file by path."""
    name_or_path = name_or_path or "full"
    if str(name_or_path) in BUNDLED:
        ref = resources.files("drilldiag.evaluation") / "specs" / f"{name_or_path}.toml"
        source = f"bundled spec '{name_or_path}'"
        return parse_spec(parse_toml(ref.read_text(encoding="utf-8"), source, "evaluation spec"), source)
    path = Path(name_or_path)
    if not path.is_file():
        raise ConfigError(f"evaluation spec {path}: no such file (bundled specs: {', '.join(BUNDLED)})")
    return parse_spec(read_toml(path, "evaluation spec"), str(path))

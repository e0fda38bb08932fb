"""Mapping files: rename a log's channels onto the canonical columns and state their units.

A mapping is a small TOML file (see docs/log_formats.md)::

    [columns]
    time_s   = { from = "TIME", unit = "iso8601" }
    p_p_bar  = { from = "SPPA", unit = "psi" }
    q_p_lpm  = { from = "MFIA", unit = "gpm" }
    p_a1_bar = "APWD"            # rename only; unit from the LAS header, else the canonical unit

    [csv]                        # optional: European spreadsheets
    delimiter = ";"
    decimal = ","

Keys of ``[columns]`` are target column names; ``from`` is the channel as spelled in the file (matched
exactly, then case-insensitively). ``unit`` is optional; without it a LAS curve's own unit is used, and
otherwise the values are taken as already in the target's unit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from drilldiag.errors import ConfigError
from drilldiag.logs import units
from drilldiag.tomlfile import read_toml


@dataclass(frozen=True)
class ChannelMap:
    """One target column: which channel feeds it and in which unit (None: not stated)."""

    target: str
    source: str
    unit: str | None = None
    #: The meter's span in L/min, for a flow read in percent of span (a paddle meter).
    span_lpm: float | None = None


@dataclass(frozen=True)
class Mapping:
    """A parsed mapping file."""

    channels: tuple[ChannelMap, ...] = ()
    delimiter: str = ","
    decimal: str = "."
    source: str = "<no mapping>"
    targets: dict[str, ChannelMap] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "targets", {c.target: c for c in self.channels})


def load_mapping(path: str | Path) -> Mapping:
    """Read and check a mapping TOML file; errors name the file and the key."""
    return parse_mapping(read_toml(path, "mapping file"), str(path))


def parse_mapping(raw: dict[str, Any], source: str = "<mapping>") -> Mapping:
    """Build a :class:`Mapping` from TOML data already parsed (also used by tests and the dashboard)."""
    unknown = set(raw) - {"columns", "csv"}
    if unknown:
        raise ConfigError(f"{source}: unknown table(s) {sorted(unknown)}; a mapping has [columns] and [csv]")
    table = raw.get("columns", {})
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: 'columns' must be a table of target = source entries")
    channels = tuple(_channel(target, spec, source) for target, spec in table.items())
    seen: dict[str, str] = {}
    for c in channels:
        if c.source in seen:
            raise ConfigError(
                f"{source}: channel '{c.source}' feeds both 'columns.{seen[c.source]}' "
                f"and 'columns.{c.target}'"
            )
        seen[c.source] = c.target
    csv = raw.get("csv", {})
    if not isinstance(csv, dict):
        raise ConfigError(f"{source}: 'csv' must be a table with 'delimiter' and/or 'decimal'")
    delimiter, decimal = csv.get("delimiter", ","), csv.get("decimal", ".")
    for key, value in (("delimiter", delimiter), ("decimal", decimal)):
        if not isinstance(value, str) or len(value) != 1:
            raise ConfigError(f"{source}: key 'csv.{key}' must be a single character, got {value!r}")
    if delimiter == decimal:
        raise ConfigError(f"{source}: 'csv.delimiter' and 'csv.decimal' are both {delimiter!r}")
    return Mapping(channels=channels, delimiter=delimiter, decimal=decimal, source=source)


def _channel(target: str, spec: Any, source: str) -> ChannelMap:
    key = f"columns.{target}"
    if isinstance(spec, str):
        name, unit, span = spec, None, None
    elif isinstance(spec, dict):
        extra = set(spec) - {"from", "unit", "span_lpm"}
        if extra:
            raise ConfigError(
                f"{source}: key '{key}' has unknown field(s) {sorted(extra)}; use 'from', 'unit', 'span_lpm'"
            )
        name, unit = spec.get("from", target), spec.get("unit")
        span = _span(spec.get("span_lpm"), target, unit, f"{source}: key '{key}.span_lpm'")
    else:
        raise ConfigError(f"{source}: key '{key}' must be a channel name or {{ from = ..., unit = ... }}")
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(f"{source}: key '{key}.from' must be a channel name, got {name!r}")
    if unit is not None:
        check_unit(target, unit, f"{source}: key '{key}.unit'", ConfigError, span)
    return ChannelMap(target=target, source=name.strip(), unit=unit, span_lpm=span)


def _span(value: Any, target: str, unit: Any, where: str) -> float | None:
    """A meter span: a positive number of L/min, only for a flow read in percent."""
    if value is None:
        return None
    if not target.endswith("_lpm") or not (isinstance(unit, str) and units.is_percent(unit)):
        raise ConfigError(f'{where} applies only to a flow read in percent of span (unit = "%")')
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ConfigError(f"{where} must be the meter's span in L/min, a positive number, got {value!r}")
    return float(value)


def check_unit(
    target: str, unit: Any, where: str, error: type[Exception], span_lpm: float | None = None
) -> None:
    """Raise ``error`` unless ``unit`` is a known unit for the target column (a flow in percent of span
    only with the meter's span)."""
    if not isinstance(unit, str):
        raise error(f"{where} must be text, got {unit!r}")
    if target.endswith("_lpm") and units.is_percent(unit):
        if span_lpm is None:
            raise error(
                f"{where}: '{target}' is read in percent of the meter's span, which is no flow until the "
                "span is known; give it in the mapping: "
                f'{target} = {{ from = ..., unit = "%", span_lpm = ... }}'
            )
        return
    if units.quantity_of(target) is None:
        raise error(
            f"{where}: '{target}' has no unit suffix (_bar, _lpm, _pct, time_s), so a unit cannot apply"
        )
    if units.conversion(target, unit) is None and not (target == "time_s" and units.is_timestamp(unit)):
        raise error(
            f"{where}: unknown unit {unit!r} for '{target}'; known: {', '.join(units.known_units(target))}"
        )

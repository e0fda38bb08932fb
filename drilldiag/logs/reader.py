"""read_log(): any supported log file -> a validated :class:`~drilldiag.logs.log.Log`.

Steps, in order (each rule is in :mod:`drilldiag.logs.validation`, its thresholds in docs/log_formats.md):

1. parse the file by extension (.csv, .parquet, .las, .xml for WITSML 1.4.1) into a raw table;
2. rename channels with the mapping file, if any (canonical names are also matched case-insensitively);
3. required columns present, and the annulus pressures exactly the well's sensors (p_d and the annulus
   pressures are optional: the columns present are the log's sensor layout, :mod:`.layout`);
4. numbers in every measured column (time may be ISO-8601 text), units converted to bar, L/min, %, s;
5. time strictly increasing (duplicates and backward steps are errors, never dropped);
6. physically impossible values are errors; values that cannot be in bar/L/min/% suggest a mapping file;
7. q_bpp_lpm absent -> 0 (said so);
8. irregular sampling is resampled onto the median step (said so);
9. downhole channels sent by mud pulse keep only their own fresh samples (:mod:`.pulsed`, said so);
10. short NaN gaps of the other channels are bridged and flagged, long ones split the log into segments
    (said so).

Columns starting with ``ref_`` and any unknown columns ride along untouched, after the canonical ones.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import BinaryIO

import numpy as np
import pandas as pd

from drilldiag.errors import LogError
from drilldiag.logs import columns, units, validation
from drilldiag.logs.log import Log
from drilldiag.logs.mapping import Mapping, check_unit, load_mapping
from drilldiag.logs.pulsed import find_pulsed, keep_fresh
from drilldiag.logs.tables import RawTable, format_of, read_table
from drilldiag.memory import release_freed_memory
from drilldiag.well import WellConfig, load_well

Source = str | Path | bytes | BinaryIO


def read_log(
    source: Source,
    mapping: Mapping | str | Path | None = None,
    well: WellConfig | str | Path | None = None,
    *,
    name: str | None = None,
    row_offset: int = 0,
    references: bool = True,
) -> Log:
    """Read, map, convert and validate a log; see the module docstring for every step.

    ``source`` is a path, or bytes / a binary file object whose display name (with its extension, which
    decides the format) is ``name``. ``mapping`` is a :class:`Mapping` or a mapping TOML path. ``well``
    (default: the bundled flow loop) fixes the number of annulus pressure columns. ``row_offset``: the
    source is a CSV piece of a longer file, its data rows coming after ``row_offset`` others (messages
    then name the rows of the whole file). ``references=False``: leave out the ``ref_`` columns (ground
    truth for plots, never read by the diagnosis; a Parquet file's are then not even decoded).
    """
    if not isinstance(well, WellConfig):
        well = load_well(well)
    table, mapping = _parse(source, mapping, name, row_offset, references)
    name = table.name
    frame, declared, notices = _rename(table, mapping)
    if not references:
        frame = frame.drop(columns=[c for c in frame.columns if c.startswith(columns.REFERENCE_PREFIX)])
    validation.check_columns(list(frame.columns), well.n_annulus, name, well.source)

    measured = [c for c in columns.canonical(well.n_annulus) if c in frame]
    notices += _to_internal_units(frame, measured, declared, table, mapping)
    time = frame[columns.TIME].to_numpy(dtype=float)
    validation.check_time(time, name, table.row)
    notices += validation.check_physical(frame, well.n_annulus, name, table.row)
    validation.check_units_plausible(frame, well.n_annulus, set(declared), name)

    if columns.BACKPRESSURE_PUMP_FLOW not in frame:
        frame[columns.BACKPRESSURE_PUMP_FLOW] = 0.0
        notices.append(
            f"{name}: no {columns.BACKPRESSURE_PUMP_FLOW} column; back-pressure pump flow taken as 0"
        )
    measured = [c for c in columns.canonical(well.n_annulus) if c in frame]
    frame = frame[measured + [c for c in frame.columns if c not in measured]]

    period, regular = validation.regular_period(time)
    validation.check_sample_period(period, name)
    # Mud-pulse channels keep their own samples: never interpolated, never bridged, never splitting.
    pulsed = find_pulsed(frame, validation.bridge_limit_s(period))
    sampled = [c for c in measured if c not in pulsed]
    if not regular:
        frame, notice = validation.resample(frame, sampled, period, name)
        notices.append(notice)
    frame, pulse_notices = keep_fresh(frame, pulsed, name)
    notices += pulse_notices
    frame, bridged, segments, gap_notices = validation.bridge_and_split(frame, sampled[1:], period, name)
    log = Log(
        frame=frame.reset_index(drop=True),
        source=name,
        n_annulus=well.n_annulus,
        sample_period_s=period,
        bit_pressure=columns.BIT_PRESSURE in frame,
        pulsed=tuple(pulsed),
        segments=segments,
        bridged=bridged,
        notices=tuple(notices + gap_notices),
    )
    # Arrow keeps what it decoded for its own reuse once pandas lets go of it (the raw table's columns,
    # ~80 MB for a day at 10 Hz), and malloc the validation's temporaries (20 MB): let go, give back.
    del table, frame
    release_freed_memory()
    return log


def read_channels(
    source: Source, mapping: Mapping | str | Path | None = None, *, name: str | None = None
) -> tuple[pd.DataFrame, tuple[str, ...]]:
    """The canonical table of whatever channels a file has, and the reader's notices (``drilldiag convert``).

    Steps 1-2 and 4-5 of :func:`read_log` (parse, map, units, time order when there is a time column);
    none of the diagnosis requirements (required columns, the well's annulus sensors, a regular grid,
    gaps). Canonical columns come first in their documented order, every other column after them.
    """
    table, mapping = _parse(source, mapping, name)
    frame, declared, notices = _rename(table, mapping)
    found = validation.annulus_columns(list(frame.columns))
    n = max((int(c[3:-4]) for c in found), default=0)
    canonical = [c for c in columns.canonical(n) if c in frame]
    notices += _to_internal_units(frame, canonical, declared, table, mapping)
    if columns.TIME in frame:
        validation.check_time(frame[columns.TIME].to_numpy(dtype=float), table.name, table.row)
    return frame[canonical + [c for c in frame.columns if c not in canonical]], tuple(notices)


def _parse(
    source: Source,
    mapping: Mapping | str | Path | None,
    name: str | None,
    row_offset: int = 0,
    references: bool = True,
) -> tuple[RawTable, Mapping]:
    """Step 1: the file's raw table, and the mapping it is read with (``row_offset``, ``references``: see
    read_log)."""
    data, name = _load(source, name)
    if mapping is not None and not isinstance(mapping, Mapping):
        mapping = load_mapping(mapping)
    mapping = mapping or Mapping()
    mapped = {c.source.lower() for c in mapping.channels}

    def unread(column: str) -> bool:  # a ref_ column that no mapping renames into a channel
        return column.strip().startswith(columns.REFERENCE_PREFIX) and column.strip().lower() not in mapped

    try:
        table = read_table(
            data,
            name,
            delimiter=mapping.delimiter,
            decimal=mapping.decimal,
            row_offset=row_offset,
            skip=None if references else unread,
        )
    finally:
        if not isinstance(data, bytes):
            data.close()
    return table, mapping


def write_log(log: Log | pd.DataFrame, path: str | Path) -> Path:
    """Write a log's frame (every column, canonical first) as .csv or .parquet, by the path's extension."""
    path = Path(path)
    frame = log.frame if isinstance(log, Log) else log
    suffix = path.suffix.lower()
    if suffix == ".csv":
        frame.to_csv(path, index=False, float_format="%.12g")  # 12 digits: µs at 1e5 s, no float noise
    elif suffix == ".parquet":
        frame.to_parquet(path, index=False)
    else:
        raise LogError(f"{path}: cannot write '{suffix}'; drilldiag writes .csv and .parquet")
    return path


def _load(source: Source, name: str | None) -> tuple[bytes | BinaryIO, str]:
    """The file's bytes and display name; a WITSML file on disk stays a stream (parsed incrementally)."""
    if isinstance(source, str | Path):
        shown = name or str(source)
        try:
            if format_of(shown) == ".xml":
                return open(source, "rb"), shown  # read_log closes it once parsed
            return Path(source).read_bytes(), shown
        except OSError as exc:
            raise LogError(f"{shown}: cannot read the file ({exc.strerror or exc})") from None
    if isinstance(source, bytes | bytearray | memoryview):
        data = bytes(source)
    elif isinstance(source, io.IOBase) or hasattr(source, "read"):
        data = source.read()
        if isinstance(data, str):
            data = data.encode("utf-8")
    else:
        raise TypeError(
            f"read_log: source must be a path, bytes or a binary file, got {type(source).__name__}"
        )
    shown = name or getattr(source, "name", None)
    if not isinstance(shown, str):
        raise TypeError(
            "read_log: bytes or a file object need name='file.csv' (its extension gives the format)"
        )
    return data, shown


def _rename(table: RawTable, mapping: Mapping) -> tuple[pd.DataFrame, dict[str, str], list[str]]:
    """Apply the mapping; returns (frame, {canonical column: unit to convert from}, notices)."""
    frame, name, notices = table.frame, table.name, list(table.notices)
    present = list(frame.columns)
    folded = {c.lower(): c for c in present}
    renames: dict[str, str] = {}
    declared: dict[str, str] = {}
    for channel in mapping.channels:
        found = channel.source if channel.source in present else folded.get(channel.source.lower())
        if found is None:
            raise LogError(
                f"{name}: mapping {mapping.source} maps '{channel.source}' to '{channel.target}', "
                f"but the file has no such channel (it has {', '.join(present)})"
            )
        if channel.target in present and channel.target != found:
            raise LogError(
                f"{name}: mapping {mapping.source} maps '{channel.source}' to '{channel.target}', "
                f"but the file already has a column '{channel.target}'"
            )
        renames[found] = channel.target
        unit = channel.unit or table.file_units.get(found)
        if unit:
            declared[channel.target] = unit
    for original in present:
        target = original.lower()
        canonical = target in (*columns.REQUIRED, *columns.OPTIONAL) or validation.annulus_columns([target])
        if original in renames or not canonical or target in present or target in renames.values():
            continue
        renames[original] = target
        notices.append(f"{name}: column '{original}' read as '{target}'")
        if original in table.file_units:
            declared[target] = table.file_units[original]
    index = table.time_index
    if index and columns.TIME not in (*present, *renames.values()) and index not in renames:
        # The file says which curve is its time (a LAS or WITSML index): no mapping needed for it.
        renames[index] = columns.TIME
        unit = table.file_units.get(index)
        if unit:
            declared[columns.TIME] = unit
        notices.append(f"{name}: index curve '{index}' ({unit or 'no unit: seconds'}) read as {columns.TIME}")
    for target, unit in declared.items():
        span = mapping.targets[target].span_lpm if target in mapping.targets else None
        check_unit(target, unit, f"{name}: unit of '{target}'", LogError, span)
    return frame.rename(columns=renames), declared, notices


def _to_internal_units(
    frame: pd.DataFrame, measured: list[str], declared: dict[str, str], table: RawTable, mapping: Mapping
) -> list[str]:
    """Measured columns become floats in bar, L/min, %, s (in place); returns notices of conversions."""
    notices = []
    for column in measured:
        unit = declared.get(column)
        series = frame[column]
        if column == columns.TIME and (
            (unit is not None and units.is_timestamp(unit))
            or (unit is None and _looks_like_timestamps(series))
        ):
            frame[column], notice = validation.timestamps_to_seconds(series, column, table.name, table.row)
            notices.append(notice)
            continue
        values = validation.to_numbers(series, column, table.name, table.row)
        conversion = units.conversion(column, unit) if unit else None
        if unit and column.endswith("_lpm") and units.is_percent(unit):
            span = mapping.targets[column].span_lpm  # check_unit made sure the mapping gives it
            conversion, unit = units.Linear(span / 100.0), f"% of a {span:g} L/min span"
        if conversion is not None and conversion != units.Linear(1.0):
            values = conversion.apply(values)
            notices.append(f"{table.name}: {column} converted from {unit}")
        frame[column] = values
    return notices


def _looks_like_timestamps(series: pd.Series) -> bool:
    if pd.api.types.is_datetime64_any_dtype(series):
        return True
    if pd.api.types.is_numeric_dtype(series):
        return False
    first = series.dropna()
    if first.empty:
        return False
    sample = pd.to_datetime(first.iloc[:1].astype("string"), format="ISO8601", errors="coerce")
    return bool(sample.notna().all()) and np.isnan(pd.to_numeric(first.iloc[:1], errors="coerce")).all()

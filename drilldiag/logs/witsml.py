"""WITSML 1.4.1 time-indexed ``<logs>`` documents, parsed as a stream with a hardened XML parser.

A WITSML log (the Energistics data object a rig's WITSML server returns) holds its channels in
``<logCurveInfo>`` headers and its rows in ``<logData>``: a ``<mnemonicList>`` and a ``<unitList>`` (one
comma-separated entry per column) and one ``<data>`` element per row. drilldiag reads:

- the first column as the index: a ``date time`` index (ISO-8601 text) or an ``elapsed time`` index
  (numbers in the unit the file states); a depth index is refused ("depth-indexed, not a time log");
- each column's unit from ``<unitList>``, else from its ``<logCurveInfo><unit>``, so that a mapping file
  needs only the channel names (the reader converts Pa, kPa, MPa, bar, psi; m3/s, m3/min, L/min, gpm,
  bbl/min; s, ms, ... onto bar, L/min and s);
- ``nullValue`` (the log's, and each curve's own) and empty cells as missing values;
- one ``<log>`` per file (a document with several is refused: which one the user means is not ours to
  guess).

Hostile XML is refused before anything is expanded: the parser is defusedxml's, with document type
declarations, entities and external references forbidden (a WITSML document needs none of them), so a
billion-laughs or an external-entity file is an error, not a hang or a leak. The parse is incremental
(``iterparse``): each ``<data>`` row is converted and dropped as it arrives, so memory holds the columns
being built, never the document tree.
"""

from __future__ import annotations

import io
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field
from typing import BinaryIO

import defusedxml
import defusedxml.ElementTree as SafeElementTree
import numpy as np
import pandas as pd

from drilldiag.errors import LogError

#: ``indexType`` values of a time log (WITSML 1.4.1 LogIndexType); the depth ones are refused.
TIME_INDEX_TYPES = ("date time", "elapsed time")
DEPTH_INDEX_TYPES = ("measured depth", "vertical depth")
#: Rows converted at once: large enough for vectorised parsing, small enough to bound the buffer.
CHUNK_ROWS = 10_000
#: WITSML unit symbols that drilldiag's unit table spells otherwise.
#: "unitless" is WITSML's word for a column without a unit (a date-time index, a count).
UNIT_ALIASES = {"unitless": ""}


@dataclass
class _Header:
    """What the document says before its rows: index type, null values, curve units."""

    index_type: str = ""
    null_value: str | None = None
    curve_units: dict[str, str] = field(default_factory=dict)
    curve_nulls: dict[str, str] = field(default_factory=dict)
    mnemonics: list[str] = field(default_factory=list)
    units: list[str] = field(default_factory=list)
    logs: int = 0


def read_witsml(source: bytes | BinaryIO, name: str) -> tuple[pd.DataFrame, dict[str, str]]:
    """(table with one column per mnemonic, {mnemonic: unit as written in the file}).

    The index column of a ``date time`` log holds UTC datetimes (parsed from ISO-8601), stated with the
    unit ``iso8601``.
    """
    stream = io.BytesIO(source) if isinstance(source, bytes | bytearray) else source
    header = _Header()
    open_tags: list = []  # the elements enclosing the parser's position, outermost first
    started = False
    columns: list[list[np.ndarray]] = []
    buffer: list[str] = []  # rows' text, parsed CHUNK_ROWS at a time
    rows = 0
    try:
        for event, element in SafeElementTree.iterparse(stream, events=("start", "end"), forbid_dtd=True):
            tag = _local(element.tag)
            if event == "start":
                started = True
                open_tags.append(element)
                if tag == "log":
                    header.logs += 1
                    if header.logs > 1:
                        raise LogError(
                            f"{name}: the document holds more than one <log>; drilldiag reads one log per "
                            "file (export each log on its own)"
                        )
                continue
            open_tags.pop()
            parent = _local(open_tags[-1].tag) if open_tags else ""
            if tag == "data" and parent == "logData":
                if not header.mnemonics:
                    raise LogError(f"{name}: <data> rows come before <mnemonicList> in <logData>")
                buffer.append(_row(element.text, len(header.mnemonics), rows, name))
                rows += 1
                if len(buffer) >= CHUNK_ROWS:
                    _flush(buffer, header, columns, name)
            elif parent == "logData" or tag == "logCurveInfo" or parent == "log":
                _read_header(tag, element, header, name)
            else:
                continue
            # Drop what has been read, so that the tree never holds more than the element being parsed.
            open_tags[-1].remove(element)
    except defusedxml.DefusedXmlException as exc:
        raise LogError(
            f"{name}: refused: the XML declares {type(exc).__name__.removesuffix('Forbidden').lower()} "
            "content (a document type, entities or external references), which a WITSML log never needs "
            "and which can expand without bound or read other files"
        ) from None
    except ElementTree.ParseError as exc:
        if not started:
            raise LogError(f"{name}: the file is empty or is not XML ({_reason(exc)})") from None
        line, column = exc.position
        raise LogError(
            f"{name}: not well-formed XML at line {line}, column {column + 1} ({_reason(exc)}); "
            "was the file cut off while copying?"
        ) from None
    _check(header, rows, name)
    _flush(buffer, header, columns, name)
    joined = {}
    for mnemonic, parts in zip(header.mnemonics, columns, strict=True):
        joined[mnemonic] = np.concatenate(parts)
        parts.clear()  # so that a column's chunks and its joined copy are never all held at once
    frame = pd.DataFrame(joined, copy=False)
    return frame, _units(header)


def _local(tag: str) -> str:
    """An element's name without its namespace ("{http://www.witsml.org/schemas/1series}log" -> "log")."""
    return tag.rsplit("}", 1)[-1]


def _reason(exc: ElementTree.ParseError) -> str:
    return str(exc).split(":", 1)[0]


def _child_text(element, name: str) -> str | None:
    for child in element:
        if _local(child.tag) == name:
            return (child.text or "").strip()
    return None


def _read_header(tag: str, element, header: _Header, name: str) -> None:
    """Record a closed header element: a curve's unit and null value, the row columns and their units,
    the index type and the log's null value. Elements drilldiag does not use are skipped."""
    text = (element.text or "").strip()
    if tag == "logCurveInfo":
        mnemonic = _child_text(element, "mnemonic")
        if not mnemonic:
            raise LogError(f"{name}: a <logCurveInfo> has no <mnemonic>")
        unit = _child_text(element, "unit")
        if unit:
            header.curve_units[mnemonic] = unit
        null = _child_text(element, "nullValue")
        if null:
            header.curve_nulls[mnemonic] = null
    elif tag == "indexType":
        header.index_type = text.lower()
    elif tag == "nullValue":
        header.null_value = text or None
    elif tag == "mnemonicList":
        mnemonics = [m.strip() for m in text.split(",")]
        if len(set(mnemonics)) != len(mnemonics) or not all(mnemonics):
            raise LogError(f"{name}: <mnemonicList> names a column twice or leaves one unnamed: {text!r}")
        header.mnemonics = mnemonics
    elif tag == "unitList":
        header.units = [u.strip() for u in text.split(",")]


def _row(text: str | None, width: int, row: int, name: str) -> str:
    """A <data> row's text, once its number of values is checked (the CSV parser would pad a short row)."""
    text = text or ""
    count = text.count(",") + 1
    if count != width:
        raise LogError(
            f"{name}: data row {row + 1} of <logData> has {count} values, <mnemonicList> names {width}"
        )
    return text


def _flush(buffer: list[str], header: _Header, columns: list[list[np.ndarray]], name: str) -> None:
    """Convert the buffered rows (numbers, or UTC times for a date-time index) with the C CSV parser."""
    if not buffer:
        return
    first_row = sum(len(part) for part in columns[0]) if columns else 0
    if not columns:
        columns.extend([] for _ in header.mnemonics)
    table = pd.read_csv(
        io.StringIO("\n".join(buffer)),
        header=None,
        names=range(len(header.mnemonics)),
        dtype=str,
        keep_default_na=False,
        skipinitialspace=True,
    )
    buffer.clear()
    for c, mnemonic in enumerate(header.mnemonics):
        cells = table[c].str.strip()
        nulls = {header.null_value, header.curve_nulls.get(mnemonic)} - {None}
        missing = np.array((cells == "") | cells.isin(nulls), dtype=bool)
        if c == 0 and header.index_type == "date time":
            columns[c].append(_timestamps(cells, missing, first_row, mnemonic, name))
            continue
        values = np.array(pd.to_numeric(cells.mask(missing), errors="coerce"), dtype=float)
        # A null value matches however the writer spelled the number (-999.25, -999.2500).
        missing |= np.isin(values, [v for v in map(_number, nulls) if v is not None])
        values[missing] = np.nan
        # Text that is no number stays as text, so the reader's check names its rows.
        bad = np.isnan(values) & ~missing & (cells.str.lower() != "nan").to_numpy()
        columns[c].append(np.where(bad, cells.to_numpy(dtype=object), values) if bad.any() else values)


def _timestamps(
    cells: pd.Series, missing: np.ndarray, first_row: int, mnemonic: str, name: str
) -> np.ndarray:
    """ISO-8601 index cells as UTC datetimes (8 bytes a row instead of a Python string); a cell that is no
    timestamp is an error naming its row, as the reader names rows of a text time column."""
    stamps = pd.to_datetime(cells.mask(missing), format="ISO8601", utc=True, errors="coerce")
    bad = np.flatnonzero(stamps.isna().to_numpy() & ~missing)
    if len(bad):
        raise LogError(
            f"{name}: index {mnemonic} of data row {first_row + bad[0] + 1} of <logData> is not an ISO-8601 "
            f"timestamp: {cells.iloc[bad[0]]!r}"
        )
    return stamps.dt.tz_convert(None).to_numpy()  # naive UTC datetime64: 8 bytes a row


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _check(header: _Header, rows: int, name: str) -> None:
    if header.logs == 0:
        raise LogError(f"{name}: no <log> element; drilldiag reads WITSML 1.4.1 <logs> documents")
    if header.index_type in DEPTH_INDEX_TYPES:
        raise LogError(
            f"{name}: the log is depth-indexed ({header.index_type}), not a time log; drilldiag reads "
            f"time-indexed logs ({' or '.join(TIME_INDEX_TYPES)})"
        )
    if header.index_type not in TIME_INDEX_TYPES:
        raise LogError(
            f"{name}: the log's <indexType> is {header.index_type or 'missing'!r}; drilldiag reads "
            f"time-indexed logs ({' or '.join(TIME_INDEX_TYPES)})"
        )
    if not header.mnemonics:
        raise LogError(f"{name}: the log has no <logData> with a <mnemonicList>")
    if rows == 0:
        raise LogError(f"{name}: the log has no data rows (<data> in <logData>)")
    if header.units and len(header.units) != len(header.mnemonics):
        raise LogError(
            f"{name}: <unitList> has {len(header.units)} entries, <mnemonicList> {len(header.mnemonics)}"
        )


def _units(header: _Header) -> dict[str, str]:
    """Each column's unit: the <unitList> entry, else its curve header's; the date-time index as text."""
    out = {}
    for c, mnemonic in enumerate(header.mnemonics):
        unit = (header.units[c] if header.units else "") or header.curve_units.get(mnemonic, "")
        unit = UNIT_ALIASES.get(unit.strip().lower(), unit.strip())
        if c == 0 and header.index_type == "date time":
            unit = "iso8601"
        if unit:
            out[mnemonic] = unit
    return out

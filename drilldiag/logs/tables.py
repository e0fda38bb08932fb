"""Raw tables from CSV, Parquet, LAS 2.0 and WITSML 1.4.1 files, before any renaming or validation.

Each reader returns a :class:`RawTable`: the file's columns as found (numbers where a column is all
numbers), the units the file itself states (LAS curve headers), and how a user counts rows in that format.
Every failure to parse is raised as :class:`~drilldiag.errors.LogError` naming the file and the line.
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

import pandas as pd
import pyarrow.parquet as pq

from drilldiag.errors import LogError
from drilldiag.logs.witsml import read_witsml

FORMATS = (".csv", ".parquet", ".las", ".xml")
_LINE_BREAK = re.compile(r"\r\n|\r|\n")
_OTHER_DELIMITERS = {";": "semicolon", "\t": "tab", "|": "vertical bar"}


@dataclass(frozen=True)
class RawTable:
    """A file's table as read, with the convention for naming its rows in messages."""

    frame: pd.DataFrame
    name: str
    row_style: str  # "csv": data row k is line k+1; "plain": row k; "las" / "witsml": row k of the data
    file_units: dict[str, str] = field(default_factory=dict)
    #: The column the file declares as its time index (a LAS or WITSML index curve), if any.
    time_index: str | None = None
    notices: tuple[str, ...] = ()
    #: Data rows of the file before this table's first (a live monitor reads a growing CSV in pieces).
    row_offset: int = 0

    def row(self, i: int) -> str:
        """Plain words for 0-based data row i (rows are numbered from 1 as in a spreadsheet)."""
        i += self.row_offset
        if self.row_style == "csv":
            return f"row {i + 1} (line {i + 2} of the file)"
        if self.row_style == "las":
            return f"row {i + 1} of the ~A data section"
        if self.row_style == "witsml":
            return f"data row {i + 1} of <logData>"
        return f"row {i + 1}"


def format_of(name: str) -> str:
    suffix = Path(name).suffix.lower()
    if suffix not in FORMATS:
        raise LogError(
            f"{name}: unknown log format '{suffix or '(no extension)'}'; drilldiag reads {', '.join(FORMATS)}"
        )
    return suffix


def read_table(
    data: bytes | BinaryIO,
    name: str,
    *,
    delimiter: str = ",",
    decimal: str = ".",
    row_offset: int = 0,
    skip: Callable[[str], bool] | None = None,
) -> RawTable:
    """Parse ``data`` according to the extension of ``name``; a WITSML file may come as a binary stream.

    ``row_offset``: for a CSV that is a piece of a longer file (its header, then data rows that come after
    ``row_offset`` others), messages count rows and lines of the whole file. ``skip(column)``: columns
    a Parquet file need not decode (the other formats parse them all)."""
    suffix = format_of(name)
    if suffix == ".xml":
        frame, file_units = read_witsml(data, name)
        return RawTable(frame, name, "witsml", file_units, time_index=str(frame.columns[0]))
    if not data.strip():
        raise LogError(f"{name}: the file is empty")
    if suffix == ".parquet":
        return _read_parquet(data, name, skip)
    text = _decode(data, name)
    if suffix == ".las":
        from drilldiag.logs.las import read_las

        las = read_las(text, name)
        return RawTable(las.frame, name, "las", las.file_units, las.time_index, las.notices)
    return RawTable(_read_csv(text, name, delimiter, decimal, row_offset), name, "csv", row_offset=row_offset)


def _decode(data: bytes, name: str) -> str:
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise LogError(
            f"{name}: not a UTF-8 text file (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
            "is it binary, or a Parquet file with the wrong extension?"
        ) from None
    if "\x00" in text:
        raise LogError(f"{name}: holds NUL bytes, so it is binary, not a text log")
    return text


def _read_parquet(data: bytes, name: str, skip: Callable[[str], bool] | None = None) -> RawTable:
    try:
        frame = _parquet_by_column(data, skip)
    except Exception as exc:  # pyarrow raises many types for a damaged file; all mean "cannot read"
        raise LogError(f"{name}: not a readable Parquet file ({type(exc).__name__}: {exc})") from None
    frame.columns = [str(c).strip() for c in frame.columns]
    _check_header(list(frame.columns), name)
    if frame.empty:
        raise LogError(f"{name}: the file has columns but no data rows")
    return RawTable(frame.reset_index(drop=True), name, "plain")


def _parquet_by_column(data: bytes, skip: Callable[[str], bool] | None = None) -> pd.DataFrame:
    """``pandas.read_parquet``, one column at a time: Arrow decodes into its own memory pool and keeps
    what it took there, so a whole table at once (about 3× the frame: 0.45 GB for a day at 10 Hz) would
    stay held beside the frame; a column at a time it is one column's worth. Columns that ``skip``
    names are not decoded."""
    schema = pq.read_schema(io.BytesIO(data))
    index = {c for c in (schema.pandas_metadata or {}).get("index_columns", []) if isinstance(c, str)}
    wanted = [c for c in schema.names if c not in index and not (skip and skip(c))]
    pieces = [pd.read_parquet(io.BytesIO(data), columns=[c]) for c in wanted]
    if not pieces:
        return pd.read_parquet(io.BytesIO(data))
    return pd.DataFrame({p.columns[0]: p.iloc[:, 0] for p in pieces}, copy=False)


def _check_header(names: list[str], name: str) -> None:
    for k, column in enumerate(names, start=1):
        if not column:
            raise LogError(f"{name}: column {k} of the header has no name")
    seen: set[str] = set()
    for column in names:
        if column in seen:
            raise LogError(f"{name}: column '{column}' appears twice in the header")
        seen.add(column)


def _read_csv(text: str, name: str, delimiter: str, decimal: str, row_offset: int = 0) -> pd.DataFrame:
    ends_with_newline = text.endswith(("\n", "\r"))
    # Only \n and \r end a line, as for the CSV parser (str.splitlines would also split at \x1c, \x85...).
    stripped = text.rstrip(" \t\r\n")
    if not stripped:
        raise LogError(f"{name}: the file holds only blank lines")
    lines = _LINE_BREAK.split(stripped)
    header = next(csv.reader([lines[0]], delimiter=delimiter))
    names = [h.strip() for h in header]
    if len(names) < 2:
        hint = next(
            (
                f" it seems to use the {w} ({d!r}) as delimiter;"
                for d, w in _OTHER_DELIMITERS.items()
                if d in lines[0]
            ),
            "",
        )
        raise LogError(
            f"{name}: the header (line 1) has a single column;{hint} drilldiag expects columns separated by "
            f"{delimiter!r} (a mapping file's [csv] delimiter can say otherwise)"
        )
    _check_header(names, name)
    if len(lines) < 2:
        raise LogError(f"{name}: the file has a header but no data rows")
    _check_field_counts(lines, len(names), name, delimiter, ends_with_newline, row_offset)
    try:
        frame = pd.read_csv(
            io.StringIO("\n".join(lines)),
            sep=delimiter,
            decimal=decimal,
            skip_blank_lines=False,
            skipinitialspace=True,
            low_memory=False,
        )
    except Exception as exc:  # the C parser's errors (quoting, overflow) all mean "cannot parse"
        raise LogError(f"{name}: cannot parse as CSV ({type(exc).__name__}: {exc})") from None
    frame.columns = names
    return frame


def _check_field_counts(
    lines: list[str], width: int, name: str, delimiter: str, ends_clean: bool, row_offset: int = 0
) -> None:
    """Every data line must have the header's number of fields; a short last line means a cut-off file."""
    if '"' in "".join(lines):
        counts = [len(r) for r in csv.reader(lines, delimiter=delimiter)]
    else:
        counts = [line.count(delimiter) + 1 for line in lines]
    for k, count in enumerate(counts[1:], start=2):
        if count == width:
            continue
        line, row = k + row_offset, k - 1 + row_offset
        if k == len(lines) and count < width and not ends_clean:
            raise LogError(
                f"{name}: the last line (line {line}, data row {row}) is cut off: {count} of {width} fields; "
                "was the file truncated while copying?"
            )
        if not lines[k - 1].strip():
            raise LogError(f"{name}: line {line} (data row {row}) is empty")
        raise LogError(f"{name}: line {line} (data row {row}) has {count} fields, the header has {width}")

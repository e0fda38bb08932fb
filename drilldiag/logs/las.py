"""LAS 2.0 (and plain LAS 3.0) time-indexed logs, read through lasio.

The first curve of a LAS file is its index. drilldiag reads time-indexed logs only:

- the index is time when its mnemonic is ETIM, TIME, TIM or DATE, or its unit is a time unit (s, ms,
  min, h, d); a ``DATE`` curve of text dates followed by a ``TIME`` curve of text times of day is joined
  into one timestamp index (``DATE TIME``, ISO-8601); the index becomes ``time_s`` unless a mapping says
  otherwise;
- a depth index (m, ft, or DEPT, DEPTH, MD, TVD) is refused with a clear error;
- the NULL value of the ~Well section becomes NaN (a gap); curve units from ~Curve are returned so that
  the reader converts them;
- a wrapped file (``WRAP. YES``, one index value per line and its values on the next lines) is read,
  and said so;
- LAS 3.0 is read only where lasio reads it whole: space-delimited, one data section; a file with another
  delimiter, or a curve that reads no value, is refused (lasio would misplace its values).
"""

from __future__ import annotations

import contextlib
import io
import logging
from dataclasses import dataclass

import lasio
import pandas as pd

from drilldiag.errors import LogError
from drilldiag.logs import units

_DEPTH_UNITS = {"m", "ft", "f", "feet", "meter", "meters", "metre", "metres"}


@dataclass(frozen=True)
class LasTable:
    """A LAS file's curves as read, with their units, the time index's column and what was done."""

    frame: pd.DataFrame
    file_units: dict[str, str]
    time_index: str | None
    notices: tuple[str, ...]


def read_las(text: str, name: str) -> LasTable:
    """Parse a LAS file; see the module docstring for the rules."""
    header = _lasio_read(text, name, ignore_data=True)  # the headers first: what to expect of the data
    version = _header_value(header.version, "VERS") or "2.0"
    if version.startswith("3"):
        delimiter = (_header_value(header.version, "DLM") or "SPACE").upper()
        if delimiter != "SPACE":
            raise LogError(
                f"{name}: LAS {version} with the {delimiter} delimiter is not read (lasio reads LAS 3.0 only "
                "space-delimited); save the log as LAS 2.0 or CSV"
            )
    if not header.curves:
        raise LogError(f"{name}: the LAS file declares no curves (~Curve section)")
    index = header.curves[0]
    index_unit = units.normalize(index.unit or "")
    if index_unit in _DEPTH_UNITS or index.mnemonic.upper() in {"DEPT", "DEPTH", "MD", "TVD"}:
        raise LogError(
            f"{name}: the LAS index curve '{index.mnemonic}' is depth ({index.unit or 'no unit'}); drilldiag "
            "reads time-indexed logs (index in s, ms, min, h or d, or DATE and TIME text)"
        )
    wrapped = (_header_value(header.version, "WRAP") or "NO").upper().startswith("Y")
    if not wrapped:
        _check_data_lines(text, len(header.curves), name)
    las = _lasio_read(text, name)
    frame = las.df().reset_index()
    frame.columns = [str(c).strip() for c in frame.columns]
    if frame.empty:
        raise LogError(f"{name}: the LAS file has no data rows (~A section)")
    empty = [c for c in frame.columns if frame[c].isna().all()]
    if version.startswith("3") and empty:
        raise LogError(
            f"{name}: LAS {version}: curve '{empty[0]}' reads no value (lasio reads LAS 3.0 only partly); "
            "save the log as LAS 2.0 or CSV"
        )
    file_units = {c.mnemonic.strip(): (c.unit or "").strip() for c in las.curves if (c.unit or "").strip()}
    notices = []
    if wrapped:
        notices.append(f"{name}: wrapped LAS (WRAP. YES) read: each index value and the lines after it")
    time_index = _time_index(frame, index.mnemonic.strip(), index_unit, file_units)
    if time_index == DATE_TIME:
        frame[DATE_TIME] = (
            frame["DATE"].astype("string").str.strip() + "T" + frame["TIME"].astype("string").str.strip()
        )
        file_units[DATE_TIME] = "iso8601"
        notices.append(f"{name}: the DATE and TIME curves joined into one timestamp index")
    return LasTable(frame, file_units, time_index, tuple(notices))


#: The index made of a text DATE curve and a text TIME curve (time of day).
DATE_TIME = "DATE TIME"
_TIME_MNEMONICS = {"ETIM", "TIME", "TIM", "DATE"}


def _time_index(frame: pd.DataFrame, mnemonic: str, unit: str, file_units: dict[str, str]) -> str | None:
    """The column that is the log's time, or None when the index does not say it is time."""
    text = not pd.api.types.is_numeric_dtype(frame[mnemonic])
    if mnemonic.upper() == "DATE" and text and len(frame.columns) > 1 and frame.columns[1].upper() == "TIME":
        return DATE_TIME
    if mnemonic.upper() in _TIME_MNEMONICS or units.conversion("time_s", unit) is not None:
        return mnemonic
    return None


def _check_data_lines(text: str, n_curves: int, name: str) -> None:
    """Each line of an unwrapped ~A section has one value per curve; a short last line is a cut-off file."""
    lines = text.splitlines()
    start = next((k for k, line in enumerate(lines) if line.lstrip().upper().startswith("~A")), None)
    if start is None:
        return
    rows = [(k, line) for k, line in enumerate(lines[start + 1 :], start=start + 2) if line.strip()]
    rows = [(k, line) for k, line in rows if not line.lstrip().startswith("#")]
    for row, (k, line) in enumerate(rows, start=1):
        count = len(line.split())
        if count != n_curves:
            cut = " (the file seems cut off)" if row == len(rows) and count < n_curves else ""
            raise LogError(
                f"{name}: line {k} of the file (row {row} of the ~A data section) has {count} values, "
                f"~Curve declares {n_curves}{cut}"
            )


def _lasio_read(text: str, name: str, **options) -> lasio.LASFile:
    try:
        with _quiet_lasio():
            return lasio.read(io.StringIO(text), ignore_header_errors=False, **options)
    except Exception as exc:  # lasio raises many types for a malformed file; all mean "cannot read"
        raise LogError(f"{name}: not a readable LAS file ({type(exc).__name__}: {exc})") from None


def _header_value(section, mnemonic: str) -> str | None:
    return str(section[mnemonic].value).strip() if mnemonic in section else None


@contextlib.contextmanager
def _quiet_lasio():
    """lasio logs its reading choices (e.g. the engine for a wrapped file); the notices say what counts."""
    logger = logging.getLogger("lasio")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)

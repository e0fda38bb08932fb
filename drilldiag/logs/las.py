"""LAS 2.0 time-indexed logs, read through lasio.

The first curve of a LAS file is its index. drilldiag reads time-indexed logs only: an index curve in
time units (s, ms, min, h) becomes a channel named as in the file, to be mapped onto ``time_s``; a depth
index (m, ft) is refused with a clear error. The NULL value of the ~Well section becomes NaN (a gap).
Curve units from the ~Curve section are returned so that the reader converts them.
"""

from __future__ import annotations

import io

import lasio
import pandas as pd

from drilldiag.errors import LogError
from drilldiag.logs import units

_DEPTH_UNITS = {"m", "ft", "f", "feet", "meter", "meters", "metre", "metres"}


def read_las(text: str, name: str) -> tuple[pd.DataFrame, dict[str, str]]:
    """(table with one column per curve, {curve mnemonic: unit as written in the file})."""
    try:
        las = lasio.read(io.StringIO(text), ignore_header_errors=False)
    except Exception as exc:  # lasio raises many types for a malformed file; all mean "cannot read"
        raise LogError(f"{name}: not a readable LAS file ({type(exc).__name__}: {exc})") from None
    if not las.curves:
        raise LogError(f"{name}: the LAS file declares no curves (~Curve section)")
    index = las.curves[0]
    index_unit = units.normalize(index.unit or "")
    if index_unit in _DEPTH_UNITS or index.mnemonic.upper() in {"DEPT", "DEPTH", "MD", "TVD"}:
        raise LogError(
            f"{name}: the LAS index curve '{index.mnemonic}' is depth ({index.unit or 'no unit'}); drilldiag "
            "reads time-indexed logs (index in s, ms, min or h)"
        )
    frame = las.df().reset_index()
    frame.columns = [str(c).strip() for c in frame.columns]
    if frame.empty:
        raise LogError(f"{name}: the LAS file has no data rows (~A section)")
    file_units = {c.mnemonic.strip(): (c.unit or "").strip() for c in las.curves if (c.unit or "").strip()}
    return frame, file_units

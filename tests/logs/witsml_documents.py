"""WITSML 1.4.1 ``<logs>`` documents written from canonical tables, for the reader's tests and benchmark."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

NAMESPACE = "http://www.witsml.org/schemas/1series"


def witsml_document(
    frame: pd.DataFrame,
    mnemonics: Mapping[str, str],
    units: Mapping[str, str],
    *,
    index_type: str = "date time",
    start: str = "2019-03-04T05:06:07.000Z",
    null_value: str = "-999.25",
    curve_nulls: Mapping[str, str] | None = None,
    unit_list: bool = True,
    extra_logs: int = 0,
) -> str:
    """A document with one log (plus ``extra_logs`` copies) of ``frame``'s columns.

    ``mnemonics`` renames canonical columns to the file's channel names; ``units`` gives each file channel's
    unit symbol and the factor it is written with: ``{"SPPA": ("Pa", 1e5)}`` writes bar values as Pa. A
    ``date time`` index is written as ISO-8601 text from ``start`` + time_s; NaN cells as ``null_value``.
    """
    names = [mnemonics.get(c, c) for c in frame.columns]
    scale = {n: units.get(n, ("", 1.0))[1] for n in names}
    unit_of = {n: units.get(n, ("", 1.0))[0] for n in names}
    index = names[0]
    rows = []
    t0 = pd.Timestamp(start)
    for values in frame.itertuples(index=False):
        cells = []
        for n, v in zip(names, values, strict=True):
            if n == index and index_type == "date time":
                cells.append((t0 + pd.Timedelta(seconds=float(v))).strftime("%Y-%m-%dT%H:%M:%S.%fZ"))
            elif isinstance(v, float) and np.isnan(v):
                cells.append(null_value)
            else:
                cells.append(repr(float(v) * scale[n]))
        rows.append(f"      <data>{','.join(cells)}</data>")
    curves = "\n".join(_curve(n, unit_of[n], (curve_nulls or {}).get(n)) for n in names)
    unit_line = f"      <unitList>{','.join(unit_of[n] or 'unitless' for n in names)}</unitList>\n"
    log = (
        '  <log uidWell="W-1" uidWellbore="B-1" uid="L-1">\n'
        "    <nameWell>Test well</nameWell>\n    <nameWellbore>Test bore</nameWellbore>\n"
        "    <name>Surface data</name>\n"
        f"    <indexType>{index_type}</indexType>\n    <indexCurve>{index}</indexCurve>\n"
        f"    <nullValue>{null_value}</nullValue>\n{curves}\n    <logData>\n"
        f"      <mnemonicList>{','.join(names)}</mnemonicList>\n{unit_line if unit_list else ''}"
        + "\n".join(rows)
        + "\n    </logData>\n  </log>\n"
    )
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<logs xmlns="{NAMESPACE}" version="1.4.1.1">\n' + log * (1 + extra_logs) + "</logs>\n"
    )


def _curve(name: str, unit: str, null: str | None) -> str:
    null_line = f"<nullValue>{null}</nullValue>" if null else ""
    return (
        f'    <logCurveInfo uid="{name}"><mnemonic>{name}</mnemonic><unit>{unit or "unitless"}</unit>'
        f"{null_line}<typeLogData>double</typeLogData></logCurveInfo>"
    )


def rig_names(n_annulus: int) -> dict[str, str]:
    """Service-company style mnemonics for the canonical columns."""
    names = {
        "time_s": "TIME",
        "q_p_lpm": "MFIA",
        "q_bpp_lpm": "BPPF",
        "u_c_pct": "CHKO",
        "p_p_bar": "SPPA",
        "p_c_bar": "CHKP",
        "q_c_lpm": "MFOA",
        "p_d_bar": "BITP",
    }
    names.update({f"p_a{i}_bar": f"APWD{i}" for i in range(1, n_annulus + 1)})
    return names


def si_units(names: Sequence[str]) -> dict[str, tuple[str, float]]:
    """SI units as a WITSML server writes them: pressures in Pa, flows in m3/s, opening in %."""
    out: dict[str, tuple[str, float]] = {}
    for n in names:
        if n.startswith(("SPPA", "CHKP", "BITP", "APWD")):
            out[n] = ("Pa", 1e5)
        elif n.startswith(("MFIA", "MFOA", "BPPF")):
            out[n] = ("m3/s", 1.0 / 60000.0)
        elif n == "CHKO":
            out[n] = ("%", 1.0)
    return out

"""Reading a large WITSML 1.4.1 log: speed and peak memory of the incremental parse.

Run: ``.venv/bin/python -m benchmarks bench_witsml``. Writes a ~200 MB time log (10 Hz, 12 channels, SI
units, ISO-8601 index, a null value now and then) to a temporary folder, then reads it in a fresh process
with ``read_witsml`` and with ``read_log`` and reports the wall time and the process's peak resident
memory above what the interpreter and its imports hold (``ru_maxrss``), beside the size of the table built.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

TARGET_MB = 200
CHUNK = 100_000
COLUMNS = ("SPPA", "CHKP", "BITP", "APWD1", "APWD2", "APWD3", "APWD4", "MFIA", "MFOA", "BPPF", "CHKO")

_MEASURE = """
import json, resource, sys, time
from drilldiag.logs import read_log
from drilldiag.logs.mapping import parse_mapping
from drilldiag.logs.witsml import read_witsml
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
path, how = sys.argv[1], sys.argv[2]
t0 = time.perf_counter()
if how == "read_witsml":
    with open(path, "rb") as f:
        frame, _ = read_witsml(f, path)
else:
    names = dict(time_s="TIME", q_p_lpm="MFIA", q_bpp_lpm="BPPF", u_c_pct="CHKO", p_p_bar="SPPA",
                 p_c_bar="CHKP", q_c_lpm="MFOA", p_d_bar="BITP",
                 **{f"p_a{i}_bar": f"APWD{i}" for i in range(1, 5)})
    frame = read_log(path, mapping=parse_mapping({"columns": names}, "rig.toml")).frame
seconds = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"seconds": seconds, "rows": len(frame), "extra_rss_mb": (peak - base) / 1024,
                  "table_mb": frame.memory_usage(deep=True).sum() / 2**20}))
"""


def write_document(path: Path, target_mb: float = TARGET_MB) -> int:
    """A WITSML document of about ``target_mb``; returns its number of rows."""
    rng = np.random.default_rng(0)
    header = (
        '<?xml version="1.0" encoding="UTF-8"?>\n<logs xmlns="http://www.witsml.org/schemas/1series" '
        'version="1.4.1.1">\n<log uid="L"><indexType>date time</indexType><indexCurve>TIME</indexCurve>'
        "<nullValue>-999.25</nullValue>\n"
        + "".join(f"<logCurveInfo><mnemonic>{c}</mnemonic></logCurveInfo>\n" for c in ("TIME", *COLUMNS))
        + f"<logData><mnemonicList>TIME,{','.join(COLUMNS)}</mnemonicList>\n"
        f"<unitList>unitless,{','.join(['Pa'] * 7 + ['m3/s'] * 3 + ['%'])}</unitList>\n"
    )
    scale = np.array([40e5, 10e5, 35e5, 18e5, 16e5, 14e5, 12e5, 0.02, 0.02, 0.0, 30.0])
    rows = 0
    start = np.datetime64("2019-03-04T05:06:07.000")
    with path.open("w", encoding="utf-8") as f:
        f.write(header)
        while f.tell() < target_mb * 2**20:
            values = scale * (1.0 + 0.01 * rng.standard_normal((CHUNK, len(COLUMNS))))
            frame = pd.DataFrame(values, columns=COLUMNS)
            frame.iloc[::997, 1] = -999.25
            stamps = start + (rows + np.arange(CHUNK)) * np.timedelta64(100, "ms")
            frame.insert(0, "TIME", np.char.add(np.datetime_as_string(stamps, unit="ms"), "Z"))
            lines = frame.to_csv(header=False, index=False, float_format="%.7g").splitlines()
            f.write("".join(f"<data>{line}</data>\n" for line in lines))
            rows += CHUNK
        f.write("</logData></log></logs>\n")
    return rows


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "large.xml"
        rows = write_document(path)
        size_mb = path.stat().st_size / 2**20
        print(f"WITSML document: {size_mb:.0f} MB, {rows} rows (10 Hz, {rows / 36000:.1f} h), 12 channels")
        for how in ("read_witsml", "read_log"):
            out = subprocess.run(
                [sys.executable, "-c", _MEASURE, str(path), how], capture_output=True, text=True, check=True
            )
            r = json.loads(out.stdout)
            print(
                f"  {how:<11}  {r['seconds']:6.1f} s  {size_mb / r['seconds']:5.1f} MB/s  peak memory "
                f"+{r['extra_rss_mb']:.0f} MB for a {r['table_mb']:.0f} MB table ({r['rows']} rows)"
            )


if __name__ == "__main__":
    main()

"""Reading speed: one hour of 10 Hz flow-loop log (36 000 rows, 12 canonical + 1 ref_ column)."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from drilldiag.logs import columns, read_log


def _hour_log(period_s: float = 0.1, seconds: float = 3600.0) -> pd.DataFrame:
    rng = np.random.default_rng(0)
    n = round(seconds / period_s)
    frame = {columns.TIME: np.arange(n) * period_s}
    for name, level, noise in [
        (columns.PUMP_FLOW, 1200, 2),
        (columns.BACKPRESSURE_PUMP_FLOW, 0, 0),
        (columns.CHOKE_OPENING, 30, 0.1),
        (columns.PUMP_PRESSURE, 40, 0.05),
        (columns.CHOKE_PRESSURE, 10, 0.05),
        (columns.CHOKE_FLOW, 1200, 2),
        (columns.BIT_PRESSURE, 35, 0.05),
        *((columns.annulus_pressure(i), 20 - 2 * i, 0.05) for i in range(1, 5)),
    ]:
        frame[name] = level + noise * rng.standard_normal(n)
    frame["ref_q_loss_lpm"] = np.zeros(n)
    return pd.DataFrame(frame)


def _best_of(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    frame = _hour_log()
    with tempfile.TemporaryDirectory() as tmp:
        csv, parquet = Path(tmp) / "hour.csv", Path(tmp) / "hour.parquet"
        frame.to_csv(csv, index=False)
        frame.to_parquet(parquet, index=False)
        jittered = frame.copy()
        jittered[columns.TIME] += np.random.default_rng(1).uniform(-0.02, 0.02, len(frame))
        jittered.loc[5000:5010, columns.PUMP_PRESSURE] = np.nan
        jittered_path = Path(tmp) / "jittered.parquet"
        jittered.to_parquet(jittered_path, index=False)
        sizes = csv.stat().st_size / 1e6, parquet.stat().st_size / 1e6
        print(f"rows {len(frame)}; CSV {sizes[0]:.1f} MB, Parquet {sizes[1]:.1f} MB")
        for label, path in [
            ("CSV", csv),
            ("Parquet", parquet),
            ("Parquet, jittered + gap (resampled)", jittered_path),
        ]:
            print(f"read_log 1 h {label}: {_best_of(lambda p=path: read_log(p)) * 1e3:.0f} ms (best of 3)")

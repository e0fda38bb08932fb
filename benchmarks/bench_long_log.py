"""End to end on a long log: `drilldiag diagnose` of the bundled incident-free hour tiled to H hours.

Run: ``DRILLDIAG_BENCH_HOURS=24 .venv/bin/python -m benchmarks bench_long_log`` (default 2 hours; the log
and the timing go to a temporary folder, or to DRILLDIAG_BENCH_DIR), or ``DRILLDIAG_BENCH_LOG=DAY.parquet``
to diagnose a log of your own (a simulated day, calibrated on its first 600 s). Prints wall time, CPU time
and peak RSS of the command (GNU time -v) and, measured in the same run, the t-GLRT's vectorised-log bound
for that log at N_D (bench_statistics' bound: N(N+1)/2 logarithms per sample, one core), with wall and
CPU against it. The goals (issue 17): wall ≤ 6 × bound, peak RSS ≤ 1 GB and not growing with the log's
hours. On a shared machine wall time measures the neighbours too: CPU / bound is the figure to compare.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks.bench_statistics import _log_bound_seconds
from drilldiag.pipeline.settings import DiagnoserSettings

SAMPLE = Path(__file__).resolve().parent.parent / "sample_data" / "incident_free_1h.parquet"


def tiled(hours: int, folder: Path) -> Path:
    """The incident-free hour repeated ``hours`` times, time running on."""
    frame = pd.read_parquet(SAMPLE)
    t = frame["time_s"].to_numpy()
    span = t[-1] - t[0] + float(np.median(np.diff(t)))
    parts = [frame.assign(time_s=t + h * span) for h in range(hours)]
    path = folder / f"incident_free_{hours}h.parquet"
    pd.concat(parts, ignore_index=True).to_parquet(path)
    return path


def _gnu_time(report: str, label: str) -> str:
    return re.search(rf"{re.escape(label)}: (.+)", report).group(1).strip()


def main() -> None:
    own = os.environ.get("DRILLDIAG_BENCH_LOG")
    if own:
        log = Path(own)
    else:
        folder = Path(os.environ.get("DRILLDIAG_BENCH_DIR") or tempfile.mkdtemp(prefix="bench-long-"))
        folder.mkdir(parents=True, exist_ok=True)
        log = tiled(int(os.environ.get("DRILLDIAG_BENCH_HOURS", "2")), folder)
    drilldiag = Path(sys.executable).with_name("drilldiag")
    command = ["/usr/bin/time", "-v", str(drilldiag), "diagnose", str(log), "--calibration", "0:600"]
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    time_s = pd.read_parquet(log, columns=["time_s"])["time_s"].to_numpy()
    rows, hours = len(time_s), (time_s[-1] - time_s[0]) / 3600
    bound = _log_bound_seconds(DiagnoserSettings().window_detection, rows)
    wall = _gnu_time(done.stderr, "Elapsed (wall clock) time (h:mm:ss or m:ss)")
    parts = [float(p) for p in wall.split(":")]
    wall_s = sum(p * 60**i for i, p in enumerate(reversed(parts)))
    cpu_s = float(_gnu_time(done.stderr, "User time (seconds)")) + float(
        _gnu_time(done.stderr, "System time (seconds)")
    )
    rss_mb = int(_gnu_time(done.stderr, "Maximum resident set size (kbytes)")) / 1024
    print(
        f"diagnose {log.name}, {hours:.1f} h ({rows} rows): wall {wall_s:.1f} s, CPU {cpu_s:.1f} s, "
        f"peak RSS {rss_mb:.0f} MB (goal <= 1024); t-GLRT log bound (N_D, 1 core) {bound:.1f} s; "
        f"wall / bound = {wall_s / bound:.1f}, CPU / bound = {cpu_s / bound:.1f} (goal <= 6)"
    )


if __name__ == "__main__":
    main()

"""End to end on a long log: `drilldiag diagnose` of a day at 10 Hz, tiled or simulated.

Run: ``DRILLDIAG_BENCH_HOURS=24 .venv/bin/python -m benchmarks bench_long_log`` (default 2 hours).

- The log (``DRILLDIAG_BENCH_LOG`` chooses):
  - ``tiled`` (default): the bundled incident-free hour repeated H times, time running on (its seams
    alarm for a few minutes an hour: the localization GLRT runs there);
  - ``simulated``: a busy day from the project's simulator (:func:`simulated`: a pump or choke change
    every 3-7 minutes, two connections an hour, the one-hour temperature swing, and five incidents of
    ten minutes, one of each type), cached under the scenario's hash, so that a rerun reads it back
    instead of simulating again (about 7 CPU-minutes for a day);
  - any other value: the path of a log of your own, calibrated on its first 600 s.
  The files go to DRILLDIAG_BENCH_DIR (default: the system's temporary folder, drilldiag-bench/).
- What it prints: wall time, CPU time (user + sys) and peak RSS of the command (GNU time -v) and,
  measured in the same run, the t-GLRT's vectorised-log bound for that log at N_D (bench_statistics'
  bound: N(N+1)/2 logarithms per sample, one core), in wall and in CPU time, with the command's wall
  against the first and its CPU against the second. The goals (issue 17):
  wall ≤ 6 × bound, peak RSS ≤ 1 GB and not growing with the log's hours. On a shared machine wall
  time measures the neighbours too: CPU / bound is the figure to compare.
- ``DRILLDIAG_BENCH_STAGES=1``: also the CPU and wall time of each stage (:func:`stage_times`: the same
  run in this process, timed at the diagnoser's progress reports).
"""

from __future__ import annotations

import hashlib
import os
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks.bench_statistics import _log_bound_seconds
from drilldiag.pipeline.settings import DiagnoserSettings

SAMPLE = Path(__file__).resolve().parent.parent / "sample_data" / "incident_free_1h.parquet"
CALIBRATION = (0.0, 600.0)
#: The stages drilldiag.pipeline.chunked runs chunk by chunk, each reporting at the end of its part.
CHUNKED_STAGES = frozenset({"reference tracking", "whitening", "detection GLRTs", "localization GLRTs"})


def tiled(hours: int, folder: Path) -> Path:
    """The incident-free hour repeated ``hours`` times, time running on."""
    frame = pd.read_parquet(SAMPLE)
    t = frame["time_s"].to_numpy()
    span = t[-1] - t[0] + float(np.median(np.diff(t)))
    parts = [frame.assign(time_s=t + h * span) for h in range(hours)]
    path = folder / f"incident_free_{hours}h.parquet"
    pd.concat(parts, ignore_index=True).to_parquet(path)
    return path


def simulated(hours: int, folder: Path, seed: int = 24) -> Path:
    """A busy day of ``hours`` from the simulator with one incident of each type (simulated once: the
    file is named by the scenario's hash and read back when it exists)."""
    from drilldiag.simulate import Incident
    from drilldiag.simulate.busy import BusyProfile, busy_schedule
    from drilldiag.simulate.run import simulate, write_log

    duration = hours * 3600.0
    scenario, _ = busy_schedule(BusyProfile(duration_s=duration), seed, name="busy_day")
    # Ten minutes each, spread over the day (fractions of it), at sizes the detector sees.
    incidents = (
        Incident("lost_circulation", 0.15, 0, 250.0, position=2, ramp_s=30.0),
        Incident("washout", 0.35, 0, 150.0, position=3, ramp_s=60.0),
        Incident("pack_off", 0.55, 0, 0.5, position=2, ramp_s=30.0),
        Incident("bit_plugging", 0.7, 0, 0.3, ramp_s=30.0),
        Incident("gas_influx", 0.85, 0, 100.0, ramp_s=5.0),
    )
    placed = tuple(
        replace(i, start_s=i.start_s * duration, end_s=i.start_s * duration + 600.0) for i in incidents
    )
    scenario = replace(scenario, incidents=placed)
    key = hashlib.sha256(repr(scenario).encode()).hexdigest()[:12]
    path = folder / f"busy_day_{hours}h_{key}.parquet"
    if not path.exists():
        write_log(simulate(scenario), path)
    return path


def _gnu_time(report: str, label: str) -> str:
    return re.search(rf"{re.escape(label)}: (.+)", report).group(1).strip()


def stage_times(log_path: Path) -> list[tuple[str, float, float]]:
    """(stage, CPU-s, wall-s) of ``drilldiag diagnose LOG --calibration 0:600`` run in this process:
    reading, calibration, then each stage the diagnoser reports (drilldiag.pipeline.progress), then
    the events table the command prints. CPU counts every thread of the process.

    A stage that the chunked run does chunk by chunk reports at the *end* of each chunk's part (and
    within it): the time since the last report is that stage's. Any other stage reports at its start
    (and within it): the time up to its first report is the previous stage's. Each stage's chunks are
    summed into one row."""
    from drilldiag.logs import read_log
    from drilldiag.memory import keep_large_arrays_mapped, release_freed_memory
    from drilldiag.pipeline.diagnoser import Diagnoser
    from drilldiag.pipeline.report import events_table
    from drilldiag.well import load_well

    totals: dict[str, list[float]] = {}
    clock = [time.process_time(), time.perf_counter(), "reading"]

    def mark(name: str) -> None:
        cpu, wall = time.process_time(), time.perf_counter()
        stage = name if name in CHUNKED_STAGES else clock[2]
        spent = totals.setdefault(stage, [0.0, 0.0])
        spent[0] += cpu - clock[0]
        spent[1] += wall - clock[1]
        clock[:] = [cpu, wall, name]

    keep_large_arrays_mapped()
    well = load_well(None)
    log = read_log(str(log_path), well=well)
    log = replace(log, frame=log.frame.drop(columns=list(log.reference_columns())))
    release_freed_memory()
    mark("calibration")
    diagnoser = Diagnoser(well, DiagnoserSettings())
    calibration = diagnoser.calibrate(log, CALIBRATION)
    diagnosis = diagnoser.run(log, calibration, lambda _, stage: mark(stage))
    mark("events table")
    events_table(diagnosis.events)
    mark("end")
    return [(stage, cpu, wall) for stage, (cpu, wall) in totals.items()]


def main() -> None:
    choice = os.environ.get("DRILLDIAG_BENCH_LOG", "tiled")
    hours = int(os.environ.get("DRILLDIAG_BENCH_HOURS", "2"))
    folder = Path(os.environ.get("DRILLDIAG_BENCH_DIR") or Path(tempfile.gettempdir()) / "drilldiag-bench")
    folder.mkdir(parents=True, exist_ok=True)
    if choice == "tiled":
        log = tiled(hours, folder)
    elif choice == "simulated":
        log = simulated(hours, folder)
    else:
        log = Path(choice)
    drilldiag = Path(sys.executable).with_name("drilldiag")
    interval = f"{CALIBRATION[0]:g}:{CALIBRATION[1]:g}"
    command = ["/usr/bin/time", "-v", str(drilldiag), "diagnose", str(log), "--calibration", interval]
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    time_s = pd.read_parquet(log, columns=["time_s"])["time_s"].to_numpy()
    rows, span_h = len(time_s), (time_s[-1] - time_s[0]) / 3600
    window = DiagnoserSettings().window_detection
    # In CPU time as well as wall: on a loaded machine the wall bound counts the neighbours too.
    bound, bound_cpu = (
        _log_bound_seconds(window, rows, clock=c) for c in (time.perf_counter, time.process_time)
    )
    wall = _gnu_time(done.stderr, "Elapsed (wall clock) time (h:mm:ss or m:ss)")
    parts = [float(p) for p in wall.split(":")]
    wall_s = sum(p * 60**i for i, p in enumerate(reversed(parts)))
    cpu_s = float(_gnu_time(done.stderr, "User time (seconds)")) + float(
        _gnu_time(done.stderr, "System time (seconds)")
    )
    rss_mb = int(_gnu_time(done.stderr, "Maximum resident set size (kbytes)")) / 1024
    print(
        f"diagnose {log.name}, {span_h:.1f} h ({rows} rows): wall {wall_s:.1f} s, CPU {cpu_s:.1f} s, "
        f"peak RSS {rss_mb:.0f} MB (goal <= 1024); t-GLRT log bound (N_D, 1 core) {bound:.1f} s wall, "
        f"{bound_cpu:.1f} CPU-s; wall / bound = {wall_s / bound:.1f}, CPU / CPU bound = "
        f"{cpu_s / bound_cpu:.1f} (goal <= 6); load average {os.getloadavg()[0]:.1f}"
    )
    print(done.stdout.strip())
    if os.environ.get("DRILLDIAG_BENCH_STAGES"):
        print(f"{'stage':24s} {'CPU-s':>8s} {'wall-s':>8s}")
        for stage, cpu, elapsed in stage_times(log):
            print(f"{stage:24s} {cpu:8.2f} {elapsed:8.2f}")


if __name__ == "__main__":
    main()

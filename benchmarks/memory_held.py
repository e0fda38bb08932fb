"""Where a batch run's bytes per row go: what the log and the finished Diagnosis hold (per column), and
the transient of each step after the decisions (traced by ``tracemalloc``, which sees numpy's arrays).

Run: ``.venv/bin/python -m benchmarks.memory_held LOG [SAMPLES_FILE]`` (calibration on 0:600 s; with
SAMPLES_FILE the run keeps its per-sample results there, as ``drilldiag diagnose --json`` does). Prints
B/row; not part of ``make bench`` (it times nothing). With ``benchmarks.memory_timeline`` (resident
memory over the run's stages) it gives the figures of docs/method.md, "Memory of a long run".
"""

from __future__ import annotations

import functools
import sys
import tracemalloc
from dataclasses import fields, replace

import numpy as np
import pandas as pd

from drilldiag.logs import read_log
from drilldiag.pipeline import diagnoser
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.well import load_well

#: The steps after the decisions whose transients are traced, as the diagnoser calls them.
STEPS = (
    "decide_samples",
    "check_flow_balance",
    "combined",
    "check_connections",
    "_diagnosis",
    "save_samples",
)


def _bytes(value) -> dict[str, int]:
    """The bytes of each array a field holds (a frame's per column; resident or not)."""
    if isinstance(value, pd.DataFrame):
        return {f".{c}": value[c].to_numpy().nbytes for c in value.columns}
    if isinstance(value, pd.Categorical):
        return {"": value.codes.nbytes}
    if isinstance(value, np.ndarray):
        return {"": value.nbytes}
    return {}


def _traced(name: str, f, n: int, out: list):
    @functools.wraps(f)
    def step(*args, **kwargs):
        if not tracemalloc.is_tracing():
            return f(*args, **kwargs)
        before = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        result = f(*args, **kwargs)
        now, peak = tracemalloc.get_traced_memory()
        out.append((name, (peak - before) / n, (now - before) / n))
        return result

    return step


def main(argv: list[str]) -> None:
    well = load_well(None)
    log = read_log(argv[0], well=well)
    log = replace(log, frame=log.frame.drop(columns=list(log.reference_columns())))  # as diagnose does
    n = len(log)
    print(f"{argv[0]}: {n} rows")
    for c in log.frame.columns:
        print(f"  log {c:30s} {log.frame[c].to_numpy().nbytes / n:6.1f} B/row")
    steps: list[tuple[str, float, float]] = []
    for name in STEPS:
        if hasattr(diagnoser, name):
            setattr(diagnoser, name, _traced(name, getattr(diagnoser, name), n, steps))
    run = diagnoser.Diagnoser(well, DiagnoserSettings())
    calibration = run.calibrate(log, (0.0, 600.0))

    def told(fraction: float, stage: str) -> None:
        if stage == "decisions" and not tracemalloc.is_tracing():
            tracemalloc.start()

    d = run.run(log, calibration, told, *argv[1:2])  # the samples file, when given
    tracemalloc.stop()
    total = 0
    for f in fields(d):
        for suffix, b in _bytes(getattr(d, f.name)).items():
            print(f"  diagnosis {f.name + suffix:24s} {b / n:6.1f} B/row")
            total += b
    print(
        f"  diagnosis, all per-sample arrays {total / n:.1f} B/row (mapped from the file when one is given)"
    )
    for name, peak, left in steps:
        print(f"  step {name:20s} transient peak {peak:6.1f} B/row, left held {left:6.1f} B/row")


if __name__ == "__main__":
    main(sys.argv[1:])

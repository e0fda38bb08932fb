"""Cost of the evaluation: one incident log and a quarter hour of incident-free log of the full spec,
timed in this process, and the projected single-core and two-process time of ``make evaluate``."""

from __future__ import annotations

import time

from drilldiag.evaluation import trial
from drilldiag.evaluation.scenarios import h0_runs, incident_runs
from drilldiag.evaluation.spec import load_spec

H0_SAMPLE_HOURS = 0.25


def _timed(run: dict) -> float:
    started = time.perf_counter()
    trial.execute(run)
    return time.perf_counter() - started


def main() -> None:
    spec = load_spec("full")
    incidents, h0 = incident_runs(spec), h0_runs(spec)
    incident_s = _timed(incidents[0])
    short = dict(h0[0], duration_s=H0_SAMPLE_HOURS * 3600.0)
    end = short["duration_s"] - 60.0
    short["pump_changes"] = [c for c in short["pump_changes"] if c["time_s"] + c["ramp_s"] < end]
    short["choke_changes"] = [c for c in short["choke_changes"] if c["time_s"] < end]
    h0_s = _timed(short)
    h0_hours = sum(r["duration_s"] for r in h0) / 3600.0
    per_h0_hour = h0_s / H0_SAMPLE_HOURS
    total = len(incidents) * incident_s + h0_hours * per_h0_hour
    print(
        f"incident log ({incidents[0]['duration_s']:.0f} s, {len(incidents[0]['runs'])} full runs, "
        f"{len(incidents[0]['windows'])} windows): {incident_s:.1f} s"
    )
    print(f"incident-free log: {per_h0_hour:.1f} s per simulated hour (timed on {H0_SAMPLE_HOURS} h)")
    print(
        f"full spec: {len(incidents)} incident logs + {h0_hours:.0f} h incident-free = {total / 60:.1f} "
        f"process-minutes, about {total / 120:.1f} min on 2 processes (idle machine)"
    )

"""Detection through operating transients (issue 14): monitored share, delay by onset context, false alarms.

Busy operation from :mod:`drilldiag.simulate.busy` (an operating change every 3-7 minutes, two
connections an hour, a 10 °C temperature swing). Two kinds of trial, calibration on the first 600 s:

* ``incidents [SEEDS [KIND_MAGNITUDE ...]]`` — one incident per log, its onset placed in an operating
  context. ``ramp_up`` / ``ramp_down`` (mid-way along a 20 s pump ramp), ``steps`` (mid-way along the
  third of five pump steps 90 s apart), ``restart`` (15 s after the pumps restart from a stop),
  ``setpoint`` (mid-way along a choke set-point move): the evaluation's transient incident logs
  (``scenarios.transient_changes``; 1200 L/min and 15 bar for odd seeds, 800 L/min and 25 bar for even
  ones). On busy schedules: ``steady`` (mid-plateau), ``slow_ramp`` (2-5 L/min/s), ``busy_steps`` (amid
  pump steps every 60-120 s), ``busy_restart`` (15 s after a connection's restart),
  ``connection`` (60 s into a connection's stop, the pumps off).
  Prints per trial the delay of the first event overlapping the incident and its type, then the median
  delay and typed share per context.
* ``h0 HOURS [PROFILE] [--first-seed=N]`` — incident-free hours (seeds N to N + HOURS − 1) of the
  profile ``busy`` (270-1500 L/min), ``low`` (270-500 L/min) or ``noisy`` (noise scale 2): events per
  hour and the monitored share of pumps-on time.
* ``verdicts HOURS [PROFILE] [--first-seed=N]`` — the same hours through the observer, the rig state and
  the reference tracker only (no GLRT, a few CPU-s an hour): the early verdicts (every one is false on an
  incident-free log) and the rejected references. With neither, the diagnosis of the hour is the one
  the tracker gave before the verdict existed.

* ``long HOURS_EACH PROFILE[,PROFILE...] [--first-seed=N]`` — one incident-free log per profile, each
  ``HOURS_EACH`` hours long on **one** calibration (its first 600 s), as an operator's shift or day runs:
  the drift tracker and the re-references carry their state across the whole log, which the one-hour
  trials (a fresh calibration every hour) cannot build up. Prints per log its events (each with the
  tracker's suspects at its start: early verdicts and rejected references in the 10 minutes before,
  and the drift state), the monitored share, then events per hour over all logs with the 95 % Poisson
  upper bound (the upper end of the two-sided 90 % Garwood interval: 3.0 / hours with no event).
  Seeds are the 1-hour trials' plus 100 by default (independent of them and of the
  simulated day's 24).

``--contexts=ramp_up,restart`` limits the incident trials to those contexts; ``--glrt-only`` turns
the flow balance and the connection check off: the diagnosis as it was before them (the baseline).

Simulated logs are cached under ``$TRANSIENT_CACHE`` (default /tmp/transient_trials_cache), so that a
changed diagnosis is re-measured on the same logs without simulating again.

    .venv/bin/python tools/transient_trials.py incidents 1
    .venv/bin/python tools/transient_trials.py incidents 1 lost_circulation_50 gas_influx_60
    .venv/bin/python tools/transient_trials.py h0 4 busy
    .venv/bin/python tools/transient_trials.py verdicts 7 noisy --first-seed=8
    .venv/bin/python tools/transient_trials.py long 8 busy,low,noisy --first-seed=101
"""

from __future__ import annotations

import io
import math
import os
import statistics
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from drilldiag import Diagnoser, load_well, read_log
from drilldiag.estimation.observer import AdaptiveObserver
from drilldiag.evaluation.metrics import rate_with_interval
from drilldiag.evaluation.scenarios import transient_incident_runs
from drilldiag.evaluation.spec import ONSET_CONTEXTS, load_spec
from drilldiag.evaluation.trial import scenario_for
from drilldiag.logs import columns
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.connections import ConnectionSettings
from drilldiag.pipeline.flow_balance import FlowBalanceSettings
from drilldiag.pipeline.front_end import observe, raw_channels
from drilldiag.pipeline.reference import ReferenceTracker
from drilldiag.simulate.busy import (
    CONNECTION,
    PUMP_STEP,
    SETPOINT_MOVE,
    SLOW_RAMP,
    BusyProfile,
    Operation,
    busy_schedule,
    with_incident,
)
from drilldiag.simulate.run import simulate
from drilldiag.simulate.scenario import Incident, Scenario
from drilldiag.vocabulary import format_clock

CACHE = Path(os.environ.get("TRANSIENT_CACHE", "/tmp/transient_trials_cache"))
PROFILES = {
    "busy": BusyProfile(),
    "low": BusyProfile(flow_range_lpm=(270.0, 500.0), calibration_flow_lpm=400.0),
    "noisy": BusyProfile(noise_scale=2.0),
}
CONTEXTS = (
    "steady",
    "ramp_up",
    "ramp_down",
    "steps",
    "restart",
    "setpoint",
    "slow_ramp",
    "busy_steps",
    "busy_restart",
    "connection",
)
#: (type, magnitude, position, ramp_s) of the incident trials.
INCIDENTS = (
    ("lost_circulation", 150.0, 2, 10.0),
    ("lost_circulation", 50.0, 3, 10.0),
    ("washout", 100.0, 2, 10.0),
    ("gas_influx", 60.0, None, 10.0),
    ("bit_plugging", 0.3, None, 10.0),
    ("pack_off", 0.5, 3, 10.0),
)
INCIDENT_S = 240.0


def simulated(scenario: Scenario):
    """The scenario's simulated log, cached as parquet."""
    well = load_well()
    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / f"{scenario.name}.parquet"
    if not path.exists():
        buf = io.BytesIO()
        simulate(scenario, well).frame.to_parquet(buf, index=False)
        path.write_bytes(buf.getvalue())
    return read_log(path.read_bytes(), well=well, name=path.name)


def diagnose(scenario: Scenario, balance: bool = True):
    """(log, diagnosis) of a scenario; ``balance=False`` turns the flow balance and the connection check
    off (the GLRTs alone: the diagnosis before issue 14)."""
    well = load_well()
    log = simulated(scenario)
    off = FlowBalanceSettings(limit_lpm=math.inf)
    shut = ConnectionSettings(limit_lpm=math.inf)
    diagnoser = Diagnoser(well, flow_balance=None if balance else off, connections=None if balance else shut)
    calibration = diagnoser.calibrate(log, (0.0, scenario.calibration_s))
    return log, diagnoser.run(log, calibration)


def monitored_share(log, diagnosis, balance: bool = True) -> float:
    """Share of the pumps-on samples (q_p ≥ the rig state's 150 L/min) with detection on (with
    ``balance=False``: with the GLRTs on, i.e. circulating)."""
    on = log.column(columns.PUMP_FLOW) >= 150.0
    watched = diagnosis.monitoring if balance else diagnosis.rig_state == rigstate.CIRCULATING
    return float(np.mean(np.asarray(watched)[on]))


def onset(context: str, ops: list[Operation], flows, after_s: float) -> float | None:
    """Onset time of the context in the schedule, or None when the schedule has none."""

    def q_at(t: float) -> float:
        times, values = zip(*flows, strict=True)
        return float(np.interp(t, times, values))

    for i, op in enumerate(ops):
        if op.start_s < after_s:
            continue
        mid = 0.5 * (op.start_s + op.end_s)
        if context in ("ramp_up", "ramp_down", "busy_steps") and op.kind == PUMP_STEP:
            rising = q_at(op.end_s) > q_at(op.start_s)
            if (context == "ramp_down") != rising and op.end_s - op.start_s >= 6.0:
                return mid
        elif (context == "slow_ramp" and op.kind == SLOW_RAMP) or (
            context == "setpoint" and op.kind == SETPOINT_MOVE and op.end_s - op.start_s >= 10.0
        ):
            return mid
        elif context == "busy_restart" and op.kind == CONNECTION:
            return op.restart_s + 15.0
        elif context == "connection" and op.kind == CONNECTION:
            return op.start_s + 20.0 + 60.0  # ramped down in 20 s, off for 120-300 s
        elif context == "steady":
            nxt = ops[i + 1].start_s if i + 1 < len(ops) else op.end_s + 400.0
            if op.kind != SETPOINT_MOVE and nxt - op.end_s >= 240.0:
                return op.end_s + 120.0
    return None


def spec_scenario(context: str, spec: tuple, seed: int) -> tuple[Scenario, float]:
    """The evaluation's transient incident log (scenarios.transient_incident_runs of the full spec) for
    the context, with this incident, at the nominal operating point (odd seeds) or the low-flow one."""
    kind, magnitude, position, ramp = spec
    full = load_spec("full")
    full = replace(full, transient_incidents=replace(full.transient_incidents, contexts=ONSET_CONTEXTS))
    op = full.operating_points[(seed - 1) % len(full.operating_points)].name
    run = next(
        r
        for r in transient_incident_runs(full)
        if r["onset_context"] == context
        and r["incident"]["type"] == kind
        and r["operating_point"]["name"] == op
        and r["noise_scale"] == 1.0
    )
    incident = {**run["incident"], "magnitude": magnitude, "position": position, "ramp_s": ramp}
    tag = f"{kind}_{magnitude:g}"
    scenario = scenario_for({**run, "seed": seed, "incident": incident})
    return replace(scenario, name=f"spec_{context}_{seed}_{tag}"), incident["start_s"]


def incident_trial(context: str, spec: tuple, seed: int, balance: bool) -> dict | None:
    kind, magnitude, position, ramp = spec
    if context in ONSET_CONTEXTS:
        scenario, t0 = spec_scenario(context, spec, seed)
        return score(scenario, context, kind, t0, spec, balance)
    profile = BusyProfile(
        duration_s=2400.0, hold_s=(60.0, 120.0) if context == "busy_steps" else (180.0, 420.0)
    )
    if context in ("busy_restart", "connection"):
        profile = replace(profile, connections_per_hour=4.0)
    # The first schedule from the seed on (in steps of 100) that has the context.
    for draw in range(seed, seed + 500, 100):
        scenario, ops = busy_schedule(profile, draw, name=f"ctx_{context.removeprefix('busy_')}")
        t0 = onset(context, ops, scenario.pump_lpm, profile.calibration_s + 120.0)
        if t0 is not None:
            break
    else:
        return None
    t0 = round(t0, 1)
    incident = Incident(kind, t0, t0 + INCIDENT_S, magnitude, position, ramp)
    tag = f"{kind}_{magnitude:g}"
    scenario = replace(with_incident(scenario, incident), duration_s=t0 + INCIDENT_S + 60.0)
    return score(replace(scenario, name=f"{scenario.name}_{tag}"), context, kind, t0, spec, balance)


def score(scenario: Scenario, context: str, kind: str, t0: float, spec: tuple, balance: bool) -> dict:
    """Diagnose the log: delay and type of the first event overlapping the incident, other events."""
    incident = next(i for i in scenario.incidents if i.type == kind)
    _, diagnosis = diagnose(scenario, balance)
    end = incident.end_s
    hits = [e for e in diagnosis.events if e.end_s >= t0 and e.start_s <= end]
    false = [e for e in diagnosis.events if e.end_s < t0 or e.start_s > end + 30.0]
    first = min(hits, key=lambda e: e.start_s) if hits else None
    return {
        "context": context,
        "incident": f"{kind}_{spec[1]:g}",
        "onset_s": t0,
        "delay_s": round(first.start_s - t0, 1) if first else None,
        "type": first.type if first else None,
        "typed": bool(first and first.type == kind),
        "false_events": len(false),
    }


def incident_specs(kinds: list[str]) -> tuple[tuple, ...]:
    """The INCIDENTS named ``type_magnitude`` (all when none is named); a magnitude not among them takes
    the position and ramp of that type's entry (``washout_80``)."""
    if not kinds:
        return INCIDENTS
    chosen = []
    for name in kinds:
        kind, _, size = name.rpartition("_")
        base = next((spec for spec in INCIDENTS if spec[0] == kind), None)
        if base is None:
            raise SystemExit(f"unknown incident {name!r}: the type must be one of INCIDENTS")
        chosen.append((kind, float(size), *base[2:]))
    return tuple(chosen)


def incidents(seeds: int, kinds: list[str], balance: bool, contexts: tuple[str, ...]) -> None:
    rows = []
    for context in contexts:
        for spec in incident_specs(kinds):
            for seed in range(1, seeds + 1):
                row = incident_trial(context, spec, seed, balance)
                if row:
                    rows.append(row)
                    print(row, flush=True)
    for context in contexts:
        mine = [r for r in rows if r["context"] == context]
        seen = [r["delay_s"] for r in mine if r["delay_s"] is not None]
        loss = [r for r in mine if r["incident"].startswith("lost_circulation")]
        print(
            f"{context}: {len(seen)}/{len(mine)} detected, median delay "
            f"{statistics.median(seen) if seen else float('nan'):.1f} s, typed "
            f"{sum(r['typed'] for r in mine)}/{len(mine)}, losses within 30 s "
            f"{sum(r['delay_s'] is not None and r['delay_s'] <= 30 for r in loss)}/{len(loss)}, "
            f"false events {sum(r['false_events'] for r in mine)}"
        )
    transient = [r for r in rows if r["context"] != "steady"]
    seen = [r["delay_s"] for r in transient if r["delay_s"] is not None]
    print(
        f"in transients: {len(seen)}/{len(transient)} detected, median delay "
        f"{statistics.median(seen) if seen else float('nan'):.1f} s, typed "
        f"{sum(r['typed'] for r in transient)}/{len(transient)}"
    )


def h0(hours: int, profile_name: str, balance: bool, first: int = 1) -> None:
    profile = PROFILES[profile_name]
    events, shares = 0, []
    for seed in range(first, first + hours):
        scenario, _ = busy_schedule(profile, seed, name=f"h0_{profile_name}")
        log, diagnosis = diagnose(scenario, balance)
        share = monitored_share(log, diagnosis, balance)
        shares.append(share)
        events += len(diagnosis.events)
        found = [(e.type, round(e.start_s), round(e.magnitude or 0, 3)) for e in diagnosis.events]
        glrt = monitored_share(log, diagnosis, balance=False)
        print(f"{scenario.name}: monitored {share:.3f} (GLRTs {glrt:.3f}), events {found}", flush=True)
    print(
        f"{profile_name}: {events} events in {hours} h ({events / hours:.2f} per hour), "
        f"monitored share {np.mean(shares):.3f} (min {min(shares):.3f})"
    )


def verdicts(hours: int, profile_name: str, first: int = 1) -> None:
    profile = PROFILES[profile_name]
    total = 0
    for seed in range(first, first + hours):
        scenario, _ = busy_schedule(profile, seed, name=f"h0_{profile_name}")
        log = simulated(scenario)
        well = load_well()
        models = Diagnoser(well).calibrate(log, (0.0, scenario.calibration_s)).front_end_models
        observer = AdaptiveObserver(well, models.observer_settings, models.friction, layout=models.layout)
        estimates, q_p, state = observe(well, log, observer, models.rig)
        raw = raw_channels(estimates, models.layout)
        tracker = ReferenceTracker(models.reference, models.reference_settings, log.sample_period_s)
        times = []
        for k, (r, q, s) in enumerate(zip(raw, q_p, state, strict=True)):
            before = tracker.early_rejections
            tracker.push(r, float(q), str(s))
            if tracker.early_rejections != before:
                times.append(round(float(log.time_s[k]), 1))
        total += len(times)
        print(f"{scenario.name}: early verdicts {times}, rejected {tracker.rejected_references}", flush=True)
    print(f"{profile_name}: {total} early verdicts in {hours} h")


def tracker_trace(log, models) -> tuple[list[float], list[float], np.ndarray, np.ndarray]:
    """(early-verdict times, rejected-reference times, sample times, drift state per sample) of the
    observer, rig state and reference tracker run over the log with the calibration's models."""
    well = load_well()
    observer = AdaptiveObserver(well, models.observer_settings, models.friction, layout=models.layout)
    estimates, q_p, state = observe(well, log, observer, models.rig)
    raw = raw_channels(estimates, models.layout)
    tracker = ReferenceTracker(models.reference, models.reference_settings, log.sample_period_s)
    verdict_times, rejected_times, drift = [], [], []
    for k, (r, q, s) in enumerate(zip(raw, q_p, state, strict=True)):
        early, rejected = tracker.early_rejections, tracker.rejected_references
        tracker.push(r, float(q), str(s))
        if tracker.early_rejections != early:
            verdict_times.append(float(log.time_s[k]))
        if tracker.rejected_references != rejected:
            rejected_times.append(float(log.time_s[k]))
        drift.append(tracker.drift.copy())
    return verdict_times, rejected_times, np.asarray(log.time_s), np.asarray(drift)


def long_logs(hours_each: float, profile_names: list[str], first: int) -> None:
    total_events, total_h, shares = 0, 0.0, []
    for offset, name in enumerate(profile_names):
        seed = first + offset
        profile = replace(PROFILES[name], duration_s=hours_each * 3600.0)
        scenario, _ = busy_schedule(profile, seed, name=f"long{hours_each:g}h_{name}")
        log, diagnosis = diagnose(scenario)
        # The tracker's run again (about half a diagnosis's CPU), only to tell the events' causes.
        models = Diagnoser(load_well()).calibrate(log, (0.0, scenario.calibration_s)).front_end_models
        verdict_times, rejected_times, t, drift = (
            tracker_trace(log, models) if diagnosis.events else ([], [], None, np.zeros((1, 1)))
        )
        share = monitored_share(log, diagnosis)
        shares.append(share)
        hours = (scenario.duration_s - scenario.calibration_s) / 3600.0
        total_h += hours
        total_events += len(diagnosis.events)
        traced = (
            f"{len(verdict_times)} early verdicts, {len(rejected_times)} rejected references, "
            f"drift at end {np.round(drift[-1], 4).tolist()}, largest |drift| "
            f"{np.round(np.max(np.abs(drift), axis=0), 4).tolist()}"
            if diagnosis.events
            else "tracker not traced (no event)"
        )
        print(
            f"{scenario.name}: {hours:.2f} h monitored {share:.3f}, {len(diagnosis.events)} events, {traced}",
            flush=True,
        )
        for e in diagnosis.events:
            k = int(np.searchsorted(t, e.start_s))

            def near(times: list[float], start: float = e.start_s) -> list[int]:
                return [round(x) for x in times if start - 600.0 <= x <= start]

            print(
                f"  {e.type} {format_clock(e.start_s)}-{format_clock(e.end_s)} magnitude "
                f"{e.magnitude or 0:.3g}, q_p {log.column(columns.PUMP_FLOW)[k]:.0f} L/min; verdicts in the "
                f"10 min before {near(verdict_times)}, rejected {near(rejected_times)}, drift "
                f"{np.round(drift[k], 4).tolist()}",
                flush=True,
            )
    print(
        f"{len(profile_names)} logs, {total_h:.2f} h after calibration: {total_events} events, "
        f"{total_events / total_h:.3f} per hour "
        f"(one-sided 95 % upper bound {rate_with_interval(total_events, total_h, 0.90)[2]:.3f}), "
        f"monitored share {np.mean(shares):.3f} (min {min(shares):.3f})"
    )


def main() -> None:
    balance = "--glrt-only" not in sys.argv
    contexts = next((a.split("=")[1].split(",") for a in sys.argv if a.startswith("--contexts=")), CONTEXTS)
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    what = args[0] if args else "incidents"
    first = next((int(a.split("=")[1]) for a in sys.argv if a.startswith("--first-seed=")), None)
    if what == "incidents":
        incidents(int(args[1]) if len(args) > 1 else 1, args[2:], balance, tuple(contexts))
    elif what == "long":
        hours, names = (
            float(args[1]) if len(args) > 1 else 8.0,
            args[2] if len(args) > 2 else "busy,low,noisy",
        )
        long_logs(hours, names.split(","), 101 if first is None else first)
    else:
        first = 1 if first is None else first
        hours, profile = int(args[1]) if len(args) > 1 else 4, args[2] if len(args) > 2 else "busy"
        if what == "verdicts":
            verdicts(hours, profile, first)
        else:
            h0(hours, profile, balance, first)


if __name__ == "__main__":
    main()

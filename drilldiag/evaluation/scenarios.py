"""The runs of an evaluation: one plain, JSON-able description per simulated log.

A run description holds everything that determines its result (scenario, calibration interval and the
Diagnoser variants), so its hash keys the result file and a finished run is never redone (runner.py).
Incident logs: one incident on the grid of the spec. Transient incident logs (kind "transient", scored
like incident logs and aggregated apart from them): one incident whose onset falls inside a pump ramp, a
restart or a choke set-point move. Incident-free (H0) logs: the operational changes
that cause false alarms on rigs — pump-rate steps, choke set-point moves, a pump stop — at random times
drawn from the log's seed, spread over the part of the log after calibration.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math

import numpy as np

from drilldiag.evaluation.spec import EvaluationSpec, OperatingPoint

#: Settle time after each operational change before the next one may start (s).
CHANGE_SPACING_S = 240.0
#: Pump-rate steps go to a level in this band around the operating point's flow.
PUMP_STEP_BAND = (0.75, 1.25)
#: Choke set-point moves go to a pressure in this band around the operating point's set-point.
CHOKE_MOVE_BAND = (0.6, 1.4)
PUMP_RAMP_S = (20.0, 60.0)
PUMP_STOP_S = (120.0, 300.0)
#: A transient incident log's onset comes this long after calibration: room for a pump stop before it.
TRANSIENT_LEAD_S = 240.0
#: Pump ramps of the transient contexts (s), and the flow steps of the ramps up and down.
TRANSIENT_RAMP_S = 20.0
RESTART_RAMP_S = 40.0
TRANSIENT_STEP = {"ramp_up": 1.25, "ramp_down": 0.75}
#: The "steps" context: pump steps this often (s), two before the onset's and two after it.
STEP_EVERY_S = 90.0


def run_key(run: dict) -> str:
    """A stable hash of a run description (the name of its result file)."""
    blob = json.dumps(run, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


#: Bumped whenever a run's result format or scoring changes, so stale result files are not reused.
RESULT_FORMAT = 3


def _plan(spec: EvaluationSpec, kind: str) -> dict:
    """What to diagnose on a log: full runs, detection variants, detectability grid (see trial.py).

    Incident-free logs get every full run (their false alarms are the product's; the isolation rule names
    an event's type, and so which reporting floor applies), the base window only, and the detection-only
    N_I if the spec gives one; every P_FA of the grid is still scored, since it only moves the threshold.
    """
    settings = spec.settings.to_dict()
    detection_only = spec.detection_only_window_localization
    if kind == "h0":
        if detection_only is not None:
            settings["window_localization"] = detection_only
        windows = [spec.settings.window_detection]
    else:
        windows = list(spec.windows)
    runs = [list(r) for r in spec.runs]
    return {
        "format": RESULT_FORMAT,
        "settings": settings,
        "runs": runs,
        "detectors": list(spec.detectors),
        "threshold_methods": list(spec.threshold_methods),
        "windows": windows,
        "p_fas": list(spec.p_fas),
        "settle_s": spec.settle_s,
    }


def _operating_point(op: OperatingPoint) -> dict:
    return {"name": op.name, "pump_flow_lpm": op.pump_flow_lpm, "choke_pressure_bar": op.choke_pressure_bar}


def _incident_run(spec: EvaluationSpec, seed: int, noise: float, op: OperatingPoint, incident: dict) -> dict:
    """An incident log's description: ``incident`` is (type, position, magnitude, onset s)."""
    layout = spec.incident_log
    kind, position, magnitude, onset = incident
    return {
        "kind": "incident",
        "seed": seed,
        "noise_scale": noise,
        "operating_point": _operating_point(op),
        "duration_s": onset + layout.duration_s + layout.tail_s,
        "calibration": [0.0, layout.calibration_s],
        "incident": {
            "type": kind,
            "position": position,
            "magnitude": magnitude,
            "start_s": onset,
            "end_s": onset + layout.duration_s,
            "ramp_s": layout.ramp_s,
        },
        "pump_changes": [],
        "choke_changes": [],
        **_plan(spec, "incident"),
    }


def incident_runs(spec: EvaluationSpec) -> list[dict]:
    """One run per seed × type × position × magnitude × noise scale × operating point."""
    onset = spec.incident_log.onset_s
    runs = []
    for grid in spec.incidents:
        # magnitudes vary fastest, so that a partial evaluation covers whole P_D curves
        for seed, noise, op, position, magnitude in itertools.product(
            spec.seeds, spec.noise_scales, spec.operating_points, grid.positions, grid.magnitudes
        ):
            runs.append(_incident_run(spec, seed, noise, op, (grid.type, position, magnitude, onset)))
    return runs


def transient_changes(context: str, op: OperatingPoint, onset_s: float) -> tuple[list[dict], list[dict]]:
    """Pump and choke changes that put ``onset_s`` in the context (spec.ONSET_CONTEXTS): mid-way along a
    20 s pump ramp to 1.25 or 0.75 times the flow, mid-way along the third of five 20 s steps between the
    flow and 1.25 times it, one every ``STEP_EVERY_S`` (up, down, up, down, up), 15 s after the pumps
    restart (40 s ramp) from a 160 s stop, or mid-way along a choke set-point move to 1.4 times the
    set-point."""
    q = op.pump_flow_lpm
    if context == "steps":
        start = onset_s - TRANSIENT_RAMP_S / 2
        return [
            {
                "time_s": start + k * STEP_EVERY_S,
                "flow_lpm": q * (1.25 if k % 2 == 0 else 1.0),
                "ramp_s": TRANSIENT_RAMP_S,
            }
            for k in range(-2, 3)
        ], []
    if context in TRANSIENT_STEP:
        half = TRANSIENT_RAMP_S / 2
        return [
            {"time_s": onset_s - half, "flow_lpm": q * TRANSIENT_STEP[context], "ramp_s": TRANSIENT_RAMP_S}
        ], []
    if context == "restart":
        stop = {"time_s": onset_s - 195.0, "flow_lpm": 0.0, "ramp_s": TRANSIENT_RAMP_S}
        return [stop, {"time_s": onset_s - 15.0, "flow_lpm": q, "ramp_s": RESTART_RAMP_S}], []
    return [], [{"time_s": onset_s - 5.0, "set_point_bar": op.choke_pressure_bar * 1.4}]


def transient_incident_runs(spec: EvaluationSpec) -> list[dict]:
    """``[transient_incidents]``: per context, seed, noise scale and operating point, each incident grid
    at its first position and its largest magnitudes; kind "transient"."""
    plan = spec.transient_incidents
    if plan is None:
        return []
    onset = spec.incident_log.calibration_s + TRANSIENT_LEAD_S
    runs = []
    for context, grid in itertools.product(plan.contexts, spec.incidents):
        for seed, noise, op, magnitude in itertools.product(
            spec.seeds, spec.noise_scales, spec.operating_points, sorted(grid.magnitudes)[-plan.largest :]
        ):
            run = _incident_run(spec, seed, noise, op, (grid.type, grid.positions[0], magnitude, onset))
            pump, choke = transient_changes(context, op, onset)
            runs.append(
                {
                    **run,
                    "kind": "transient",
                    "onset_context": context,
                    "pump_changes": pump,
                    "choke_changes": choke,
                }
            )
    return runs


def _uniform(rng: np.random.Generator, band: tuple[float, float]) -> float:
    return float(rng.uniform(*band))


def operational_changes(
    op: OperatingPoint,
    seed: int,
    start_s: float,
    end_s: float,
    pump_steps: int,
    choke_moves: int,
    pump_stops: int,
) -> tuple[list[dict], list[dict]]:
    """Pump and choke schedules of an H0 log (changes in time order, each after the previous settled).

    Pump changes: {"time_s", "flow_lpm", "ramp_s"}; a stop is a ramp to 0, a wait, and a ramp back to the
    flow before it. Choke changes: {"time_s", "set_point_bar"} (the MPD controller moves the choke).
    The changes are spread over equal slots of [start_s, end_s], one per slot, in a seeded random order
    and at a seeded random time inside the slot's first half.
    """
    kinds = ["pump"] * pump_steps + ["choke"] * choke_moves + ["stop"] * pump_stops
    rng = np.random.default_rng([seed, 20261213])
    rng.shuffle(kinds)
    pump, choke = [], []
    flow = op.pump_flow_lpm
    slot = (end_s - start_s) / max(len(kinds), 1)
    for i, kind in enumerate(kinds):
        t = start_s + i * slot + rng.uniform(0.0, 0.5) * max(slot - CHANGE_SPACING_S, 0.0)
        ramp = _uniform(rng, PUMP_RAMP_S)
        if kind == "pump":
            flow = op.pump_flow_lpm * _uniform(rng, PUMP_STEP_BAND)
            pump.append({"time_s": t, "flow_lpm": flow, "ramp_s": ramp})
        elif kind == "choke":
            choke.append(
                {"time_s": t, "set_point_bar": op.choke_pressure_bar * _uniform(rng, CHOKE_MOVE_BAND)}
            )
        else:
            off = _uniform(rng, PUMP_STOP_S)
            pump.append({"time_s": t, "flow_lpm": 0.0, "ramp_s": ramp})
            pump.append({"time_s": t + ramp + off, "flow_lpm": flow, "ramp_s": ramp})
    return pump, choke


def h0_runs(spec: EvaluationSpec) -> list[dict]:
    """Incident-free logs totalling at least ``[h0] hours``, spread round-robin over noise × op points."""
    plan = spec.h0
    if plan.hours <= 0:
        return []
    n_logs = math.ceil(plan.hours / plan.log_hours - 1e-9)
    length_s = plan.log_hours * 3600.0
    diagnose = _plan(spec, "h0")
    combos = list(itertools.product(spec.noise_scales, spec.operating_points))
    runs = []
    for i in range(n_logs):
        noise, op = combos[i % len(combos)]
        seed = 100000 + i
        pump, choke = operational_changes(
            op,
            seed,
            plan.calibration_s + CHANGE_SPACING_S,
            length_s - CHANGE_SPACING_S,
            plan.pump_steps,
            plan.choke_moves,
            plan.pump_stops,
        )
        runs.append(
            {
                "kind": "h0",
                "seed": seed,
                "noise_scale": noise,
                "operating_point": _operating_point(op),
                "duration_s": length_s,
                "calibration": [0.0, plan.calibration_s],
                "incident": None,
                "pump_changes": pump,
                "choke_changes": choke,
                **diagnose,
            }
        )
    return runs


def all_runs(spec: EvaluationSpec) -> list[dict]:
    """Incident and H0 logs interleaved, incident logs seed by seed, so that a partial evaluation (see
    ``drilldiag evaluate --report-only``) already covers every type."""
    return interleave(h0_runs(spec), incident_runs(spec) + transient_incident_runs(spec))


def interleave(h0: list[dict], incidents: list[dict]) -> list[dict]:
    """H0 logs spread evenly among incident logs, which take the incident types in turn, seed by seed."""
    by_type: dict[str, list[dict]] = {}
    for run in sorted(incidents, key=lambda r: r["seed"]):  # stable: grid order within a seed
        by_type.setdefault(run["incident"]["type"], []).append(run)
    queues = list(by_type.values())
    incidents = [q[i] for i in range(max(map(len, queues), default=0)) for q in queues if i < len(q)]
    out, every = [], max(1, round(len(incidents) / max(len(h0), 1)))
    h0 = list(h0)
    for i, run in enumerate(incidents):
        if i % every == 0 and h0:
            out.append(h0.pop(0))
        out.append(run)
    return out + h0

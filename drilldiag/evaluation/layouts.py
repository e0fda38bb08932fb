"""Per-layout evaluation (issue 13): the same simulated logs diagnosed with a rig's sensors only.

Each rig layout is made from a simulated flow-loop log by dropping channels (p_d, the annulus pressures
above p_a1) and, for PWD by mud pulse, by keeping one p_a1 value every ``pulse_s`` and blanking the rest;
the reduced table then goes through the reader a user's file goes through, with a well file that lists
only the remaining annulus sensors. Every case is calibrated and diagnosed per layout and scored with the
metrics rules (:mod:`drilldiag.evaluation.metrics`): P_D (rule 2), typing accuracy of the detected
incidents (rule 4) — strict, and counting an event whose ``alternatives`` hold the true type — and false
alarms per monitored hour (rules 7-8).

``python -m drilldiag.evaluation.layouts [bundled|SPEC] [LAYOUT ...]`` prints the tables
(docs/evaluation.md, "Sensor layouts").
"""

from __future__ import annotations

import io
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from drilldiag.evaluation import metrics
from drilldiag.logs import columns
from drilldiag.logs.layout import keep_first_sensors
from drilldiag.logs.reader import read_log
from drilldiag.well import WellConfig, load_well

SAMPLES = Path(__file__).parents[2] / "sample_data"
#: Seconds after an incident's end in which an event still counts as detecting it (rule 1's settle).
SETTLE_S = 30.0


@dataclass(frozen=True)
class RigLayout:
    """A rig's downhole sensors: p_d or not, the first ``n_annulus`` annulus pressures, and the mud-pulse
    period of the downhole channels (None: every sample)."""

    name: str
    bit_pressure: bool
    n_annulus: int
    pulse_s: float | None = None

    def well(self, well: WellConfig) -> WellConfig:
        return keep_first_sensors(well, self.n_annulus)

    def table(self, frame: pd.DataFrame, n_annulus: int) -> pd.DataFrame:
        """The simulated table as this rig would log it."""
        drop = list(columns.annulus_pressures(n_annulus)[self.n_annulus :])
        if not self.bit_pressure:
            drop.append(columns.BIT_PRESSURE)
        out = frame.drop(columns=drop)
        if self.pulse_s is not None:
            t = out[columns.TIME].to_numpy(dtype=float)
            slot = np.floor(t / self.pulse_s)
            arrives = np.r_[True, np.diff(slot) > 0]
            downhole = [c for c in out.columns if c == columns.BIT_PRESSURE or c.startswith("p_a")]
            out.loc[~arrives, downhole] = np.nan
        return out


LAYOUTS = (
    RigLayout("full", True, 4),
    RigLayout("no_bit_pressure", False, 4),
    RigLayout("pwd", False, 1),
    RigLayout("pwd_mud_pulse_10s", False, 1, 10.0),
    RigLayout("surface", False, 0),
)


@dataclass(frozen=True)
class Case:
    """One simulated log with its truth and calibration interval."""

    name: str
    frame: pd.DataFrame
    truth: tuple[metrics.Incident, ...]
    calibration: tuple[float, float]


@dataclass(frozen=True)
class CaseResult:
    layout: str
    case: str
    outcomes: tuple[tuple[metrics.Incident, metrics.IncidentOutcome, bool], ...]  # (…, true type listed)
    false_alarms: metrics.FalseAlarmCount
    error: str | None = None


def bundled_cases() -> list[Case]:
    """The bundled samples with their truth files."""
    out = []
    for entry in json.loads((SAMPLES / "index.json").read_text()):
        path = SAMPLES / entry["file"]
        truth = json.loads(path.with_name(path.stem + ".truth.json").read_text())
        frame = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
        incidents = tuple(metrics.Incident.from_dict(i) for i in truth["incidents"])
        out.append(Case(entry["name"], frame, incidents, tuple(truth["calibration"])))
    return out


def spec_cases(spec_name: str) -> list[Case]:
    """The incident and H0 runs of an evaluation spec, simulated (one seed's worth of logs each)."""
    from drilldiag.evaluation.scenarios import all_runs
    from drilldiag.evaluation.spec import load_spec
    from drilldiag.evaluation.trial import scenario_for
    from drilldiag.simulate import simulate

    well = load_well()
    out = []
    for run in all_runs(load_spec(spec_name)):
        simulated = simulate(scenario_for(run), well=well)
        incidents = tuple(metrics.Incident.from_dict(i) for i in simulated.truth["incidents"])
        name = f"{run['kind']}-{run['seed']}-" + (run["incident"]["type"] if run["incident"] else "h0")
        out.append(Case(name, simulated.frame, incidents, tuple(run["calibration"])))
    return out


def run_case(case: Case, layout: RigLayout, well: WellConfig) -> CaseResult:
    """Reduce, read, calibrate, diagnose and score one case in one layout."""
    from drilldiag.errors import DrilldiagError
    from drilldiag.pipeline.diagnoser import Diagnoser

    rig_well = layout.well(well)
    buffer = io.BytesIO()
    layout.table(case.frame, well.n_annulus).to_parquet(buffer, index=False)
    try:
        log = read_log(buffer.getvalue(), well=rig_well, name=f"{case.name}.{layout.name}.parquet")
        diagnoser = Diagnoser(rig_well)
        diagnosis = diagnoser.run(log, diagnoser.calibrate(log, case.calibration))
    except DrilldiagError as exc:
        return CaseResult(layout.name, case.name, (), metrics.FalseAlarmCount(0, 0.0, ()), str(exc))
    grace = metrics.grace_period_s(diagnoser.settings.window_detection, 1 / log.sample_period_s, SETTLE_S)
    events = diagnosis.events
    outcomes = []
    for incident in case.truth:
        outcome = metrics.score_incident(incident, events, grace)
        lo, hi = metrics.incident_window(incident, grace)
        first = next((e for e in sorted(events, key=lambda e: e.start_s) if lo <= e.start_s <= hi), None)
        listed = first is not None and incident.type in first.alternatives
        outcomes.append((incident, outcome, listed))
    false = metrics.count_false_alarms(
        events, case.truth, grace, diagnosis.time_s, diagnosis.monitoring, case.calibration
    )
    return CaseResult(layout.name, case.name, tuple(outcomes), false)


def summary(results: Sequence[CaseResult]) -> dict:
    """P_D, typing accuracy (strict, and with the alternatives), false alarms per monitored hour."""
    scored = [(o, listed) for r in results for _, o, listed in r.outcomes]
    detected = [(o, listed) for o, listed in scored if o.detected]
    hours = sum(r.false_alarms.monitored_hours for r in results)
    false = sum(r.false_alarms.false_alarms for r in results)
    return {
        "incidents": len(scored),
        "detected": len(detected),
        "typed": sum(o.type_correct for o, _ in detected),
        "typed_with_alternatives": sum(o.type_correct or listed for o, listed in detected),
        "false_alarms": false,
        "monitored_h": hours,
        "failed": [f"{r.case}: {r.error}" for r in results if r.error],
    }


def markdown(layout: str, results: Sequence[CaseResult]) -> str:
    """One layout's table: the totals, then one row per incident type."""
    s = summary(results)

    def pct(a: int, b: int) -> str:
        return f"{a}/{b} ({100 * a / b:.0f} %)" if b else "-"

    lines = [
        f"**{layout}**: P_D {pct(s['detected'], s['incidents'])}; typed {pct(s['typed'], s['detected'])}, "
        f"with the alternatives {pct(s['typed_with_alternatives'], s['detected'])}; "
        f"{s['false_alarms']} false alarm(s) in {s['monitored_h']:.2f} monitored h "
        f"({s['false_alarms'] / s['monitored_h'] if s['monitored_h'] else float('nan'):.2f}/h)",
        "",
        "| type | incidents | detected | typed | typed or in alternatives | located (of localizable) |",
        "|---|---|---|---|---|---|",
    ]
    by_type: dict[str, list] = {}
    for r in results:
        for incident, o, listed in r.outcomes:
            by_type.setdefault(incident.type, []).append((o, listed))
    for kind, rows in by_type.items():
        det = [(o, li) for o, li in rows if o.detected]
        loc = [o for o, _ in rows if o.position_scored]
        lines.append(
            f"| {kind} | {len(rows)} | {len(det)} | {sum(o.type_correct for o, _ in det)} | "
            f"{sum(o.type_correct or li for o, li in det)} | "
            f"{sum(bool(o.position_correct) for o in loc)}/{len(loc)} |"
        )
    lines += [f"- failed: {f}" for f in s["failed"]]
    return "\n".join(lines)


def main(argv: Sequence[str]) -> int:
    """``[bundled|SPEC] [LAYOUT ...] [--cases NAME,...]``: one line per case as it finishes, then the
    tables (case by case, so that a long run shows its progress)."""
    args = list(argv)
    only = None
    if "--cases" in args:
        at = args.index("--cases")
        only = set(args[at + 1].split(","))
        del args[at : at + 2]
    source = args[0] if args else "bundled"
    wanted = args[1:] or [layout.name for layout in LAYOUTS]
    cases = bundled_cases() if source == "bundled" else spec_cases(source)
    cases = [c for c in cases if only is None or c.name in only]
    well = load_well()
    results: dict[str, list[CaseResult]] = {}
    for name in wanted:
        layout = next(layout for layout in LAYOUTS if layout.name == name)
        for case in cases:
            r = run_case(case, layout, well)
            results.setdefault(name, []).append(r)
            outcomes = [(i.type, o.detected, o.diagnosed_type, listed) for i, o, listed in r.outcomes]
            print(
                f"# {name} {case.name}: {outcomes} false={r.false_alarms.false_alarms} "
                f"monitored={r.false_alarms.monitored_hours:.4f}h {r.error or ''}",
                flush=True,
            )
    for name, rs in results.items():
        print(markdown(name, rs), "\n", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

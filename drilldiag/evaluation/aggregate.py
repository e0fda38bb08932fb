"""From stored run results to the evaluation's tables (pandas DataFrames, written as CSV and JSON).

A run's result (records.TrialResult) holds the truth (incidents), the full Diagnoser runs (events and
every metrics outcome) and the detection variants (detection and delay per incident, false alarms,
predicted rates, and ROC counts at ROC_FACTORS × h for the base variants). The tables name them by
their stored names (records.FullRun.name, records.DetectionVariant.name). False alarms per hour come
from the incident-free (H0) logs only.
"""

from __future__ import annotations

import json
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pandas as pd

from drilldiag.evaluation.detectability import smallest_detectable
from drilldiag.evaluation.metrics import MISSED, Incident, rate_with_interval
from drilldiag.evaluation.records import DIAGNOSER_EVENTS, DetectionResult, StoredTrial, TrialResult
from drilldiag.vocabulary import INCIDENT_TYPES

#: Threshold levels of the ROC curves, as multiples of each log's calibrated threshold h.
ROC_FACTORS = tuple(float(f) for f in np.geomspace(1 / 16, 16, 81))
#: A false alarm starting this long after an operational change began (pump ramp or choke set-point
#: move) is counted as following it.
AFTER_CHANGE_S = 120.0
#: Measured false-alarm rates (per hour) at which detectors are compared on equal terms.
EQUAL_RATE_POINTS = (0.1, 1.0)


def _scenario(trial: StoredTrial) -> dict:
    run = trial.run
    return {
        "run": trial.key,
        "seed": run["seed"],
        "noise_scale": run["noise_scale"],
        "operating_point": run["operating_point"]["name"],
        "magnitude": run["incident"]["magnitude"] if run["incident"] else np.nan,
    }


def _truth(incident: Incident) -> dict:
    return {"type": incident.type, "position": incident.position, "magnitude_unit": incident.magnitude_unit}


def detection_outcomes(trials: list[StoredTrial]) -> pd.DataFrame:
    """One row per incident × detection variant: scenario, truth, detected, delay."""
    rows = []
    for trial in (t for t in trials if t.kind == "incident"):
        scenario = _scenario(trial)
        for v in trial.result.detection:
            variant = {"variant": v.variant.name, **asdict(v.variant), "base": v.base}
            for truth, outcome in zip(trial.result.truth, v.outcomes, strict=True):
                rows.append({**scenario, **variant, **_truth(truth), **asdict(outcome)})
    return pd.DataFrame(rows)


def run_outcomes(trials: list[StoredTrial], kind: str = "incident") -> pd.DataFrame:
    """One row per incident × full Diagnoser run: every metrics outcome; ``kind="transient"``: the
    transient incident logs, with their ``onset_context``."""
    rows = []
    for trial in (t for t in trials if t.kind == kind):
        scenario = _scenario(trial)
        if kind == "transient":
            scenario["onset_context"] = trial.run["onset_context"]
        for v in trial.result.runs:
            for truth, outcome in zip(trial.result.truth, v.outcomes, strict=True):
                rows.append(
                    {
                        **scenario,
                        "variant": v.run.name,
                        **_truth(truth),
                        "false_alarms_in_log": v.false_alarms.false_alarms,
                        **asdict(outcome),
                    }
                )
    return pd.DataFrame(rows)


def _change_windows(run: dict) -> list[tuple[float, float]]:
    times = [c["time_s"] for c in run["pump_changes"] + run["choke_changes"]]
    return [(t, t + AFTER_CHANGE_S) for t in times]


def _after_changes(run: dict, starts: tuple[float, ...]) -> int:
    windows = _change_windows(run)
    return sum(any(a <= s <= b for a, b in windows) for s in starts)


def _h0_entries(result: TrialResult) -> dict[str, DetectionResult]:
    """A H0 log's detection variants by name, and each full run's own events under its false-alarm row
    (its false alarms beside the predictions of its detector's base variant)."""
    entries = {d.variant.name: d for d in result.detection}
    for v in result.runs:
        trace = result.base_trace(v.run.detector)
        if trace is not None:
            entries[v.run.events_variant] = replace(trace, false_alarms=v.false_alarms)
    return entries


def _false_alarm_row(name: str, logs: list[DetectionResult], after: int, time_share: float) -> dict:
    seconds = np.array([v.false_alarms.monitored_s for v in logs], dtype=float)
    count = sum(v.false_alarms.false_alarms for v in logs)
    rate, lo, hi = rate_with_interval(count, seconds.sum() / 3600.0)

    def weighted(key: str) -> float:
        values = np.array([getattr(v, key) for v in logs], dtype=float)
        ok = np.isfinite(values) & (seconds > 0)
        return float(np.average(values[ok], weights=seconds[ok])) if ok.any() else float("nan")

    return {
        "variant": name,
        "source": "Diagnoser events" if name.endswith(DIAGNOSER_EVENTS) else "statistic",
        **asdict(logs[0].variant),
        "base": logs[0].base,
        "h0_logs": len(logs),
        "monitored_hours": seconds.sum() / 3600.0,
        "false_alarms": count,
        "measured_per_hour": rate,
        "measured_low_95": lo,
        "measured_high_95": hi,
        "predicted_paper_per_hour": weighted("predicted_paper"),
        "predicted_clustered_per_hour": weighted("predicted_clustered"),
        "extremal_index": weighted("extremal_index"),
        "after_changes": after,
        "after_changes_time_share": time_share,
    }


def false_alarm_table(trials: list[StoredTrial]) -> pd.DataFrame:
    """Per detection variant on the H0 logs: hours, alarms, measured rate (95 %), predicted rates, and
    how many alarms start within AFTER_CHANGE_S of an operational change (with the share of the test
    time those windows cover). The full runs on the H0 logs add rows "<run> (Diagnoser events)": the
    Diagnoser's own events, beside the predictions of their detector's base variant."""
    pooled: dict[str, list[DetectionResult]] = {}
    after: dict[str, int] = {}
    window_s, test_s = 0.0, 0.0
    for trial in (t for t in trials if t.kind == "h0"):
        run = trial.run
        window_s += len(_change_windows(run)) * AFTER_CHANGE_S
        test_s += run["duration_s"] - run["calibration"][1]
        for name, v in _h0_entries(trial.result).items():
            pooled.setdefault(name, []).append(v)
            after[name] = after.get(name, 0) + _after_changes(run, v.false_alarms.alarm_starts_s)
    share = window_s / test_s if test_s else float("nan")
    return pd.DataFrame([_false_alarm_row(name, logs, after[name], share) for name, logs in pooled.items()])


def consistency_table(trials: list[StoredTrial]) -> pd.DataFrame:
    """Full runs' own false alarms on the H0 logs beside those read from their detector's statistic."""
    rows = []
    for trial in (t for t in trials if t.kind == "h0"):
        for v in trial.result.runs:
            trace = trial.result.base_trace(v.run.detector)
            rows.append(
                {
                    "run": trial.key,
                    "variant": v.run.name,
                    "diagnoser_false_alarms": v.false_alarms.false_alarms,
                    "statistic_false_alarms": None if trace is None else trace.false_alarms.false_alarms,
                    "monitored_hours": v.false_alarms.monitored_s / 3600.0,
                }
            )
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    return table.groupby("variant", as_index=False)[
        ["diagnoser_false_alarms", "statistic_false_alarms", "monitored_hours"]
    ].sum()


def detection_table(outcomes: pd.DataFrame) -> pd.DataFrame:
    """P_D per base detection variant × type × magnitude, with the number of incidents behind it."""
    base = outcomes[outcomes["base"]]
    g = base.groupby(["variant", "detector", "method", "type", "magnitude"], sort=True)
    return g.agg(incidents=("detected", "size"), p_d=("detected", "mean")).reset_index()


def run_detection_table(outcomes: pd.DataFrame) -> pd.DataFrame:
    """P_D per full Diagnoser run × type × magnitude (its own events, all its rules)."""
    g = outcomes.groupby(["variant", "type", "magnitude"], sort=True)
    return g.agg(incidents=("detected", "size"), p_d=("detected", "mean")).reset_index()


def delay_table(outcomes: pd.DataFrame) -> pd.DataFrame:
    """Median and 90th-percentile detection delay (s) per base detection variant × type."""
    hit = outcomes[outcomes["base"] & outcomes["detected"]]
    g = hit.groupby(["variant", "type"], sort=True)["delay_s"]
    return g.agg(
        detected="size", median_delay_s="median", p90_delay_s=lambda d: float(np.quantile(d, 0.9))
    ).reset_index()


def confusion_table(outcomes: pd.DataFrame) -> pd.DataFrame:
    """Counts of true type (rows) against the first event's type (columns, "missed" last), per run."""
    columns = [*INCIDENT_TYPES, MISSED]
    frames = []
    for name, sub in outcomes.groupby("variant", sort=True):
        table = pd.crosstab(sub["type"], sub["diagnosed_type"]).reindex(columns=columns, fill_value=0)
        table.insert(0, "variant", name)
        frames.append(table.reset_index().rename(columns={"type": "true_type"}))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def localization_table(outcomes: pd.DataFrame) -> pd.DataFrame:
    """Share of detected incidents placed in the right annulus position, per run × type × position."""
    scored = outcomes[outcomes["detected"] & outcomes["position_scored"]]
    g = scored.groupby(["variant", "type", "position"], sort=True)
    return g.agg(
        detected=("detected", "size"),
        correct=("position_correct", lambda s: float(s.fillna(False).astype(bool).mean())),
        not_located=("located_position", lambda s: float(s.isna().mean())),
    ).reset_index()


#: How a detected incident with a true position came out: placed right, placed wrong, or not placed.
PLACEMENTS = ("right", "wrong", "not_located")


def localization_accuracy(outcomes: pd.DataFrame, by: str) -> pd.DataFrame:
    """Shares of detected, position-scored incidents placed right, wrong and not at all, per run × type
    × ``by`` ("magnitude" or "position"); the first located event in the incident's window counts
    (metrics rule 5), so a wrong placement is one a crew would have been sent to."""
    scored = outcomes[outcomes["detected"] & outcomes["position_scored"]]
    placed = np.where(
        scored["located_position"].isna(),
        "not_located",
        np.where(scored["position_correct"].fillna(False).astype(bool), "right", "wrong"),
    )
    counts = (
        scored.assign(placement=placed)
        .groupby(["variant", "type", by, "placement"], sort=True)
        .size()
        .unstack(fill_value=0)
        .reindex(columns=list(PLACEMENTS), fill_value=0)
    )
    total = counts.sum(axis=1)
    out = counts.div(total, axis=0).assign(detected=total)
    return out[["detected", *PLACEMENTS]].reset_index().rename_axis(columns=None)


def magnitude_table(outcomes: pd.DataFrame) -> pd.DataFrame:
    """Magnitude error per run × type: median relative and absolute errors."""
    est = outcomes[outcomes["magnitude_estimate"].notna()]
    g = est.groupby(["variant", "type"], sort=True)
    return g.agg(
        estimated=("magnitude_estimate", "size"),
        unit=("magnitude_unit", "first"),
        median_rel_error=("magnitude_rel_error", "median"),
        median_abs_rel_error=("magnitude_rel_error", lambda s: float(s.abs().median())),
        median_abs_error=("magnitude_abs_error", "median"),
    ).reset_index()


def detectability_table(outcomes: pd.DataFrame, target: float) -> pd.DataFrame:
    """Smallest magnitude with P_D ≥ target per detector × N_D × P_FA × type (Weibull thresholds)."""
    rows = []
    weibull = outcomes[outcomes["method"] == "weibull"]
    for (detector, window, p_fa, kind), sub in weibull.groupby(
        ["detector", "window", "p_fa", "type"], sort=True
    ):
        curve = sub.groupby("magnitude")["detected"].mean()
        d = smallest_detectable(curve.index.to_numpy(), curve.to_numpy(), target)
        unit = sub["magnitude_unit"].iloc[0]
        rows.append(
            {
                "detector": detector,
                "window": int(window),
                "p_fa": float(p_fa),
                "type": kind,
                "unit": unit,
                "smallest_detectable": d.magnitude,
                "bound": d.bound,
                "label": d.label(unit),
            }
        )
    return pd.DataFrame(rows)


def roc_table(trials: list[StoredTrial]) -> pd.DataFrame:
    """Measured false alarms per hour (H0 logs) and P_D per type at each level of ROC_FACTORS."""
    upcross: dict[str, np.ndarray] = {}
    seconds: dict[str, float] = {}
    detector: dict[str, str] = {}
    detected: dict[str, dict[str, list[np.ndarray]]] = {}
    for trial in trials:
        for v in trial.result.detection:
            if v.roc is None:
                continue
            name = v.variant.name
            detector[name] = v.variant.detector
            if trial.kind == "h0":
                upcross[name] = upcross.get(name, 0) + np.asarray(v.roc.h0_upcrossings, dtype=float)
                seconds[name] = seconds.get(name, 0.0) + v.false_alarms.monitored_s
            else:
                per_type = detected.setdefault(name, {})
                for truth, hits in zip(trial.result.truth, v.roc.detected, strict=True):
                    per_type.setdefault(truth.type, []).append(np.asarray(hits, dtype=float))
    rows = []
    for name in upcross:
        if seconds[name] <= 0:
            continue
        per_type = detected.get(name, {})
        every = np.array([h for hits in per_type.values() for h in hits])
        for i, factor in enumerate(ROC_FACTORS):
            row = {
                "variant": name,
                "detector": detector[name],
                "factor": factor,
                "false_alarms_per_hour": upcross[name][i] / (seconds[name] / 3600.0),
                "p_d_all": float(every[:, i].mean()) if every.size else float("nan"),
            }
            row.update({f"p_d_{t}": float(np.mean([h[i] for h in hs])) for t, hs in per_type.items()})
            rows.append(row)
    return pd.DataFrame(rows)


def equal_rate_table(roc: pd.DataFrame, rates: tuple[float, ...] = EQUAL_RATE_POINTS) -> pd.DataFrame:
    """P_D (all incidents and per type) of each detector at equal measured false alarms per hour.

    Along a ROC curve both the rate and P_D fall as the threshold rises. The P_D at a rate r is read at
    the lowest threshold whose measured rate is ≤ r (conservative: no interpolation between levels);
    NaN when even the highest level exceeds r.
    """
    rows = []
    p_d_columns = [c for c in roc.columns if c.startswith("p_d_")]
    for name, curve in roc.groupby("variant", sort=False):
        curve = curve.sort_values("factor")
        for rate in rates:
            ok = curve[curve["false_alarms_per_hour"] <= rate]
            pick = ok.iloc[0] if len(ok) else None
            rows.append(
                {
                    "variant": name,
                    "detector": curve["detector"].iloc[0],
                    "rate_at_most": rate,
                    "factor": float("nan") if pick is None else pick["factor"],
                    "measured_per_hour": float("nan") if pick is None else pick["false_alarms_per_hour"],
                    **{c: float("nan") if pick is None else pick[c] for c in p_d_columns},
                }
            )
    return pd.DataFrame(rows)


def product_table(trials: list[StoredTrial], runs: pd.DataFrame) -> pd.DataFrame:
    """The full Diagnoser runs as an operator meets them, per noise scale and pooled: P_D over every
    incident log (the grid includes magnitudes below the reporting floors) beside the false alarms per
    monitored hour of their own events on the incident-free logs (95 % interval)."""
    counts: dict[tuple[str, object], list[float]] = {}
    for trial in (t for t in trials if t.kind == "h0"):
        for v in trial.result.runs:
            for key in ((v.run.name, trial.run["noise_scale"]), (v.run.name, "all")):
                c = counts.setdefault(key, [0, 0.0])
                c[0] += v.false_alarms.false_alarms
                c[1] += v.false_alarms.monitored_s / 3600.0
    rows = []

    def order(item) -> tuple:
        (name, noise), _ = item
        return (name, noise == "all", 0.0 if noise == "all" else float(noise))

    for (name, noise), (count, hours) in sorted(counts.items(), key=order):
        sub = runs[runs["variant"] == name] if not runs.empty else runs
        if noise != "all" and not sub.empty:
            sub = sub[sub["noise_scale"] == noise]
        rate, lo, hi = rate_with_interval(int(count), hours)
        rows.append(
            {
                "variant": name,
                "noise_scale": noise,
                "incidents": len(sub),
                "p_d": float(sub["detected"].mean()) if len(sub) else float("nan"),
                "monitored_hours": hours,
                "false_alarms": int(count),
                "false_alarms_per_hour": rate,
                "low_95": lo,
                "high_95": hi,
            }
        )
    return pd.DataFrame(rows)


def context_delay_table(transient: pd.DataFrame, steady: pd.DataFrame) -> pd.DataFrame:
    """Per full run × type × onset context (``steady``: the incident logs of the same types and
    magnitudes): logs, detected share, median and largest delay (s), typed share of the detected."""
    sizes = transient[["type", "magnitude"]].drop_duplicates()
    same = steady.merge(sizes, on=["type", "magnitude"]).assign(onset_context="steady")
    both = pd.concat([same, transient], ignore_index=True)
    g = both.groupby(["variant", "type", "onset_context"], sort=True)
    table = g.agg(
        logs=("detected", "size"),
        detected=("detected", "mean"),
        median_delay_s=("delay_s", "median"),
        max_delay_s=("delay_s", "max"),
    )
    typed = both[both["detected"]].groupby(["variant", "type", "onset_context"])["type_correct"].mean()
    return table.assign(typed=typed).reset_index()


def _profile(run: dict) -> str:
    """The operating profile of a log, as the blind-time figure names it."""
    if run["kind"] == "transient":
        return f"onset {run['onset_context']}"
    changes = len(run["pump_changes"]) + len(run["choke_changes"])
    label = "incident-free" if run["kind"] == "h0" else "incident, steady"
    return f"{label}, {changes} changes" if changes else label


def blind_time_table(trials: list[StoredTrial]) -> pd.DataFrame:
    """Per full run × operating profile (the log kind, its operating changes or its onset context): logs,
    and the mean share of the pumps-on time with detection off (``blind_share``) and with the GLRTs off
    (``glrt_blind_share``: the flow balance aside); result files written before those shares: no row."""
    rows = [
        {
            "variant": v.run.name,
            "profile": _profile(t.run),
            "blind_share": 1.0 - v.monitored,
            "glrt_blind_share": 1.0 - v.circulating,
        }
        for t in trials
        for v in t.result.runs
        if v.monitored is not None and v.circulating is not None
    ]
    if not rows:
        return pd.DataFrame()
    g = pd.DataFrame(rows).groupby(["variant", "profile"], sort=True)
    return g.agg(
        logs=("blind_share", "size"),
        blind_share=("blind_share", "mean"),
        glrt_blind_share=("glrt_blind_share", "mean"),
    ).reset_index()


def summarize(trials: list[StoredTrial], target: float = 0.9) -> dict[str, pd.DataFrame]:
    """Every table of the report, keyed by its file name stem."""
    detections = detection_outcomes(trials)
    runs = run_outcomes(trials)
    tables = {
        "detection_outcomes": detections,
        "run_outcomes": runs,
        "false_alarms": false_alarm_table(trials),
        "consistency": consistency_table(trials),
        "product": product_table(trials, runs),
        "notices": pd.DataFrame(
            [{"run": t.key, "notice": n} for t in trials for n in t.result.notices],
            columns=["run", "notice"],
        ),
    }
    if not detections.empty:
        tables.update(
            detection=detection_table(detections),
            delays=delay_table(detections),
            detectability=detectability_table(detections, target),
        )
    if not runs.empty:
        tables.update(
            run_detection=run_detection_table(runs),
            run_delays=delay_table(runs.assign(base=True)),
            confusion=confusion_table(runs),
            localization=localization_table(runs),
            magnitude_error=magnitude_table(runs),
        )
    transient = run_outcomes(trials, "transient")
    if not transient.empty and not runs.empty:
        tables.update(transient_outcomes=transient, context_delays=context_delay_table(transient, runs))
    blind = blind_time_table(trials)
    if not blind.empty:
        tables["blind_time"] = blind
    roc = roc_table(trials)
    tables["roc"] = roc
    tables["equal_rate"] = equal_rate_table(roc) if not roc.empty else pd.DataFrame()
    return tables


def write_tables(tables: dict[str, pd.DataFrame], folder: Path) -> None:
    """``<stem>.csv`` for each table and ``summary.json`` with the aggregated ones (records)."""
    folder.mkdir(parents=True, exist_ok=True)
    for stem, table in tables.items():
        table.to_csv(folder / f"{stem}.csv", index=False)
    summary = {
        stem: json.loads(t.to_json(orient="records"))
        for stem, t in tables.items()
        if not stem.endswith("_outcomes")
    }
    (folder / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")

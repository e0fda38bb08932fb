"""The report's "paper's claims on our data": plain sentences generated from the tables, so that they
stay true when the evaluation is re-run."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from drilldiag.evaluation import aggregate, metrics
from drilldiag.evaluation.records import FullRun
from drilldiag.evaluation.text import number
from drilldiag.vocabulary import DETECTOR_LABELS

#: Two detectors' P_D closer than this are called a tie.
TIE = 0.02


def _who(row) -> str:
    """Whose false alarms a row of the false-alarm table counts."""
    if row.source == "statistic":
        return DETECTOR_LABELS[row.detector] + " (its statistic)"
    return f"the Diagnoser's own events ({FullRun.parse(row.variant).name})"


def _fa_sentence(row) -> str:
    def inside(x: float) -> str:
        return "inside" if row.measured_low_95 <= x <= row.measured_high_95 else "outside"

    measured = (
        f"we measured {number(row.measured_per_hour)} /h ({row.false_alarms} alarms in "
        f"{row.monitored_hours:.1f} h; 95 % interval {number(row.measured_low_95)}–"
        f"{number(row.measured_high_95)})"
    )
    if row.method == "rate":
        return (
            f"- **Rate-calibrated threshold, {row.detector}:** target "
            f"{number(row.predicted_paper_per_hour)} /h; "
            f"{measured}: the target is {inside(row.predicted_paper_per_hour)} the interval."
        )
    holds = "holds" if inside(row.predicted_paper_per_hour) == "inside" else "does not hold"
    return (
        f"- **Predicted false-alarm rate, {_who(row)} at P_FA = {row.p_fa:.0e}:** the "
        f"paper's formula predicts {number(row.predicted_paper_per_hour)} /h; {measured}. The paper's claim "
        f"{holds} on our data. The cluster-corrected prediction, "
        f"{number(row.predicted_clustered_per_hour)} /h, "
        f"is {inside(row.predicted_clustered_per_hour)} the interval."
    )


def _false_alarm_claims(fa: pd.DataFrame) -> list[str]:
    """The predicted rate against the measured one per base variant, and where the false alarms start."""
    lines = [_fa_sentence(row) for row in fa[fa["base"]].itertuples()]
    for row in fa[fa["base"] & (fa["false_alarms"] > 0)].itertuples():
        lines.append(
            f"- **Where the false alarms come from, {_who(row)}:** {row.after_changes} of "
            f"{row.false_alarms} start within {aggregate.AFTER_CHANGE_S:.0f} s after a pump-rate change or "
            "choke set-point move, windows that cover "
            f"{number(row.after_changes_time_share * 100, 2)} % of the time; the rest arise in steady "
            "circulation."
        )
    return lines


def _equal_rate_claims(eq: pd.DataFrame) -> list[str]:
    """Is the t-GLRT superior to the Gaussian baselines at equal measured false-alarm rate?"""
    lines = []
    for rate, sub in eq.groupby("rate_at_most") if not eq.empty else []:
        parts = ", ".join(f"{DETECTOR_LABELS[r.detector]} {number(r.p_d_all)}" for r in sub.itertuples())
        t_row, others = sub[sub["detector"] == "t"], sub[sub["detector"] != "t"]
        if t_row.empty or others.empty or not others["p_d_all"].notna().any():
            continue
        t_pd, best = float(t_row["p_d_all"].iloc[0]), float(others["p_d_all"].max())
        if not math.isfinite(t_pd):
            verdict = "cannot be judged (the t-GLRT never gets this rate on the threshold grid)"
        elif t_pd > best + TIE:
            verdict = "holds"
        elif abs(t_pd - best) <= TIE:
            verdict = f"does not hold: they tie within {TIE:.2f}"
        else:
            verdict = "does not hold: a Gaussian baseline detects more"
        lines.append(
            "- **t-GLRT against the Gaussian baselines at equal measured false-alarm rate "
            f"(≤ {number(rate)} /h):** "
            f"P_D over all incidents: {parts}. The claim that the t-GLRT is superior {verdict}."
        )
    return lines


def _product_claims(product: pd.DataFrame) -> list[str]:
    """The full runs as delivered, pooled over noise scales (when there are several to compare)."""
    pooled = product[product["noise_scale"] == "all"] if not product.empty else product
    if len(pooled) <= 1:
        return []
    parts = "; ".join(
        f"{r.variant}: P_D {number(r.p_d)}, {number(r.false_alarms_per_hour)} false alarms /h"
        for r in pooled.itertuples()
    )
    return [
        "- **The Diagnoser with each detector, as delivered (its own events, each at its own "
        f"calibrated threshold):** {parts}. These pairs are not at equal false-alarm rate; the "
        "comparison at equal rate is the one above."
    ]


def _isolation_claims(conf: pd.DataFrame) -> list[str]:
    """Does each full run give the detected incidents their right type?"""
    lines = []
    for name in [] if conf.empty else conf["variant"].unique():
        sub = conf[conf["variant"] == name].set_index("true_type").drop(columns="variant")
        detected = sub.drop(columns=metrics.MISSED).sum(axis=1)
        right = pd.Series({t: sub.loc[t, t] if t in sub.columns else 0 for t in sub.index})
        share = (right / detected.replace(0, np.nan)).dropna()
        overall = right.sum() / detected.sum() if detected.sum() else float("nan")
        parts = ", ".join(f"{t.replace('_', ' ')} {number(v, 2)}" for t, v in share.items())
        good = [t.replace("_", " ") for t, v in share.items() if v >= 0.9]
        bad = [t.replace("_", " ") for t, v in share.items() if v < 0.9]
        verdict = (
            "the paper's claim of correct isolation holds for every type"
            if not bad
            else "the paper's claim of correct isolation holds for "
            f"{', '.join(good) or 'no type'} and not for {', '.join(bad)} (share below 0.9)"
        )
        lines.append(
            f"- **Isolation of the type, run {name}:** a share {number(overall, 2)} of the detected "
            f"incidents get the right type from their first event ({parts}): {verdict}."
        )
    return lines


def claims(tables: dict[str, pd.DataFrame]) -> list[str]:
    """Plain statements comparing the paper's claims with the numbers."""
    lines = _false_alarm_claims(tables["false_alarms"])
    lines += _equal_rate_claims(tables.get("equal_rate", pd.DataFrame()))
    lines += _product_claims(tables.get("product", pd.DataFrame()))
    lines += _isolation_claims(tables.get("confusion", pd.DataFrame()))
    notices = tables.get("notices", pd.DataFrame())
    if not notices.empty:
        lines.append(
            f"- {len(notices)} notices (failed calibrations, rejected logs) left runs out: `notices.csv`."
        )
    return lines

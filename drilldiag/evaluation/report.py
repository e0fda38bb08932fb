"""docs/evaluation.md and its PNG plots, from the tables of aggregate.summarize.

The text states what was simulated, the scoring rules, the figures per detector and, in "The paper's
claims on our data", plain sentences generated from the numbers (so they stay true when re-run).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from drilldiag.evaluation import aggregate, detectability, metrics
from drilldiag.evaluation.spec import EvaluationSpec
from drilldiag.vocabulary import INCIDENT_TYPES

DETECTOR_NAMES = {
    "t": "t-GLRT (whitened)",
    "gaussian": "Gaussian GLRT (raw)",
    "univariate": "univariate Gaussian",
}
COLOURS = {"t": "tab:blue", "gaussian": "tab:orange", "univariate": "tab:green"}
CAVEATS = (
    "- **Two ways of counting.** Detection variants read each detector's statistic against its own "
    "threshold with the event builder's stretch rules; the full runs are the Diagnoser's own events, "
    "which also pass its other rules (for example a floor on the isolated magnitude). Compare detectors "
    "on the first, judge the product on the second; the consistency table shows how far they differ.",
    "- **Few incidents per cell.** A P_D from n incidents has a binomial standard error up to "
    "0.5/√n; the `incidents` counts are in `detection.csv`. The detectability figures inherit that.",
    "- **Thresholds targeted at a rate** (peaks over threshold) need at least 30 exceedance clusters in "
    "the calibration interval, hours of H0 data; the logs here calibrate on minutes, so that method is "
    "left out of the bundled specs (it raised CalibrationError on every log tried).",
    "- **Measured rates at other N_D** are not measured: the incident-free logs run at the base N_D only "
    "(each further N_D is another full diagnosis of 100 h).",
    "- **Our own simulator** generated every log. The project is judged on scenarios generated "
    "independently; these figures say how the method behaves on physics we modelled, not on a rig.",
)
#: Two detectors' P_D closer than this are called a tie.
TIE = 0.02


def _fmt(x, digits: int = 3) -> str:
    if x is None:
        return "–"
    if isinstance(x, bool | np.bool_):
        return str(bool(x))
    if isinstance(x, int | np.integer):
        return str(int(x))
    x = float(x)
    if not math.isfinite(x):
        return "–"
    if x != 0 and (abs(x) < 1e-3 or abs(x) >= 1e5):
        return f"{x:.2e}"
    return f"{x:.{digits}g}"


def _markdown(frame: pd.DataFrame) -> str:
    if frame.empty:
        return "_(no data)_\n"
    head = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = [
        "| " + " | ".join(v if isinstance(v, str) else _fmt(v) for v in row) + " |"
        for row in frame.itertuples(index=False)
    ]
    return "\n".join([head, rule, *body]) + "\n"


def _save(fig, path: Path, images: list[Path], legend_from=None, legend_columns: int = 6) -> None:
    """Write the figure; with ``legend_from`` (an axes) its legend goes below all panels."""
    if legend_from is None:
        fig.tight_layout()
    else:
        handles, labels = legend_from.get_legend_handles_labels()
        fig.legend(
            handles,
            labels,
            loc="lower center",
            ncol=min(len(labels), legend_columns),
            fontsize=7,
            frameon=False,
        )
        fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    images.append(path)


def _units(tables: dict[str, pd.DataFrame]) -> pd.Series:
    return tables["detection_outcomes"].groupby("type")["magnitude_unit"].first()


def _types(frame: pd.DataFrame) -> list[str]:
    return [t for t in INCIDENT_TYPES if t in set(frame["type"])]


def _magnitude_axis(ax, magnitudes: np.ndarray, label: str) -> None:
    """Log axis labelled at the simulated magnitudes only (minor-tick labels collide on short ranges)."""
    ax.set_xscale("log")
    ax.set_xticks(magnitudes, [f"{m:g}" for m in magnitudes], fontsize=8)
    ax.minorticks_off()
    ax.set_xlabel(label)


#: Line style of each isolation rule's full-run curve.
RUN_STYLES = {"likelihood": "s--", "paper": "^:"}


def plot_detection(tables: dict[str, pd.DataFrame], path: Path, images: list[Path]) -> None:
    det = tables["detection"]
    det = det[det["method"] == "weibull"]
    runs = tables.get("run_detection", pd.DataFrame())
    types, units = _types(det), _units(tables)
    fig, axes = plt.subplots(1, len(types), figsize=(3.1 * len(types), 3.6), squeeze=False)
    for ax, kind in zip(axes[0], types, strict=True):
        for detector, d in det[det["type"] == kind].groupby("detector", sort=False):
            ax.plot(
                d["magnitude"], d["p_d"], "o-", color=COLOURS.get(detector), label=DETECTOR_NAMES[detector]
            )
        for name, d in runs[runs["type"] == kind].groupby("variant", sort=False) if not runs.empty else []:
            detector, isolation = name.split("/")
            ax.plot(
                d["magnitude"],
                d["p_d"],
                RUN_STYLES.get(isolation, "s--"),
                ms=4,
                color=COLOURS.get(detector),
                alpha=0.6,
                label=f"Diagnoser events, {name}",
            )
        ax.axhline(0.9, color="grey", lw=0.8, ls="--")
        ax.set_ylim(-0.03, 1.03)
        ax.set_title(kind.replace("_", " "), fontsize=10)
        _magnitude_axis(
            ax,
            np.sort(det.loc[det["type"] == kind, "magnitude"].unique()),
            f"magnitude ({units.get(kind, '')})",
        )
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("probability of detection")
    _save(fig, path, images, legend_from=axes[0][0], legend_columns=6)


def _tick_label(variant: str) -> str:
    """Axis label in lines: "t/weibull/N150/1e-06" → t, weibull; "t/likelihood (Diagnoser events)" →
    t, likelihood, Diagnoser."""
    if variant.endswith(" (Diagnoser events)"):
        return variant.removesuffix(" (Diagnoser events)").replace("/", "\n") + "\nDiagnoser"
    return variant.rsplit("/N", 1)[0].replace("/", "\n")


def plot_false_alarms(fa: pd.DataFrame, path: Path, images: list[Path]) -> None:
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    x = np.arange(len(fa))
    floor = 1e-4
    measured = fa["measured_per_hour"].clip(lower=floor).to_numpy()
    low = fa["measured_low_95"].clip(lower=floor).to_numpy()
    high = fa["measured_high_95"].to_numpy()
    ax.errorbar(
        x,
        measured,
        yerr=[measured - low, high - measured],
        fmt="o",
        color="black",
        capsize=4,
        label="measured (95 % interval)",
    )
    ax.scatter(
        x - 0.18,
        fa["predicted_paper_per_hour"].clip(lower=floor),
        marker="v",
        color="tab:red",
        label="paper: P_FA·f_s·3600/N_D (rate: target)",
    )
    ax.scatter(
        x + 0.18,
        fa["predicted_clustered_per_hour"].clip(lower=floor),
        marker="^",
        color="tab:purple",
        label="cluster-corrected: θ·P_FA·f_s·3600 (rate: target)",
    )
    ax.set_yscale("log")
    ax.set_xticks(x, [_tick_label(v) for v in fa["variant"]], fontsize=8)
    ax.set_ylabel("false alarms per hour")
    ax.grid(alpha=0.3, which="both", axis="y")
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"incident-free logs, {fa['monitored_hours'].max():.1f} monitored hours", fontsize=9)
    _save(fig, path, images)


def plot_roc(roc: pd.DataFrame, path: Path, images: list[Path]) -> None:
    fig, ax = plt.subplots(figsize=(5.6, 4.0))
    for name, curve in roc.groupby("variant", sort=False):
        detector = curve["detector"].iloc[0]
        curve = curve.sort_values("factor")
        rate = curve["false_alarms_per_hour"].clip(lower=1e-2)
        ax.plot(
            rate, curve["p_d_all"], "-", color=COLOURS.get(detector), label=DETECTOR_NAMES.get(detector, name)
        )
        at_h = int((curve["factor"] - 1.0).abs().argmin())
        ax.plot(rate.iloc[at_h], curve["p_d_all"].iloc[at_h], "o", color=COLOURS.get(detector))
    ax.set_xscale("log")
    ax.set_xlabel("measured false alarms per hour (incident-free logs; 0 drawn at 0.01)")
    ax.set_ylabel("P_D, all incidents")
    ax.set_title("threshold = factor × calibrated Weibull h (dot: factor 1)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    _save(fig, path, images)


def plot_confusion(confusion: pd.DataFrame, variant: str, path: Path, images: list[Path]) -> None:
    sub = confusion[confusion["variant"] == variant].set_index("true_type").drop(columns="variant")
    counts = sub.to_numpy(dtype=float)
    share = counts / np.maximum(counts.sum(axis=1, keepdims=True), 1)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.imshow(share, cmap="Blues", vmin=0, vmax=1)
    for (i, j), c in np.ndenumerate(counts):
        ax.text(j, i, f"{int(c)}", ha="center", va="center", color="white" if share[i, j] > 0.6 else "black")
    ax.set_xticks(range(sub.shape[1]), [c.replace("_", "\n") for c in sub.columns], fontsize=8)
    ax.set_yticks(range(sub.shape[0]), [c.replace("_", " ") for c in sub.index], fontsize=8)
    ax.set_xlabel("diagnosed type (first event in the incident's window)")
    ax.set_ylabel("true type")
    ax.set_title(f"type confusion, run {variant}", fontsize=9)
    _save(fig, path, images)


def plot_detectability(grid: pd.DataFrame, magnitudes: dict, path: Path, images: list[Path]) -> None:
    """Smallest detected magnitude against N_D: colour = P_FA, line style = detector; the grid's
    smallest magnitude is drawn where P_D ≥ 0.9 already there, nothing where it is never reached."""
    types = _types(grid)
    fig, axes = plt.subplots(1, len(types), figsize=(3.1 * len(types), 3.6), squeeze=False)
    styles = {"t": "o-", "gaussian": "s--", "univariate": "^:"}
    p_fas = sorted(grid["p_fa"].unique())
    colours = dict(zip(p_fas, plt.get_cmap("viridis")(np.linspace(0.1, 0.85, len(p_fas))), strict=True))
    windows = np.sort(grid["window"].unique())
    for ax, kind in zip(axes[0], types, strict=True):
        sub = grid[grid["type"] == kind]
        for (detector, p_fa), line in sub.groupby(["detector", "p_fa"]):
            line = line.sort_values("window")
            ax.plot(
                line["window"],
                line["smallest_detectable"],
                styles.get(detector, "o-"),
                color=colours[p_fa],
                ms=4,
                label=f"{detector}, P_FA {p_fa:.0e}",
            )
        ax.set_xscale("log")
        ax.set_xticks(windows, [str(int(w)) for w in windows], fontsize=8)
        ax.set_yscale("log")
        ticks = magnitudes[kind]
        ax.set_yticks(ticks, [f"{m:g}" for m in ticks], fontsize=8)
        ax.set_ylim(ticks[0] / 1.2, ticks[-1] * 1.2)
        ax.minorticks_off()
        ax.set_title(kind.replace("_", " "), fontsize=10)
        ax.set_xlabel("N_D (samples)")
        ax.grid(alpha=0.3, which="both")
        ax.set_ylabel(f"smallest with P_D ≥ 0.9 ({sub['unit'].iloc[0]})", fontsize=8)
    _save(fig, path, images, legend_from=axes[0][0], legend_columns=9)


def _who(row) -> str:
    if row.source == "statistic":
        return DETECTOR_NAMES[row.detector] + " (its statistic)"
    return f"the Diagnoser's own events ({row.variant.split(' ')[0]})"


def _fa_sentence(row) -> str:
    def inside(x: float) -> str:
        return "inside" if row.measured_low_95 <= x <= row.measured_high_95 else "outside"

    measured = (
        f"we measured {_fmt(row.measured_per_hour)} /h ({row.false_alarms} alarms in "
        f"{row.monitored_hours:.1f} h; 95 % interval {_fmt(row.measured_low_95)}–"
        f"{_fmt(row.measured_high_95)})"
    )
    if row.method == "rate":
        return (
            f"- **Rate-calibrated threshold, {row.detector}:** target "
            f"{_fmt(row.predicted_paper_per_hour)} /h; "
            f"{measured}: the target is {inside(row.predicted_paper_per_hour)} the interval."
        )
    holds = "holds" if inside(row.predicted_paper_per_hour) == "inside" else "does not hold"
    return (
        f"- **Predicted false-alarm rate, {_who(row)} at P_FA = {row.p_fa:.0e}:** the "
        f"paper's formula predicts {_fmt(row.predicted_paper_per_hour)} /h; {measured}. The paper's claim "
        f"{holds} on our data. The cluster-corrected prediction, "
        f"{_fmt(row.predicted_clustered_per_hour)} /h, "
        f"is {inside(row.predicted_clustered_per_hour)} the interval."
    )


def _claims(tables: dict[str, pd.DataFrame]) -> list[str]:
    """Plain statements comparing the paper's claims with the numbers."""
    fa = tables["false_alarms"]
    lines = [_fa_sentence(row) for row in fa[fa["base"]].itertuples()]
    for row in fa[fa["base"] & (fa["false_alarms"] > 0)].itertuples():
        lines.append(
            f"- **Where the false alarms come from, {_who(row)}:** {row.after_changes} of "
            f"{row.false_alarms} start within {aggregate.AFTER_CHANGE_S:.0f} s after a pump-rate change or "
            "choke set-point move, windows that cover "
            f"{_fmt(row.after_changes_time_share * 100, 2)} % of the time; the rest arise in steady "
            "circulation."
        )
    eq = tables.get("equal_rate", pd.DataFrame())
    for rate, sub in eq.groupby("rate_at_most") if not eq.empty else []:
        parts = ", ".join(f"{DETECTOR_NAMES[r.detector]} {_fmt(r.p_d_all)}" for r in sub.itertuples())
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
            f"(≤ {_fmt(rate)} /h):** "
            f"P_D over all incidents: {parts}. The claim that the t-GLRT is superior {verdict}."
        )
    product = tables.get("product", pd.DataFrame())
    pooled = product[product["noise_scale"] == "all"] if not product.empty else product
    if len(pooled) > 1:
        parts = "; ".join(
            f"{r.variant}: P_D {_fmt(r.p_d)}, {_fmt(r.false_alarms_per_hour)} false alarms /h"
            for r in pooled.itertuples()
        )
        lines.append(
            "- **The Diagnoser with each detector, as delivered (its own events, each at its own "
            f"calibrated threshold):** {parts}. These pairs are not at equal false-alarm rate; the "
            "comparison at equal rate is the one above."
        )
    conf = tables.get("confusion", pd.DataFrame())
    for name in [] if conf.empty else conf["variant"].unique():
        sub = conf[conf["variant"] == name].set_index("true_type").drop(columns="variant")
        detected = sub.drop(columns=metrics.MISSED).sum(axis=1)
        right = pd.Series({t: sub.loc[t, t] if t in sub.columns else 0 for t in sub.index})
        share = (right / detected.replace(0, np.nan)).dropna()
        overall = right.sum() / detected.sum() if detected.sum() else float("nan")
        parts = ", ".join(f"{t.replace('_', ' ')} {_fmt(v, 2)}" for t, v in share.items())
        good = [t.replace("_", " ") for t, v in share.items() if v >= 0.9]
        bad = [t.replace("_", " ") for t, v in share.items() if v < 0.9]
        verdict = (
            "the paper's claim of correct isolation holds for every type"
            if not bad
            else "the paper's claim of correct isolation holds for "
            f"{', '.join(good) or 'no type'} and not for {', '.join(bad)} (share below 0.9)"
        )
        lines.append(
            f"- **Isolation of the type, run {name}:** a share {_fmt(overall, 2)} of the detected incidents "
            f"get the right type from their first event ({parts}): {verdict}."
        )
    notices = tables.get("notices", pd.DataFrame())
    if not notices.empty:
        lines.append(
            f"- {len(notices)} notices (failed calibrations, rejected logs) left runs out: `notices.csv`."
        )
    return lines


def _last_invocation(last: dict | None) -> list[str]:
    """The cost of the last invocation that executed runs (``last_invocation.json`` in the results)."""
    if not last:
        return []
    return [
        f"Last invocation that ran simulations ({last['finished']}, code {last['code']}): "
        f"{last['executed_runs']} runs executed and {last['reused_runs']} reused in "
        f"{last['wall_minutes']:.1f} min wall time on {last['workers']} worker processes.",
        "",
    ]


def _intro(spec: EvaluationSpec, meta: dict) -> list[str]:
    layout, h0 = spec.incident_log, spec.h0
    points = ", ".join(
        f"{op.name} ({op.pump_flow_lpm:.0f} L/min, {op.choke_pressure_bar:.0f} bar)"
        for op in spec.operating_points
    )
    grids = [
        f"  - {g.type.replace('_', ' ')}: positions {list(g.positions)}, magnitudes {list(g.magnitudes)}"
        for g in spec.incidents
    ]
    runs = ", ".join(f"{d}/{i}" for d, i in spec.runs)
    partial = []
    if meta["runs"] < meta["planned_runs"]:
        partial = [
            f"**Partial evaluation: {meta['runs']} of the spec's {meta['planned_runs']} runs had finished "
            "when this report was written** (`drilldiag evaluate --report-only`). Run `make evaluate` to "
            "finish the rest; finished runs are reused.",
            "",
        ]
    return [
        "# Evaluation: how good each detector is, and where its limits are",
        "",
        *partial,
        f"Generated by `drilldiag evaluate {spec.name}`: {meta['runs']} simulated logs "
        f"({meta['incident_runs']} with one incident, {meta['h0_runs']} incident-free), "
        f"{meta['simulated_hours']:.1f} simulated hours, {meta['compute_minutes']:.1f} process-minutes of "
        f"simulation and diagnosis in all ({meta['workers']} processes; "
        + (
            "this report was written from the runs already finished, `--report-only`). "
            if meta.get("report_only")
            else f"this invocation took {meta['wall_minutes']:.1f} min). "
        )
        + f"Tables (CSV, `summary.json`) and one JSON per run: `{meta['results']}`. Code: "
        f"{meta.get('code', 'unknown')} when the report was written (runs reused from earlier "
        "invocations carry the code of their time).",
        "",
        *_last_invocation(meta.get("last_invocation")),
        "## What was simulated and run",
        "",
        f"- Incident logs: seeds {list(spec.seeds)} × noise scales {list(spec.noise_scales)} × operating "
        f"points {points}. Each log: {layout.calibration_s:.0f} s H0 calibration, the incident from "
        f"{layout.onset_s:.0f} s for {layout.duration_s:.0f} s (ramp {layout.ramp_s:.0f} s), then "
        f"{layout.tail_s:.0f} s.",
        *grids,
        f"- Incident-free logs: {h0.hours:g} h in {h0.log_hours:g} h logs, each calibrated on its first "
        f"{h0.calibration_s:.0f} s, then {h0.pump_steps} pump-rate steps, {h0.choke_moves} choke set-point "
        f"moves and {h0.pump_stops} pump stop(s) at seeded random times"
        + (
            f"; N_I = {spec.detection_only_window_localization} there (detection never reads it; it "
            "only names an event's position)."
            if spec.detection_only_window_localization
            else "."
        ),
        f"- Full Diagnoser runs (type, position, magnitude scored): {runs}, N_D = "
        f"{spec.settings.window_detection}, N_I = {spec.settings.window_localization}, P_FA = "
        f"{spec.settings.p_fa_detection:g}, Weibull thresholds.",
        f"- Detection variants (detection, delay, false alarms): detectors {list(spec.detectors)} × "
        "threshold "
        f"methods {list(spec.threshold_methods)}; detectability grid N_D {list(spec.windows)} × P_FA "
        f"{list(spec.p_fas)}. How these are read from the statistics: `drilldiag/evaluation/trial.py`.",
        "",
    ]


def write_report(
    tables: dict[str, pd.DataFrame], spec: EvaluationSpec, meta: dict, doc_path: Path, image_dir: Path
) -> list[Path]:
    """Write the markdown report and its PNGs; return the PNG paths (look at each one)."""
    image_dir.mkdir(parents=True, exist_ok=True)
    doc_path.parent.mkdir(parents=True, exist_ok=True)
    rel = Path(os.path.relpath(image_dir, doc_path.parent))
    images: list[Path] = []
    out = _intro(spec, meta)
    out += [
        "## Scoring rules",
        "",
        (metrics.__doc__ or "").split("\n\n", 1)[1].strip(),
        "",
        f"Here the settle time is {spec.settle_s:.0f} s. Smallest detectable magnitude:",
        "",
        (detectability.__doc__ or "").split("\n\n", 1)[1].strip(),
        "",
    ]
    if "detection" in tables:
        plot_detection(tables, image_dir / "eval_detection.png", images)
        det = tables["detection"]
        wide = det.pivot_table(index=["type", "magnitude"], columns="variant", values="p_d").reset_index()
        out += [
            "## Probability of detection per incident type and magnitude",
            "",
            f"![P_D against magnitude]({rel / 'eval_detection.png'})",
            "",
            f"Each figure pools seeds, positions, noise scales and operating points "
            f"({int(det['incidents'].min())}–{int(det['incidents'].max())} incidents per cell).",
            "",
            _markdown(wide),
            "The same for the full Diagnoser runs (their own events, after every rule of the Diagnoser, "
            "including any floor on the isolated magnitude; dashed in the plot):",
            "",
            _markdown(
                tables["run_detection"]
                .pivot_table(index=["type", "magnitude"], columns="variant", values="p_d")
                .reset_index()
            )
            if "run_detection" in tables
            else "",
            "## Detection delay",
            "",
            "Seconds from the incident's onset (start of its ramp) to the first event, detected incidents "
            "only.",
            "",
            _markdown(tables["delays"]),
            "Full Diagnoser runs:",
            "",
            _markdown(tables["run_delays"]) if "run_delays" in tables else "",
        ]
    fa = tables["false_alarms"]
    if not fa.empty:
        base = fa[fa["base"]].reset_index(drop=True)
        plot_false_alarms(base, image_dir / "eval_false_alarms.png", images)
        cols = [
            "variant",
            "source",
            "monitored_hours",
            "false_alarms",
            "measured_per_hour",
            "measured_low_95",
            "measured_high_95",
            "predicted_paper_per_hour",
            "predicted_clustered_per_hour",
            "extremal_index",
            "after_changes",
        ]
        share = float(base["after_changes_time_share"].iloc[0]) * 100
        out += [
            "## False alarms per hour: measured against predicted",
            "",
            f"![false alarms]({rel / 'eval_false_alarms.png'})",
            "",
            "Measured on the incident-free logs, monitored time only (pump ramps, stops and re-referencing "
            "excluded). Predicted: the paper's formula P_FA·f_s·3600/N_D, and the cluster-corrected "
            "θ·P_FA·f_s·3600 with θ the extremal index of g on each log's calibration interval at its 99th "
            "percentile. For rate-calibrated thresholds both columns show the target rate. "
            f"`after_changes`: alarms starting within {aggregate.AFTER_CHANGE_S:.0f} s after a pump-rate "
            f"change or choke set-point move began; those windows cover {_fmt(share, 2)} % of the test time.",
            "",
            _markdown(base[cols]),
            "Every P_FA of the detectability grid at the base N_D, measured the same way:",
            "",
            _markdown(fa[(fa["method"] == "weibull") & (fa["source"] == "statistic")][cols]),
        ]
        product = tables.get("product", pd.DataFrame())
        if not product.empty:
            out += [
                "The Diagnoser as an operator meets it: each full run's own events, false alarms per "
                "monitored hour on the incident-free logs and P_D over the incident logs, per noise scale "
                "of the simulated sensors and pooled:",
                "",
                _markdown(product),
            ]
        if not tables["consistency"].empty:
            out += [
                "Check of the statistic-based counting against the Diagnoser's own events (same H0 logs):",
                "",
                _markdown(tables["consistency"]),
            ]
    roc = tables.get("roc", pd.DataFrame())
    if not roc.empty:
        plot_roc(roc, image_dir / "eval_roc.png", images)
        out += [
            "## Detectors at equal measured false-alarm rate",
            "",
            f"![ROC]({rel / 'eval_roc.png'})",
            "",
            "Each curve scales every log's calibrated Weibull threshold h by a common factor (1/16 to 16), "
            "then measures the false-alarm rate on the incident-free logs and P_D on the incident logs "
            "with the same scoring rules. The table reads each curve at the lowest factor whose measured "
            "rate is at most the stated rate. Where a curve turns down at the right (factors below 1, "
            "several false alarms per hour) alarms run together: an event that began before an "
            "incident's onset does not count for it (scoring rule 2), so that part shows the scoring "
            "rule, not the detector.",
            "",
            _markdown(tables["equal_rate"]),
        ]
    if "confusion" in tables:
        conf = tables["confusion"]
        for name in conf["variant"].unique():
            path = image_dir / f"eval_confusion_{name.replace('/', '_')}.png"
            plot_confusion(conf, name, path, images)
        out += [
            "## Type confusion",
            "",
            *[
                f"![confusion {n}]({rel / ('eval_confusion_' + n.replace('/', '_') + '.png')})"
                for n in conf["variant"].unique()
            ],
            "",
            "Rows: true type; columns: type of the first event in the incident's window (counts).",
            "",
            _markdown(conf),
            "## Localization accuracy per position",
            "",
            "Share of detected incidents whose first located event names the true annulus segment; "
            "`not_located`: detected, but no event in the window carried a position.",
            "",
            _markdown(tables["localization"]),
            "## Magnitude error",
            "",
            "Estimate − truth from the first event of the true type; relative error = that / truth.",
            "",
            _markdown(tables["magnitude_error"]),
        ]
    if "detectability" in tables:
        grid = tables["detectability"]
        outcomes = tables["detection_outcomes"]
        grids = {k: np.sort(g["magnitude"].unique()) for k, g in outcomes.groupby("type")}
        plot_detectability(grid, grids, image_dir / "eval_detectability.png", images)
        wide = grid.pivot_table(
            index=["detector", "window", "p_fa"], columns="type", values="label", aggfunc="first"
        ).reset_index()
        wide["paper_false_alarms_per_hour"] = [
            metrics.predicted_rate_paper(p, 10.0, int(w))
            for p, w in zip(wide["p_fa"], wide["window"], strict=True)
        ]
        fa = tables["false_alarms"]
        measured = (
            fa[(fa["source"] == "statistic") & (fa["method"] == "weibull")].set_index(
                ["detector", "window", "p_fa"]
            )["measured_per_hour"]
            if not fa.empty
            else pd.Series(dtype=float)
        )
        wide["measured_false_alarms_per_hour"] = [
            measured.get((d, int(w), float(p)), float("nan"))
            for d, w, p in zip(wide["detector"], wide["window"], wide["p_fa"], strict=True)
        ]
        out += [
            "## Detectability: the smallest incident detected with P_D ≥ 0.9",
            "",
            f"![detectability]({rel / 'eval_detectability.png'})",
            "",
            "Per detector, detection window N_D and P_FA (Weibull thresholds). The last columns are the "
            "paper's expected false alarms per hour at 10 Hz and the rate measured on the incident-free "
            "logs, which are diagnosed at the base N_D only (empty elsewhere: the rate at another N_D "
            "would need its own 100 h).",
            "",
            _markdown(wide),
        ]
    out += ["## The paper's claims on our data", "", *_claims(tables), ""]
    out += ["## How far to trust these figures", "", *CAVEATS, ""]
    doc_path.write_text("\n".join(out) + "\n", encoding="utf-8")
    return images

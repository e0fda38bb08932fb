"""The evaluation report's PNG plots, each drawn from the tables of aggregate.summarize.

Every plot is a matplotlib Figure of its own, without pyplot: no backend is chosen and no global
figure state is kept, so importing this module changes nothing for a caller that plots too.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from drilldiag.evaluation.records import FullRun
from drilldiag.vocabulary import DETECTOR_LABELS, INCIDENT_TYPES

#: One colour per detector in every plot.
COLOURS = {"t": "tab:blue", "gaussian": "tab:orange", "univariate": "tab:green"}


def _save(fig: Figure, path: Path, images: list[Path], legend_from=None, legend_columns: int = 6) -> None:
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
    """P_D against magnitude, a panel per incident type: detection variants and full runs' own events."""
    det = tables["detection"]
    det = det[det["method"] == "weibull"]
    runs = tables.get("run_detection", pd.DataFrame())
    types, units = _types(det), _units(tables)
    fig = Figure(figsize=(3.1 * len(types), 3.6))
    axes = fig.subplots(1, len(types), squeeze=False)
    for ax, kind in zip(axes[0], types, strict=True):
        for detector, d in det[det["type"] == kind].groupby("detector", sort=False):
            ax.plot(
                d["magnitude"], d["p_d"], "o-", color=COLOURS.get(detector), label=DETECTOR_LABELS[detector]
            )
        for name, d in runs[runs["type"] == kind].groupby("variant", sort=False) if not runs.empty else []:
            run = FullRun.parse(name)
            ax.plot(
                d["magnitude"],
                d["p_d"],
                RUN_STYLES.get(run.isolation, "s--"),
                ms=4,
                color=COLOURS.get(run.detector),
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


def _tick_label(row) -> str:
    """A false-alarm table row as an axis label in lines: a statistic's → detector, threshold method; a
    full run's own events → detector, isolation rule, "Diagnoser"."""
    if row.source == "statistic":
        return f"{row.detector}\n{row.method}"
    run = FullRun.parse(row.variant)
    return f"{run.detector}\n{run.isolation}\nDiagnoser"


def plot_false_alarms(fa: pd.DataFrame, path: Path, images: list[Path]) -> None:
    """Measured false alarms per hour (95 % interval) beside the two predictions, per base variant."""
    fig = Figure(figsize=(7.5, 3.8))
    ax = fig.subplots()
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
    ax.set_xticks(x, [_tick_label(row) for row in fa.itertuples()], fontsize=8)
    ax.set_ylabel("false alarms per hour")
    ax.grid(alpha=0.3, which="both", axis="y")
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"incident-free logs, {fa['monitored_hours'].max():.1f} monitored hours", fontsize=9)
    _save(fig, path, images)


def plot_roc(roc: pd.DataFrame, path: Path, images: list[Path]) -> None:
    """P_D over all incidents against the measured false-alarm rate as the threshold is scaled."""
    fig = Figure(figsize=(5.6, 4.0))
    ax = fig.subplots()
    for name, curve in roc.groupby("variant", sort=False):
        detector = curve["detector"].iloc[0]
        curve = curve.sort_values("factor")
        rate = curve["false_alarms_per_hour"].clip(lower=1e-2)
        ax.plot(
            rate,
            curve["p_d_all"],
            "-",
            color=COLOURS.get(detector),
            label=DETECTOR_LABELS.get(detector, name),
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
    """True type against the first event's type for one full run, shaded by row share."""
    sub = confusion[confusion["variant"] == variant].set_index("true_type").drop(columns="variant")
    counts = sub.to_numpy(dtype=float)
    share = counts / np.maximum(counts.sum(axis=1, keepdims=True), 1)
    fig = Figure(figsize=(6.4, 3.6))
    ax = fig.subplots()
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
    fig = Figure(figsize=(3.1 * len(types), 3.6))
    axes = fig.subplots(1, len(types), squeeze=False)
    styles = {"t": "o-", "gaussian": "s--", "univariate": "^:"}
    p_fas = sorted(grid["p_fa"].unique())
    viridis = matplotlib.colormaps["viridis"]
    colours = dict(zip(p_fas, viridis(np.linspace(0.1, 0.85, len(p_fas))), strict=True))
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


#: Colour of each placement in the localization plot (aggregate.PLACEMENTS).
PLACEMENT_COLOURS = {"right": "tab:green", "wrong": "tab:red", "not_located": "lightgrey"}


def plot_localization(
    by_size: pd.DataFrame, by_segment: pd.DataFrame, variant: str, path: Path, images: list[Path]
) -> None:
    """Per localized type, stacked shares placed right / wrong / not located, against the incident's
    size (left) and its true segment (right), for one full run; each bar is labelled with its count."""
    size, segment = by_size[by_size["variant"] == variant], by_segment[by_segment["variant"] == variant]
    kinds = _types(size)
    fig = Figure(figsize=(7.2, 1.9 * max(len(kinds), 1) + 0.6))
    axes = np.atleast_2d(fig.subplots(max(len(kinds), 1), 2, squeeze=False))
    for row, kind in enumerate(kinds):
        for ax, frame, by, label in (
            (axes[row, 0], size, "magnitude", "size"),
            (axes[row, 1], segment, "position", "true segment"),
        ):
            sub = frame[frame["type"] == kind].sort_values(by)
            x = np.arange(len(sub))
            bottom = np.zeros(len(sub))
            for placement, colour in PLACEMENT_COLOURS.items():
                share = sub[placement].to_numpy(dtype=float)
                ax.bar(x, share, bottom=bottom, color=colour, label=placement.replace("_", " "))
                bottom += share
            for xi, n in zip(x, sub["detected"], strict=True):
                ax.text(xi, 1.02, f"{int(n)}", ha="center", va="bottom", fontsize=7)
            ax.set_xticks(x, [f"{v:g}" for v in sub[by]], fontsize=8)
            ax.set_ylim(0, 1.15)
            ax.set_ylabel(kind.replace("_", " "), fontsize=8)
            ax.set_xlabel(label, fontsize=8)
    fig.suptitle(f"localization, run {variant} (count of detected incidents above each bar)", fontsize=9)
    _save(fig, path, images, legend_from=axes[0, 0])


#: Onset contexts in the order of the delay-by-context figure: steady operation first.
CONTEXT_ORDER = ("steady", "ramp_up", "ramp_down", "steps", "restart", "setpoint")


def plot_context_delays(delays: pd.DataFrame, variant: str, path: Path, images: list[Path]) -> None:
    """Median detection delay per type and onset context for one full run (bars; the largest delay as a
    tick above each bar, a cross at 0 where no log of the context was detected)."""
    table = delays[delays["variant"] == variant]
    kinds = _types(table)
    contexts = [c for c in CONTEXT_ORDER if c in set(table["onset_context"])]
    fig = Figure(figsize=(7.2, 3.0))
    ax = fig.subplots()
    width = 0.8 / max(len(contexts), 1)
    for j, context in enumerate(contexts):
        rows = table[table["onset_context"] == context].set_index("type").reindex(kinds)
        x = np.arange(len(kinds)) + (j - (len(contexts) - 1) / 2) * width
        median = rows["median_delay_s"].to_numpy(dtype=float)
        bars = ax.bar(x, np.nan_to_num(median), width, label=context.replace("_", " "))
        ax.plot(x, rows["max_delay_s"].to_numpy(dtype=float), "_", color=bars.patches[0].get_facecolor())
        missed = ~np.isfinite(median)
        ax.plot(x[missed], np.zeros(missed.sum()), "x", color="black")
    ax.set_xticks(np.arange(len(kinds)), [k.replace("_", " ") for k in kinds], fontsize=8)
    ax.set_ylabel("detection delay (s)", fontsize=8)
    ax.set_title(f"delay by onset context, run {variant} (bar: median, tick: largest)", fontsize=9)
    _save(fig, path, images, legend_from=ax)


def plot_blind_time(blind: pd.DataFrame, variant: str, path: Path, images: list[Path]) -> None:
    """Blind share of the pumps-on time per operating profile for one full run: with every detector
    (bars) and with the GLRTs alone (ticks)."""
    table = blind[blind["variant"] == variant]
    fig = Figure(figsize=(7.2, 2.8))
    ax = fig.subplots()
    x = np.arange(len(table))
    ax.bar(x, 100 * table["blind_share"].to_numpy(dtype=float), 0.6, label="detection off")
    ax.plot(x, 100 * table["glrt_blind_share"].to_numpy(dtype=float), "_", markersize=18, color="black")
    ax.plot([], [], "_", color="black", label="GLRTs off (flow balance aside)")
    # "kind, what it holds" on two lines: on one, neighbouring labels ran into each other.
    labels = [p.replace("_", " ").replace(", ", ",\n") for p in table["profile"]]
    ax.set_xticks(x, labels, fontsize=7)
    ax.set_ylabel("share of pumps-on time (%)", fontsize=8)
    ax.set_title(f"blind time per operating profile, run {variant}", fontsize=9)
    _save(fig, path, images, legend_from=ax)

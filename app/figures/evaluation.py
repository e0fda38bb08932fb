"""Evaluation view figures, for choosing N_D and P_FA on many logs: P_D against magnitude, detection
delays, false alarms per hour over N_D × P_FA (the detectability map), the ROC, and a fleet run's logs.

Pure functions of the tables that ``drilldiag evaluate`` writes (``tables/*.csv``, columns as
:mod:`drilldiag.evaluation.aggregate` makes them) and of ``drilldiag batch``'s ``summary.csv``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from drilldiag.vocabulary import type_label, unit_label

from .. import style
from .common import new_figure

#: Colours of the variants (Okabe-Ito, as the rest of the dashboard), cycled.
VARIANT_COLOURS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")


def _colour(i: int) -> str:
    return VARIANT_COLOURS[i % len(VARIANT_COLOURS)]


def _variant_line(x, y, customdata, name: str, i: int, hover: str) -> go.Scatter:
    """One variant's curve in its colour; ``hover`` after the variant's name."""
    return go.Scatter(
        x=x,
        y=y,
        mode="lines+markers",
        name=name,
        line={"color": _colour(i)},
        customdata=customdata,
        hovertemplate=f"{name}<br>{hover}<extra></extra>",
    )


def detection_figure(detection: pd.DataFrame, units: dict[str, str], variants: list[str]) -> go.Figure:
    """P_D against incident magnitude: one panel per incident type (its own unit), a line per variant."""
    rows = detection[detection["variant"].isin(variants)]
    types = sorted(rows["type"].unique())
    if not types:
        return empty("No incident runs in this result")
    fig = make_subplots(rows=1, cols=len(types), subplot_titles=[type_label(t) for t in types])
    fig.update_layout(template="plotly_white")
    for col, kind in enumerate(types, start=1):
        for i, name in enumerate(variants):
            curve = rows[(rows["type"] == kind) & (rows["variant"] == name)].sort_values("magnitude")
            if curve.empty:
                continue
            hover = "%{x:.4g}: P_D %{y:.2f} (%{customdata} incidents)"
            trace = _variant_line(curve["magnitude"], curve["p_d"], curve["incidents"], name, i, hover)
            fig.add_trace(trace.update(legendgroup=name, showlegend=col == 1), row=1, col=col)
        fig.update_xaxes(title_text=f"size ({unit_label(units.get(kind, ''))})", row=1, col=col)
    fig.update_yaxes(title_text="P_D", range=[-0.03, 1.03], row=1, col=1)
    fig.update_layout(title="Probability of detection against incident size", height=360)
    return fig


def delay_figure(delays: pd.DataFrame, variants: list[str]) -> go.Figure:
    """Median detection delay per incident type (bar) with its 90th percentile (error bar up)."""
    fig = new_figure()
    rows = delays[delays["variant"].isin(variants)]
    for i, name in enumerate(variants):
        sub = rows[rows["variant"] == name]
        if sub.empty:
            continue
        fig.add_trace(
            go.Bar(
                x=[type_label(t) for t in sub["type"]],
                y=sub["median_delay_s"],
                name=name,
                marker_color=_colour(i),
                error_y={
                    "type": "data",
                    "symmetric": False,
                    "array": sub["p90_delay_s"] - sub["median_delay_s"],
                    "arrayminus": np.zeros(len(sub)),
                },
                customdata=np.c_[sub["p90_delay_s"], sub["detected"]],
                hovertemplate=(
                    f"{name}<br>%{{x}}: median %{{y:.1f}} s, 90 %% %{{customdata[0]:.1f}} s "
                    "(%{customdata[1]} detected)<extra></extra>"
                ),
            )
        )
    fig.update_layout(
        title="Detection delay (bar: median; whisker: 90th percentile)",
        yaxis_title="delay after onset [s]",
        barmode="group",
        height=360,
    )
    return fig


def false_alarm_map(false_alarms: pd.DataFrame, detector: str) -> go.Figure:
    """Measured false alarms per hour on the incident-free logs over N_D (x) and P_FA (y), one detector,
    Weibull thresholds: the cell's text is the rate and its 95 % interval."""
    rows = false_alarms[
        (false_alarms["source"] == "statistic")
        & (false_alarms["detector"] == detector)
        & (false_alarms["method"] == "weibull")
    ]
    if rows.empty:
        return empty(f"No Weibull false-alarm measurements for the {detector} detector")
    grid = rows.pivot_table(index="p_fa", columns="window", values="measured_per_hour", aggfunc="first")
    low = rows.pivot_table(index="p_fa", columns="window", values="measured_low_95", aggfunc="first")
    high = rows.pivot_table(index="p_fa", columns="window", values="measured_high_95", aggfunc="first")
    text = [
        [
            f"{grid.iloc[r, c]:.3g}/h<br>[{low.iloc[r, c]:.2g}, {high.iloc[r, c]:.2g}]"
            if np.isfinite(grid.iloc[r, c])
            else ""
            for c in range(grid.shape[1])
        ]
        for r in range(grid.shape[0])
    ]
    fig = new_figure()
    fig.add_trace(
        go.Heatmap(
            x=[f"N_D = {w}" for w in grid.columns],
            y=[f"P_FA = {p:.0e}" for p in grid.index],
            z=np.log10(grid.to_numpy(dtype=float) + 1e-3),
            text=text,
            texttemplate="%{text}",
            colorscale="Reds",
            colorbar={"title": "log10(FA/h)"},
            hovertemplate="%{x}, %{y}: %{text}<extra></extra>",
        )
    )
    fig.update_layout(
        title=f"False alarms per hour, {detector} detector (measured on incident-free logs)", height=360
    )
    return fig


def roc_figure(roc: pd.DataFrame, variants: list[str]) -> go.Figure:
    """P_D (all incidents) against measured false alarms per hour, threshold scaled along each curve."""
    fig = new_figure()
    rows = roc[roc["variant"].isin(variants)]
    for i, name in enumerate(variants):
        curve = rows[rows["variant"] == name].sort_values("factor")  # along the threshold
        if curve.empty:
            continue
        hover = "threshold × %{customdata:.3g}: %{x:.3g} FA/h, P_D %{y:.2f}"
        fig.add_trace(
            _variant_line(curve["false_alarms_per_hour"], curve["p_d_all"], curve["factor"], name, i, hover)
        )
    fig.update_layout(
        title="ROC: detection against false alarms (threshold scaled)",
        xaxis={"title": "measured false alarms per hour", "type": "log"},
        yaxis={"title": "P_D (all incidents)", "range": [-0.03, 1.03]},
        height=360,
    )
    return fig


def fleet_figure(summary: pd.DataFrame) -> go.Figure:
    """A fleet run per log: events, and where a truth file exists detections of incidents and false
    alarms; failed logs marked."""
    fig = new_figure()
    names = summary["log"].map(lambda p: str(p).rsplit("/", 1)[-1])
    ok = summary["status"] == "ok"
    for column, label, colour in (
        ("events", "events", style.ESTIMATED_COLOUR),
        ("detected", "incidents detected", "#009E73"),
        ("false_alarms", "false alarms", "#D55E00"),
    ):
        values = pd.to_numeric(summary[column], errors="coerce")
        fig.add_trace(go.Bar(x=names[ok], y=values[ok], name=label, marker_color=colour))
    incidents = pd.to_numeric(summary["incidents"], errors="coerce")
    fig.add_trace(
        go.Scatter(x=names[ok], y=incidents[ok], mode="markers", name="incidents (truth)",
                   marker={"symbol": "line-ew-open", "size": 18, "color": "#000000"})
    )  # fmt: skip
    if (~ok).any():
        fig.add_trace(
            go.Scatter(x=names[~ok], y=np.zeros((~ok).sum()), mode="markers", name="failed",
                       marker={"symbol": "x", "size": 12, "color": "#CC0000"},
                       text=summary["error"][~ok], hovertemplate="%{x}: %{text}<extra></extra>")
        )  # fmt: skip
    fig.update_layout(title="Fleet run: per log", barmode="group", yaxis_title="count", height=360)
    return fig


def empty(message: str) -> go.Figure:
    fig = new_figure()
    fig.add_annotation(text=message, showarrow=False, x=0.5, y=0.5, xref="paper", yref="paper")
    fig.update_layout(xaxis={"visible": False}, yaxis={"visible": False}, height=200)
    return fig

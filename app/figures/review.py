"""Review view figures (the paper's Figs. 7-9 and 11-17), pure functions of a Log and its Diagnosis."""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.pipeline.results import Diagnosis
from drilldiag.vocabulary import unit_label

from .. import style
from .common import (
    TIME_AXIS_TITLE,
    cursor_shape,
    event_legend,
    event_shapes,
    line,
    minutes,
    new_figure,
    not_monitoring_shapes,
    time_layout,
    truth_legend,
    truth_shapes,
)

#: (measured column, estimate column, row title): Fig. 7, measured against the observer's estimate.
MEASURED_ROWS = (
    (columns.PUMP_PRESSURE, "p_p_hat", "Pump pressure p_p [bar]"),
    (columns.CHOKE_PRESSURE, "p_c_hat", "Choke pressure p_c [bar]"),
    (columns.PUMP_FLOW, "q_bit_hat", "Pump flow q_p, bit flow q̂_bit [L/min]"),
    (columns.CHOKE_FLOW, "q_c_hat", "Choke flow q_c [L/min]"),
)
#: (estimate columns, row title): Fig. 8, parameter estimates θ̂ (friction pressure in bar at 1000 L/min).
PARAMETER_ROWS = (
    (("theta_d",), "Drillstring friction θ_d [bar @ 1000 L/min]"),
    (("theta_b",), "Bit friction θ_b [bar @ 1000 L/min]"),
    (("theta_a",), "Annulus friction θ_a [bar @ 1000 L/min]"),
    (("dq_hat",), "Flow imbalance Δq̂ [L/min]"),
    (("theta_c",), "Choke coefficient θ_c [-]"),
)
#: (group column, row title): a reduced sensor layout's friction groups (drilldiag.logs.layout), each
#: drawn in place of its members, whose split the observer takes from the well's physics, not the data.
GROUP_ROWS = (
    ("theta_db", "Drillstring and bit friction θ_db [bar @ 1000 L/min]"),
    ("theta_dba", "Total friction θ_dba, drillstring, bit and annulus [bar @ 1000 L/min]"),
)
SEGMENT_COLOURS = ("#332288", "#88CCEE", "#44AA99", "#117733", "#999933", "#DDCC77", "#882255", "#AA4499")
#: (row title, stage): g(k) of Figs. 11-17, one trace per drawn detector (style.DASHBOARD_DETECTORS).
STATISTIC_ROWS = (("Detection g_D(k) [-]", "det"), ("Localization g_I(k) [-]", "loc"))
#: Per detector: (statistic colour, dash, threshold colour).
STATISTIC_STYLE = {"t": ("#000000", None, "#CC0000"), "gaussian": ("#999999", "dot", "#E88")}
#: The drawn H0 band: mean ± this many standard deviations of the Calibration's h0_band record.
H0_BAND_SIGMAS = 3.0
ROW_HEIGHT = 150
#: Words naming an incident in a ``ref_`` column (ref_q_loss_lpm, ref_q_washout_lpm, ref_packoff_dp_bar, ...).
INCIDENT_WORDS = ("loss", "washout", "gas", "influx", "plug", "bit_area", "packoff", "pack_off")
REFERENCE_UNITS = {"fraction": "-", "l": "L"}
REFERENCE_COLOURS = ("#D55E00", "#CC79A7", "#009E73", "#E69F00")
ROW_GAP_PX = 60  # room for a row's time tick labels and the next row's title


def _stacked(titles: list[str]) -> go.Figure:
    """One row per title on a shared time axis, the rows spaced for their tick labels and titles."""
    n_rows = len(titles)
    return make_subplots(
        figure=new_figure(),
        rows=n_rows,
        cols=1,
        shared_xaxes=True,
        vertical_spacing=min(0.3, ROW_GAP_PX / (ROW_HEIGHT * n_rows)),
        subplot_titles=titles,
    )


def _finish(
    fig: go.Figure,
    diagnosis: Diagnosis,
    n_rows: int,
    x_range_s,
    cursor_s,
    extra_shapes: tuple = (),
    incidents: Sequence[Mapping] = (),
) -> go.Figure:
    """Event legend, shapes (cursor first, so it can be patched as shape 0) and the shared time layout;
    ``incidents``: a truth file's, drawn as reference (:func:`truth_shapes`)."""
    legend = [
        *event_legend([e.type for e in diagnosis.events]),
        *truth_legend([i["type"] for i in incidents]),
    ]
    for trace in legend:
        fig.add_trace(trace, row=1, col=1)
    # Assigned, not update_layout(shapes=...): update merges into existing shapes by index.
    fig.layout.shapes = [
        cursor_shape(cursor_s),
        *not_monitoring_shapes(diagnosis.time_s, diagnosis.monitoring),
        *event_shapes(diagnosis.events),
        *extra_shapes,
        *truth_shapes(incidents),
    ]
    time_layout(fig, n_rows, x_range_s, ROW_HEIGHT)
    return fig


def measured_figure(
    log: Log,
    diagnosis: Diagnosis,
    x_range_s: tuple[float, float] | None = None,
    cursor_s: float | None = None,
    incidents: Sequence[Mapping] = (),
) -> go.Figure:
    """Fig. 7: each measured channel against the adaptive observer's estimate, events shaded (and a truth
    file's ``incidents`` outlined)."""
    fig = _stacked([title for _, _, title in MEASURED_ROWS])
    t = log.time_s
    for row, (measured, estimate, title) in enumerate(MEASURED_ROWS, start=1):
        first = row == 1
        fig.add_trace(
            line(t, log.column(measured), "Measured", style.MEASURED_COLOUR, x_range_s, showlegend=first),
            row=row,
            col=1,
        )
        if estimate in diagnosis.estimates:
            fig.add_trace(
                line(
                    t,
                    diagnosis.estimates[estimate].to_numpy(float),
                    "Estimated (observer)",
                    style.ESTIMATED_COLOUR,
                    x_range_s,
                    dash="dash",
                    showlegend=first,
                ),
                row=row,
                col=1,
            )
        fig.update_yaxes(title_text=title.rsplit(" ", 1)[-1], row=row, col=1)
    rows = {measured: row for row, (measured, _, _) in enumerate(MEASURED_ROWS, start=1)}
    faults = sensor_fault_shapes(diagnosis, rows)
    return _finish(fig, diagnosis, len(MEASURED_ROWS), x_range_s, cursor_s, faults, incidents)


def sensor_fault_shapes(diagnosis: Diagnosis, rows: dict[str, int]) -> tuple[dict, ...]:
    """A hatched band over each flagged sensor stretch, on the row that plots its channel (the first row
    for a channel not plotted here), labelled with the channel and the kind of fault."""
    shapes = []
    for f in diagnosis.sensor_faults:
        row = rows.get(f.channel, 1)
        axis = "y" if row == 1 else f"y{row}"
        shapes.append(
            {
                "type": "rect",
                "xref": "x",
                "yref": f"{axis} domain",
                "x0": minutes(f.start_s),
                "x1": minutes(f.end_s + diagnosis_period(diagnosis)),
                "y0": 0,
                "y1": 1,
                "fillcolor": style.SENSOR_FAULT_COLOUR,
                "opacity": 0.35,
                "line": {"width": 1, "color": style.SENSOR_FAULT_COLOUR},
                "layer": "above",
                "name": f"sensor-fault {f.channel} {f.kind}",
                "label": {"text": f"{f.channel} {f.kind.replace('_', ' ')}", "textposition": "top left"},
            }
        )
    return tuple(shapes)


def diagnosis_period(diagnosis: Diagnosis) -> float:
    """The sampling period, so that a one-sample fault still draws as a band."""
    t = diagnosis.time_s
    return float(t[1] - t[0]) if len(t) > 1 else 0.0


def band_shape(row: int, low: float, high: float, colour: str, opacity: float) -> dict:
    """The H0 band of one row as a shape across that row's full width (add_hrect, without its cost)."""
    axis = "" if row == 1 else str(row)
    return {
        "type": "rect",
        "xref": f"x{axis} domain",
        "x0": 0,
        "x1": 1,
        "yref": f"y{axis}",
        "y0": low,
        "y1": high,
        "fillcolor": colour,
        "opacity": opacity,
        "line": {"width": 0},
        "layer": "below",
    }


def incident_references(log: Log) -> dict[str, tuple[str, ...]]:
    """``ref_`` channels that describe an incident and vary in this log, grouped by unit (Fig. 9).

    Reference copies of measurements (true pump flow, temperature, set-points) are left out: the row
    shows what actually happened, for comparison with the diagnosis.
    """
    groups: dict[str, list[str]] = {}
    for col in log.reference_columns():
        if not any(word in col for word in INCIDENT_WORDS):
            continue
        values = pd.to_numeric(log.frame[col], errors="coerce").to_numpy(float)
        if not np.isfinite(values).any() or np.nanmax(values) == np.nanmin(values):
            continue
        unit = col.rsplit("_", 1)[-1]
        groups.setdefault(unit_label(REFERENCE_UNITS.get(unit, unit)), []).append(col)
    return {unit: tuple(cols) for unit, cols in groups.items()}


def _segment_columns(diagnosis: Diagnosis) -> list[str]:
    return sorted(
        (c for c in diagnosis.estimates.columns if c.startswith("theta_a") and c[7:].isdigit()),
        key=lambda c: int(c[7:]),
    )


def parameter_rows(estimates: Collection[str] | pd.DataFrame) -> list[tuple[tuple[str, ...], str]]:
    """Fig. 8's rows for the layout the estimates come from (their columns, or a history's keys): θ_d,
    θ_b, θ_a, or the friction group that stands for some of them (at the first member's place), then Δq̂
    and θ_c; the Live view draws the same rows (:func:`.live.live_rows`)."""
    groups = {col: title for col, title in GROUP_ROWS if col in estimates}
    member_of = {f"theta_{part}": col for col in groups for part in col[len("theta_") :]}
    rows: list[tuple[tuple[str, ...], str]] = []
    for cols, title in PARAMETER_ROWS:
        if cols[0] not in estimates:
            continue
        group = member_of.get(cols[0])
        if group is None:
            rows.append((cols, title))
        elif (group,) not in (r[0] for r in rows):
            rows.append(((group,), groups[group]))
    return rows


def parameters_figure(
    log: Log,
    diagnosis: Diagnosis,
    h0_band: dict[str, tuple[float, float]],
    x_range_s: tuple[float, float] | None = None,
    cursor_s: float | None = None,
    incidents: Sequence[Mapping] = (),
) -> go.Figure:
    """Fig. 8: parameter estimates θ̂ with their H0 band; Fig. 9: ``ref_`` channels as "actual incident";
    a truth file's ``incidents`` outlined.

    ``h0_band`` is the Calibration's record {estimate column: (mean, σ) under H0}; the band drawn is
    mean ± H0_BAND_SIGMAS·σ.
    """
    rows = parameter_rows(diagnosis.estimates)
    segments = _segment_columns(diagnosis)
    if segments:
        after = next(i for i, (cols, _) in enumerate(rows) if cols[0] == "theta_a") + 1
        rows.insert(after, (tuple(segments), "Annulus segment friction θ_a,i [bar @ 1000 L/min]"))
    for unit, refs in incident_references(log).items():
        rows.append((refs, f"Actual incident (reference, not used by the diagnosis) [{unit}]"))
    fig = _stacked([title for _, title in rows])
    t = diagnosis.time_s
    bands: list[dict] = []
    for row, (cols, title) in enumerate(rows, start=1):
        for i, col in enumerate(cols):
            if col.startswith(columns.REFERENCE_PREFIX):
                name, dash = f"Actual {col[4:].rsplit('_', 1)[0].replace('_', ' ')}", "dash"
                y, colour = log.column(col), REFERENCE_COLOURS[i % len(REFERENCE_COLOURS)]
            else:
                y, dash = diagnosis.estimates[col].to_numpy(float), None
                name = f"θ̂_a,{col[7:]}" if col in segments else "Estimate"
                colour = (
                    SEGMENT_COLOURS[i % len(SEGMENT_COLOURS)] if len(cols) > 1 else style.ESTIMATED_COLOUR
                )
            fig.add_trace(
                line(
                    t,
                    y,
                    name,
                    colour,
                    x_range_s,
                    dash=dash,
                    showlegend=len(cols) > 1 or row == 1,
                    legendgroup=name,
                ),
                row=row,
                col=1,
            )
            if col in h0_band:
                mean, sd = h0_band[col]
                single = len(cols) == 1
                bands.append(
                    band_shape(
                        row,
                        mean - H0_BAND_SIGMAS * sd,
                        mean + H0_BAND_SIGMAS * sd,
                        style.BAND_COLOUR if single else colour,
                        1 if single else 0.12,
                    )
                )
        unit = title[title.rfind("[") :] if "[" in title else ""
        fig.update_yaxes(title_text=unit, row=row, col=1)
    return _finish(fig, diagnosis, len(rows), x_range_s, cursor_s, tuple(bands), incidents)


def threshold_for(thresholds: dict[str, float], column: str) -> float | None:
    """h of a statistic column (g_det_t, ...): the core keys its thresholds without the g_ (det_t)."""
    return thresholds.get(column.removeprefix("g_"))


def statistics_figure(
    diagnosis: Diagnosis,
    x_range_s: tuple[float, float] | None = None,
    cursor_s: float | None = None,
    incidents: Sequence[Mapping] = (),
) -> go.Figure:
    """Figs. 11-17: g(k) for detection and for localization against their thresholds h, t and Gaussian
    (and a truth file's ``incidents`` outlined)."""
    fig = _stacked([title for title, _ in STATISTIC_ROWS])
    t = diagnosis.time_s
    span = [minutes(float(t[0])), minutes(float(t[-1]))]
    for row, (title, stage) in enumerate(STATISTIC_ROWS, start=1):
        for detector in style.DASHBOARD_DETECTORS:
            column, label = style.statistic_column(stage, detector), style.GLRT_NAMES[detector]
            if column not in diagnosis.statistics:
                continue
            colour, dash, threshold_colour = STATISTIC_STYLE[detector]
            fig.add_trace(
                line(
                    t,
                    diagnosis.statistics[column].to_numpy(float),
                    label,
                    colour,
                    x_range_s,
                    dash=dash,
                    showlegend=row == 1,
                    legendgroup=label,
                ),
                row=row,
                col=1,
            )
            h = threshold_for(diagnosis.thresholds, column)
            if h is not None:
                fig.add_trace(
                    go.Scatter(
                        x=span,
                        y=[h, h],
                        mode="lines",
                        name=f"Threshold h ({label})",
                        line={"color": threshold_colour, "width": 1.5, "dash": "dash"},
                        legendgroup=f"h-{label}",
                        showlegend=row == 1,
                        hovertemplate=f"threshold h = {h:.4g}<extra>{label}</extra>",
                    ),
                    row=row,
                    col=1,
                )
        fig.update_yaxes(type="log", title_text=title.split(" [")[0].split()[-1] + " [-]", row=row, col=1)
    return _finish(fig, diagnosis, len(STATISTIC_ROWS), x_range_s, cursor_s, incidents=incidents)


def overview_figure(log: Log, interval_s: tuple[float, float] | None) -> go.Figure:
    """The whole log's pump pressure as a strip to drag the H0 interval on; the interval shaded."""
    fig = go.Figure(
        line(
            log.time_s,
            log.column(columns.PUMP_PRESSURE),
            "Pump pressure p_p [bar]",
            style.MEASURED_COLOUR,
            None,
            max_points=1000,
        )
    )
    fig.update_traces(mode="lines+markers", marker={"size": 2})
    if interval_s is not None:
        fig.add_vrect(
            x0=minutes(interval_s[0]),
            x1=minutes(interval_s[1]),
            fillcolor=style.BAND_COLOUR,
            line_width=0,
            layer="below",
            annotation_text="H0",
            annotation_position="top left",
        )
    fig.update_layout(
        dragmode="select",
        selectdirection="h",
        showlegend=False,
        height=130,
        margin={"l": 45, "r": 5, "t": 5, "b": 30},
        font={"size": 10},
        uirevision="overview",
    )
    fig.update_xaxes(title_text=TIME_AXIS_TITLE, title_standoff=2)
    fig.update_yaxes(title_text="p_p [bar]", fixedrange=True)
    return fig


def review_figure_empty(message: str) -> go.Figure:
    """A review plot with nothing drawn but ``message`` (no run yet, or the run failed)."""
    fig = new_figure()
    fig.update_layout(
        height=ROW_HEIGHT,
        annotations=[
            {"text": message, "showarrow": False, "xref": "paper", "yref": "paper", "x": 0.5, "y": 0.5}
        ],
    )
    fig.update_xaxes(visible=False)
    fig.update_yaxes(visible=False)
    return fig


def overview_figure_empty() -> go.Figure:
    fig = new_figure()
    fig.update_layout(
        height=130,
        margin={"l": 45, "r": 5, "t": 5, "b": 30},
        annotations=[
            {"text": "Choose a log", "showarrow": False, "xref": "paper", "yref": "paper", "x": 0.5, "y": 0.5}
        ],
    )
    fig.update_xaxes(visible=False)
    fig.update_yaxes(visible=False)
    return fig

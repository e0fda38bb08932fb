"""The report's figures: the dashboard's pure builders (app/figures/), slimmed for a file that is mailed.

A figure in the page is as wide as a printed A4 column, so a trace never needs more points than the
page has pixels across: every trace is thinned again by min-max buckets (app/downsample.py, so spikes
survive) and stored as float32; an event's figures are built from the log and diagnosis cut to the
event's window, so they carry only that window's samples and shapes.
The points per trace shrink with the number of figures, which bounds the file whatever the log's
length and however many events it has (docs/dashboard.md, "Report").
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import plotly.graph_objects as go

from drilldiag.detection.thresholds import probability_plot
from drilldiag.logs.log import Log
from drilldiag.pipeline.results import Diagnosis, Event
from drilldiag.well import WellConfig

from .. import style
from ..downsample import minmax_indices
from ..figures import review
from ..figures.schematic import schematic_figure
from ..figures.tuning import FittedLine, ProbabilityPoints, weibull_figure
from ..views.review.navigation import event_window
from ..views.schematic.state import schematic_state
from ..views.tuning.readouts import samples_in

#: Width of every figure: the printable width of an A4 page with 12 mm margins (186 mm at 96 px/in).
FIGURE_WIDTH_PX = 700
#: Tallest figure: one printed page less room for a heading.
MAX_FIGURE_HEIGHT_PX = 900
#: The schematic, lower than in the dashboard, so that an event's table, schematic and g(k) share a page.
SCHEMATIC_HEIGHT_PX = 300
#: Points per trace: at most about one min-max pair per pixel column, at least enough to read a shape.
MAX_TRACE_POINTS = 1400
MIN_TRACE_POINTS = 200
#: Points shared by all traces of a report (float32 x and y, base64: about 11 bytes a point).
POINT_BUDGET = 600_000
#: Events drawn; the events table lists every event, and says when the figures stop.
MAX_EVENT_FIGURES = 40
#: Traces of one event's figures, at most (about 15 estimates, 8 statistics and thresholds, legend
#: entries): shares the point budget before the figures exist.
TRACES_PER_EVENT = 30


@dataclass(frozen=True)
class EventFigures:
    """The figures of one event: g against h, the estimates around it, the schematic at it."""

    statistics: go.Figure
    estimates: go.Figure
    schematic: go.Figure


def points_per_trace(n_event_figures: int) -> int:
    """The point budget shared by every trace the report draws (the overview counts as one event)."""
    share = POINT_BUDGET // (TRACES_PER_EVENT * (n_event_figures + 1))
    return int(np.clip(share, MIN_TRACE_POINTS, MAX_TRACE_POINTS))


def slim(fig: go.Figure, max_points: int, height_px: int = MAX_FIGURE_HEIGHT_PX) -> go.Figure:
    """The figure at the page's width, at most ``height_px`` tall, each trace re-thinned to
    ``max_points`` (float32)."""
    for trace in fig.data:
        if trace.x is None or trace.y is None or len(trace.x) < 2:
            continue
        x, y = np.asarray(trace.x, dtype=float), np.asarray(trace.y, dtype=float)
        keep = minmax_indices(y, max_points)
        trace.x, trace.y = x[keep].astype(np.float32), y[keep].astype(np.float32)
    height = min(fig.layout.height or height_px, height_px)
    fig.update_layout(width=FIGURE_WIDTH_PX, height=height, autosize=False)
    return fig


def around(log: Log, diagnosis: Diagnosis, window_s: tuple[float, float]) -> tuple[Log, Diagnosis]:
    """The log and the diagnosis cut to a time window, with the events that reach into it: a figure of
    the window then carries that window's samples and shapes only (and builds in a fraction of the time)."""
    start, end = window_s
    part = log.slice_time(start, np.nextafter(end, np.inf))
    t = diagnosis.time_s
    rows = slice(int(np.searchsorted(t, start, "left")), int(np.searchsorted(t, end, "right")))
    cut = replace(
        diagnosis,
        time_s=t[rows],
        estimates=diagnosis.estimates.iloc[rows].reset_index(drop=True),
        statistics=diagnosis.statistics.iloc[rows].reset_index(drop=True),
        alarm=diagnosis.alarm[rows],
        isolated_type=diagnosis.isolated_type[rows],
        position=diagnosis.position[rows],
        monitoring=diagnosis.monitoring[rows],
        rig_state=diagnosis.rig_state[rows],
        events=tuple(e for e in diagnosis.events if e.end_s >= start and e.start_s <= end),
    )
    return part, cut


def _without_axis_titles(fig: go.Figure) -> go.Figure:
    """No y-axis titles: squeezed onto a page the rows are too low for them, and each row's own title
    already names the estimate and its unit."""
    return fig.update_yaxes(title_text=None)


def event_figures(
    log: Log,
    diagnosis: Diagnosis,
    h0_band: dict[str, tuple[float, float]],
    well: WellConfig,
    event: Event,
    max_points: int,
) -> EventFigures:
    """The review view's figures over the event's window (its duration, at least a minute, either side),
    the time cursor at its start, and the schematic at its middle."""
    t = diagnosis.time_s
    window = event_window(event, (float(t[0]), float(t[-1])))
    middle = event.start_s + event.duration_s / 2
    part, cut = around(log, diagnosis, window)
    return EventFigures(
        statistics=slim(review.statistics_figure(cut, window, event.start_s), max_points),
        estimates=slim(
            _without_axis_titles(review.parameters_figure(part, cut, h0_band, window, event.start_s)),
            max_points,
        ),
        schematic=slim(
            schematic_figure(well, schematic_state(diagnosis, middle)), max_points, SCHEMATIC_HEIGHT_PX
        ),
    )


def overview_figure(diagnosis: Diagnosis, max_points: int) -> go.Figure:
    """g against h over the whole log, every event shaded (Figs. 11-17)."""
    return slim(review.statistics_figure(diagnosis), max_points)


def detection_column(diagnosis: Diagnosis) -> str | None:
    """The statistics column the run alarmed on, when the dashboard draws it (not the univariate one)."""
    detector = diagnosis.settings.get("detector", "t")
    if detector not in style.DASHBOARD_DETECTORS:
        return None
    column = style.statistic_column("det", detector)
    return column if column in diagnosis.statistics else None


def calibration_figure(diagnosis: Diagnosis, calibration, max_points: int) -> go.Figure | None:
    """Fig. 10 for the detection statistic: g under H0 on the Weibull scale against the calibration's
    fit and threshold; None when there is nothing to draw."""
    column = detection_column(diagnosis)
    if column is None or column.removeprefix("g_") not in calibration.weibull:
        return None
    key = column.removeprefix("g_")
    fit = calibration.weibull[key]
    g = samples_in(diagnosis.time_s, diagnosis.statistics[column].to_numpy(float), calibration.interval)
    if np.count_nonzero(g > 0) < 3:
        return None
    plot = probability_plot(g)  # x is ln g; the figure's log axis wants g
    label = style.GLRT_NAMES[diagnosis.settings.get("detector", "t")]
    points = ProbabilityPoints(np.exp(plot.x), plot.y, "H0 (calibration interval)")
    fig = weibull_figure(
        [(points, FittedLine(float(fit.scale), float(fit.shape)))], calibration.thresholds.get(key), label
    )
    return slim(fig, max_points)

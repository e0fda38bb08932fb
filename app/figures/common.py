"""Pieces every time-series figure shares: the time axis, event shading, the time cursor, downsampled lines.

Shape 0 of every time-series figure is the time cursor (hidden until a time is picked), so callbacks can
move it with ``Patch()`` without re-sending the figure.
"""

from __future__ import annotations

import base64
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from contextvars import ContextVar

import numpy as np
import plotly.graph_objects as go
import plotly.io as pio

from drilldiag.masks import true_runs
from drilldiag.pipeline.results import Event

from .. import style
from ..downsample import DEFAULT_POINTS, downsample

SECONDS_PER_MINUTE = 60.0
TIME_AXIS_TITLE = "Time since log start [min]"
CURSOR_SHAPE = 0
TEMPLATE = "plotly_white"


#: Whether plotly checks every property the builders set. Off: on a day's log the check of ~100 event
#: shapes per review figure and of make_subplots' axes was half of building the three figures (about
#: 1 s of 2), and the builders set only properties that tests/app/test_dashboard_figures.py shows give
#: the same figure JSON with the check on.
VALIDATE = False


def new_figure() -> go.Figure:
    """An empty figure in the light template, set once at construction (re-templating costs ~0.1 s); the
    template is plotly's object, which the check would have put there for its name."""
    return go.Figure(layout={"template": pio.templates[TEMPLATE]}, _validate=VALIDATE)


def minutes(seconds: np.ndarray | float) -> np.ndarray | float:
    return seconds / SECONDS_PER_MINUTE


#: Set by :func:`recording_series`: every line() built meanwhile notes its full-resolution series here.
_series: ContextVar[dict | None] = ContextVar("series", default=None)


@contextmanager
def recording_series() -> Iterator[dict[str, tuple[np.ndarray, np.ndarray, int]]]:
    """Figures built inside note {trace uid: (time_s, y, max_points)} of each line, so that a zoom can
    re-downsample them (:func:`downsampled_series`) without building the figures again."""
    series: dict[str, tuple[np.ndarray, np.ndarray, int]] = {}
    token = _series.set(series)
    try:
        yield series
    finally:
        _series.reset(token)


def downsampled_series(
    series: tuple[np.ndarray, np.ndarray, int], x_range_s: tuple[float, float] | None
) -> tuple[np.ndarray, np.ndarray]:
    """(minutes, y) of a recorded line for a range, exactly as line() would draw it."""
    time_s, y, max_points = series
    x, yy = downsample(time_s, y, x_range_s, max_points)
    return minutes(x), yy


def typed_array(values: np.ndarray) -> dict:
    """A plotly.js typed-array spec (float32, base64): a quarter of the JSON of a list of floats and no
    number parsing in the browser; float32 keeps 7 digits, more than a screen's pixels resolve. For the
    data of a zoom's patch (a figure's own arrays are already encoded so by plotly)."""
    data = np.ascontiguousarray(values, dtype="<f4")
    return {"dtype": "f4", "bdata": base64.b64encode(data.tobytes()).decode("ascii")}


def line(
    time_s: np.ndarray,
    y: np.ndarray,
    name: str,
    colour: str,
    x_range_s: tuple[float, float] | None,
    *,
    dash: str | None = None,
    width: float = 1.2,
    legendgroup: str | None = None,
    showlegend: bool = True,
    max_points: int = DEFAULT_POINTS,
) -> go.Scatter:
    """An SVG line downsampled to the visible time range (min-max per bucket)."""
    y = np.asarray(y, dtype=float)
    x, yy = downsample(time_s, y, x_range_s, max_points)
    series, uid = _series.get(), None
    if series is not None:
        uid = f"line-{len(series)}"
        series[uid] = (time_s, y, max_points)
    return go.Scatter(
        uid=uid,
        x=minutes(x),
        y=yy,
        name=name,
        mode="lines",
        line={"color": colour, "width": width, "dash": dash},
        legendgroup=legendgroup or name,
        showlegend=showlegend,
        hovertemplate=f"{name}<br>%{{x:.2f}} min: %{{y:.4g}}<extra></extra>",
    )


def cursor_shape(time_s: float | None = None) -> dict:
    """The vertical time cursor (shape 0); hidden when time_s is None."""
    x = minutes(time_s) if time_s is not None else 0.0
    return {
        "type": "line",
        "xref": "x",
        "yref": "paper",
        "x0": x,
        "x1": x,
        "y0": 0,
        "y1": 1,
        "line": {"color": "#222222", "width": 1.5, "dash": "dot"},
        "visible": time_s is not None,
        "name": "cursor",
    }


def event_shapes(events: Iterable[Event]) -> list[dict]:
    """One shaded band per event across all rows, coloured by its isolated type."""
    return [
        {
            "type": "rect",
            "xref": "x",
            "yref": "paper",
            "x0": minutes(e.start_s),
            "x1": minutes(e.end_s),
            "y0": 0,
            "y1": 1,
            "fillcolor": style.event_colour(e.type),
            "opacity": 0.22,
            "line": {"width": 0},
            "layer": "below",
            "name": f"event:{e.type}",
        }
        for e in events
    ]


def truth_shapes(incidents: Iterable[Mapping]) -> list[dict]:
    """The truth file's incidents (docs/contracts.md §2) as reference: a dashed outline in the colour of
    their type across all rows, over the diagnosis's own shading; :func:`truth_legend` names them (a label
    per outline would pile up on a day's view)."""
    return [
        {
            "type": "rect",
            "xref": "x",
            "yref": "paper",
            "x0": minutes(float(incident["start_s"])),
            "x1": minutes(float(incident["end_s"])),
            "y0": 0,
            "y1": 1,
            "line": {"width": 1.5, "dash": "dash", "color": style.event_colour(str(incident["type"]))},
            "layer": "above",
            "name": f"truth:{incident['type']}",
        }
        for incident in incidents
    ]


def truth_legend(kinds: Sequence[str]) -> list[go.Scatter]:
    """Legend-only entries: "Truth: <type>", a dashed line in the colour of each type in the truth file."""
    return [
        go.Scatter(
            x=[None],
            y=[None],
            mode="lines",
            line={"color": style.event_colour(k), "dash": "dash", "width": 1.5},
            name=f"Truth: {style.event_name(k)}",
            legendgroup=f"truth:{k}",
        )
        for k in dict.fromkeys(kinds)
    ]


def not_monitoring_shapes(time_s: np.ndarray, monitoring: np.ndarray) -> list[dict]:
    """Grey bands where detection was suppressed (pump stopped, observer condition (8) not met, ...)."""
    shapes = []
    for a, b in true_runs(~np.asarray(monitoring, dtype=bool)):
        shapes.append(
            {
                "type": "rect",
                "xref": "x",
                "yref": "paper",
                "x0": minutes(float(time_s[a])),
                "x1": minutes(float(time_s[b - 1])),
                "y0": 0,
                "y1": 1,
                "fillcolor": style.NOT_MONITORING_COLOUR,
                "line": {"width": 0},
                "layer": "below",
                "name": "not-monitoring",
            }
        )
    return shapes


def event_legend(kinds: Sequence[str]) -> list[go.Scatter]:
    """Legend-only entries naming the colour of each event type present."""
    return [
        go.Scatter(
            x=[None],
            y=[None],
            mode="markers",
            marker={"symbol": "square", "size": 12, "color": style.event_colour(k), "opacity": 0.5},
            name=f"Event: {style.event_name(k)}",
            legendgroup=f"event:{k}",
        )
        for k in dict.fromkeys(kinds)
    ]


#: The right margin that holds the upright plot toolbar (its buttons are about 25 px wide).
MODEBAR_MARGIN_PX = 40


def time_layout(
    fig: go.Figure, n_rows: int, x_range_s: tuple[float, float] | None, height_per_row: int
) -> None:
    """Common layout: shared minute axis, uirevision so zoom survives data patches, legend on top. The
    plot toolbar stands upright in the right margin: lying along the top it covered the legend's last
    entry."""
    fig.update_layout(
        height=80 + height_per_row * n_rows,
        margin={"l": 70, "r": MODEBAR_MARGIN_PX, "t": 70, "b": 45},
        modebar={"orientation": "v"},
        legend={
            "orientation": "h",
            "yref": "container",
            "y": 1,
            "yanchor": "top",
            "x": 0,
            "font": {"size": 11},
        },
        hovermode="x unified",
        uirevision="time",
        font={"size": 12},
    )
    fig.update_xaxes(showticklabels=True, matches="x")
    fig.layout[f"xaxis{n_rows if n_rows > 1 else ''}"].title.text = TIME_AXIS_TITLE
    if x_range_s is not None:
        fig.update_xaxes(range=[minutes(x_range_s[0]), minutes(x_range_s[1])])

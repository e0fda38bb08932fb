"""The Live view's rolling figure: the main estimates and g against h over the last minutes.

One pure function of the board's history (:meth:`drilldiag_app.views.live.board.LiveBoard.history`), the
thresholds and the events so far; rows and titles are the review figures' (Fig. 8 and Figs. 11-17).
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from drilldiag.detection.events import Event

from .. import style
from .common import event_legend, event_shapes, line, minutes, new_figure, time_layout
from .review import ROW_GAP_PX, STATISTIC_ROWS, STATISTIC_STYLE, parameter_rows

#: Fig. 8's rows the Live view leaves out: the drillstring friction and the choke coefficient.
NOT_LIVE = ("theta_d", "theta_c")
#: (history key, row title) of g_D and g_I (Figs. 11-17), below the parameter rows.
STATISTIC_LIVE_ROWS = (("g_detection", STATISTIC_ROWS[0][0]), ("g_localization", STATISTIC_ROWS[1][0]))
LIVE_ROW_HEIGHT = 120
THRESHOLD_COLOUR = STATISTIC_STYLE["t"][2]


def live_rows(columns: Collection[str]) -> tuple[tuple[str, str], ...]:
    """(history key, row title): the review's parameter rows for the layout whose estimate ``columns``
    the history holds (θ_b, θ_a and Δq̂; a friction group in place of its members), then g_D and g_I."""
    rows = ((cols[0], title) for cols, title in parameter_rows(columns) if cols[0] not in NOT_LIVE)
    return (*rows, *STATISTIC_LIVE_ROWS)


def live_figure(
    history: dict[str, np.ndarray], thresholds: tuple[float, float] | None, events: Sequence[Event]
) -> go.Figure:
    """Rolling rows of the history with the thresholds h drawn on the g rows and the events shaded."""
    rows = live_rows(history)
    n = len(rows)
    fig = make_subplots(
        figure=new_figure(),
        rows=n,
        cols=1,
        shared_xaxes=True,
        vertical_spacing=min(0.3, ROW_GAP_PX / (LIVE_ROW_HEIGHT * n)),
        subplot_titles=[title for _, title in rows],
    )
    t = history["time_s"]
    span_s = (float(t[0]), float(t[-1])) if len(t) else None
    limits = dict(zip(("g_detection", "g_localization"), thresholds or (), strict=False))
    for row, (key, title) in enumerate(rows, start=1):
        statistic = key.startswith("g_")
        colour = STATISTIC_STYLE["t"][0] if statistic else style.ESTIMATED_COLOUR
        fig.add_trace(
            line(t, history[key], title.split(" [")[0], colour, span_s, showlegend=False), row=row, col=1
        )
        if key in limits and span_s is not None:
            h = limits[key]
            fig.add_trace(
                go.Scatter(
                    x=[minutes(span_s[0]), minutes(span_s[1])],
                    y=[h, h],
                    mode="lines",
                    name="Threshold h",
                    line={"color": THRESHOLD_COLOUR, "width": 1.5, "dash": "dash"},
                    showlegend=row == n - 1,
                    hovertemplate=f"threshold h = {h:.4g}<extra></extra>",
                ),
                row=row,
                col=1,
            )
        unit = title[title.rfind("[") :] if "[" in title else ""
        fig.update_yaxes(title_text=unit, type="log" if statistic else None, row=row, col=1)
    for trace in event_legend([e.type for e in events]):
        fig.add_trace(trace, row=1, col=1)
    fig.layout.shapes = event_shapes(events)
    time_layout(fig, n, span_s, LIVE_ROW_HEIGHT)
    fig.update_layout(uirevision="live")
    return fig

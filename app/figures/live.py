"""The Live view's rolling figure: the main estimates and g against h over the last minutes.

One pure function of the board's history (:meth:`drilldiag_app.views.live.board.LiveBoard.history`), the
thresholds and the events so far; rows and titles are the review figures' (Fig. 8 and Figs. 11-17).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from drilldiag.detection.events import Event

from .. import style
from .common import event_legend, event_shapes, line, minutes, new_figure, time_layout
from .review import PARAMETER_ROWS, ROW_GAP_PX, STATISTIC_ROWS, STATISTIC_STYLE

#: (history key, row title): Δq̂ and the frictions of Fig. 8, then g_D and g_I of Figs. 11-17.
LIVE_ROWS = (
    *((cols[0], title) for cols, title in PARAMETER_ROWS if cols[0] in ("dq_hat", "theta_b", "theta_a")),
    ("g_detection", STATISTIC_ROWS[0][0]),
    ("g_localization", STATISTIC_ROWS[1][0]),
)
LIVE_ROW_HEIGHT = 120
THRESHOLD_COLOUR = STATISTIC_STYLE["t"][2]


def live_figure(
    history: dict[str, np.ndarray], thresholds: tuple[float, float] | None, events: Sequence[Event]
) -> go.Figure:
    """Rolling rows of the history with the thresholds h drawn on the g rows and the events shaded."""
    n = len(LIVE_ROWS)
    fig = make_subplots(
        figure=new_figure(),
        rows=n,
        cols=1,
        shared_xaxes=True,
        vertical_spacing=min(0.3, ROW_GAP_PX / (LIVE_ROW_HEIGHT * n)),
        subplot_titles=[title for _, title in LIVE_ROWS],
    )
    t = history["time_s"]
    span_s = (float(t[0]), float(t[-1])) if len(t) else None
    limits = dict(zip(("g_detection", "g_localization"), thresholds or (), strict=False))
    for row, (key, title) in enumerate(LIVE_ROWS, start=1):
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

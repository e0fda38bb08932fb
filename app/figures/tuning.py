"""Tuning view figures: the Weibull probability plot of g under H0 and H1 (Fig. 10) and g(k) against a
what-if threshold. Shape 0 of both is the threshold line, moved by ``Patch()`` when a slider moves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import plotly.graph_objects as go

from .common import line, minutes, new_figure, time_layout

H0_COLOUR = "#0072B2"
H1_COLOUR = "#D55E00"
THRESHOLD_COLOUR = "#CC0000"
#: Probabilities marked on the Weibull axis, y = ln(−ln(1 − F)).
PROBABILITY_TICKS = (0.0001, 0.001, 0.01, 0.1, 0.5, 0.9, 0.99, 0.9999)
MAX_MARKERS = 300
TAIL_KEPT = 100


@dataclass(frozen=True)
class ProbabilityPoints:
    """Sorted g values and their plotting positions on the Weibull scale, y = ln(−ln(1 − F)), as the core's
    probability plot gives them (F the empirical CDF), for one interval."""

    g: np.ndarray
    y: np.ndarray
    label: str


@dataclass(frozen=True)
class FittedLine:
    """Weibull fit F = 1 − exp(−(g/α)^β) (eq. 23; α the scale, β the shape)."""

    scale: float
    shape: float


def weibull_y(F: np.ndarray | float) -> np.ndarray:
    """A probability on the Weibull axis (for the tick marks; the samples arrive on that scale)."""
    return np.log(-np.log1p(-np.asarray(F, dtype=float)))


def thin(points: ProbabilityPoints) -> ProbabilityPoints:
    """At most MAX_MARKERS markers, keeping every point of the upper tail where thresholds live."""
    n = len(points.g)
    if n <= MAX_MARKERS:
        return points
    body = np.linspace(0, n - TAIL_KEPT - 1, MAX_MARKERS - TAIL_KEPT).astype(int)
    keep = np.unique(np.concatenate([body, np.arange(n - TAIL_KEPT, n)]))
    return ProbabilityPoints(points.g[keep], points.y[keep], points.label)


def threshold_line_vertical(h: float) -> dict:
    return {
        "type": "line",
        "xref": "x",
        "yref": "paper",
        "x0": h,
        "x1": h,
        "y0": 0,
        "y1": 1,
        "line": {"color": THRESHOLD_COLOUR, "width": 2, "dash": "dash"},
        "name": "threshold",
    }


def threshold_line_horizontal(h: float) -> dict:
    return {
        "type": "line",
        "xref": "paper",
        "yref": "y",
        "x0": 0,
        "x1": 1,
        "y0": h,
        "y1": h,
        "line": {"color": THRESHOLD_COLOUR, "width": 2, "dash": "dash"},
        "name": "threshold",
    }


def weibull_figure(
    samples: list[tuple[ProbabilityPoints, FittedLine | None]], h: float | None, statistic_label: str
) -> go.Figure:
    """Fig. 10: ln(−ln(1−F)) against g on a log axis; a Weibull law is a straight line of slope β."""
    fig = new_figure()
    colours = (H0_COLOUR, H1_COLOUR)
    positive = [p.g[p.g > 0] for p, _ in samples if len(p.g)]
    lo = min((float(g.min()) for g in positive if g.size), default=1e-3)
    hi = max((float(g.max()) for g in positive if g.size), default=1.0)
    if h is not None and h > 0:
        lo, hi = min(lo, h), max(hi, h)
    grid = np.geomspace(lo / 1.5, hi * 1.5, 60)
    # The y range follows the samples, so a fitted line extrapolated far below them cannot squash them.
    y_data = np.concatenate([p.y for p, _ in samples] + [np.array([-1.0, 1.0])])
    y_range = [float(np.min(y_data)) - 0.3, float(np.max(y_data)) + 0.3]
    for (points, fit), colour in zip(samples, colours, strict=False):
        shown = thin(points)
        fig.add_trace(
            go.Scatter(
                x=shown.g,
                y=shown.y,
                mode="markers",
                name=f"{points.label}: samples",
                marker={"color": colour, "size": 5, "opacity": 0.6},
                hovertemplate="g = %{x:.4g}<extra>" + points.label + "</extra>",
            )
        )
        if fit is not None:
            fig.add_trace(
                go.Scatter(
                    x=grid,
                    y=fit.shape * (np.log(grid) - np.log(fit.scale)),
                    mode="lines",
                    name=f"{points.label}: Weibull fit (α = {fit.scale:.3g}, β = {fit.shape:.3g})",
                    line={"color": colour, "width": 2},
                )
            )
    fig.update_layout(
        shapes=[threshold_line_vertical(h if h is not None else lo)],
        height=460,
        margin={"l": 80, "r": 20, "t": 30, "b": 50},
        legend={"orientation": "h", "y": -0.18},
        uirevision="weibull",
    )
    fig.layout.shapes[0].visible = h is not None
    fig.update_xaxes(type="log", title_text=f"{statistic_label} g [-] (log scale)")
    fig.update_yaxes(
        title_text="Cumulative probability F (Weibull scale)",
        range=y_range,
        tickvals=weibull_y(np.array(PROBABILITY_TICKS)).tolist(),
        ticktext=[f"{p:g}" for p in PROBABILITY_TICKS],
    )
    return fig


def statistic_time_figure(
    time_s: np.ndarray,
    g: np.ndarray,
    h: float,
    statistic_label: str,
    h0_interval_s: tuple[float, float],
    h1_interval_s: tuple[float, float] | None,
) -> go.Figure:
    """g(k) of the statistic being tuned against the what-if threshold h, H0 and H1 intervals shaded."""
    fig = new_figure()
    fig.add_trace(line(time_s, g, statistic_label, "#000000", None))
    bands = [("H0 (calibration)", h0_interval_s, H0_COLOUR)]
    if h1_interval_s is not None:
        bands.append(("H1 (selected)", h1_interval_s, H1_COLOUR))
    shapes = [threshold_line_horizontal(h)]
    for label, (a, b), colour in bands:
        shapes.append(
            {
                "type": "rect",
                "xref": "x",
                "yref": "paper",
                "x0": minutes(a),
                "x1": minutes(b),
                "y0": 0,
                "y1": 1,
                "fillcolor": colour,
                "opacity": 0.15,
                "line": {"width": 0},
                "layer": "below",
                "name": label,
            }
        )
        fig.add_annotation(
            x=minutes((a + b) / 2),
            y=1,
            yref="paper",
            text=label,
            showarrow=False,
            yanchor="bottom",
            font={"color": colour},
        )
    fig.layout.shapes = shapes
    time_layout(fig, 1, None, 260)
    fig.update_layout(showlegend=False, margin={"l": 70, "r": 20, "t": 30, "b": 45})
    fig.update_yaxes(type="log", title_text="g [-]")
    return fig

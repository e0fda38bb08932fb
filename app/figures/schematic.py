"""Schematic of the loop or well: pump, drillstring, bit, annulus segments with p_a1..p_aN, choke.

The drawing is unrolled: the drillstring runs left to right from the pump to the bit, the annulus returns
right to left from the bit to the choke, so the distance from the bit along the annulus reads from the
right. The segment (position j, between p_a,j and p_a,j+1, p_a,N+1 := p_c) holding the isolated incident
is filled in its type's colour; with no incident the drawing says "Normal operation".
"""

from __future__ import annotations

from dataclasses import dataclass

import plotly.graph_objects as go

from drilldiag.vocabulary import format_magnitude
from drilldiag.well import WellConfig

from .. import style
from .common import new_figure

PIPE_Y = 1.0
ANNULUS_Y = 0.0
HALF = 0.16
PIPE_FILL = "#E8EEF4"
#: The drawing's sizes (sensor marks, bit, pump and choke, margins) were laid out for the 1400 m loop;
#: for another well they scale with its annulus length so that any well fills the same drawing.
LAYOUT_LENGTH_M = 1400.0
TICK_STEPS_M = (50, 100, 200, 250, 500, 1000, 2000, 2500, 5000)
MAX_TICKS = 8


def tick_step_m(length_m: float) -> int:
    """The smallest round distance step that labels the well with at most MAX_TICKS + 1 ticks."""
    return next((step for step in TICK_STEPS_M if length_m / step <= MAX_TICKS), TICK_STEPS_M[-1])


@dataclass(frozen=True)
class SchematicState:
    """What the drawing shows at one time: the isolated incident there, if any."""

    time_s: float
    kind: str | None = None
    position: int | None = None
    magnitude: float | None = None
    magnitude_unit: str = ""
    monitoring: bool = True

    def headline(self) -> str:
        if not self.monitoring:
            return "Not monitoring (detection suspended)"
        if self.kind is None:
            return "Normal operation: no incident isolated"
        text = style.event_name(self.kind)
        if self.position:
            text += f" at position {self.position}"
        if self.magnitude is not None:
            text += f", magnitude {format_magnitude(self.magnitude, self.magnitude_unit)}"
        return text


def _rect(x0: float, x1: float, y: float, fill: str, line: str = "#445566", name: str = "") -> dict:
    return {
        "type": "rect",
        "x0": x0,
        "x1": x1,
        "y0": y - HALF,
        "y1": y + HALF,
        "fillcolor": fill,
        "line": {"color": line, "width": 1.5},
        "name": name,
    }


def schematic_figure(well: WellConfig, state: SchematicState) -> go.Figure:
    """The loop with the isolated incident of ``state`` highlighted (pure: well and state in, figure out)."""
    length = well.annulus.length_m
    u = length / LAYOUT_LENGTH_M
    colour = style.event_colour(state.kind) if state.kind else None

    def x_of(distance_from_bit: float) -> float:
        return length - distance_from_bit

    shapes: list[dict] = []
    annotations: list[dict] = []
    washout = state.kind == "washout"
    shapes.append(_rect(0, length, PIPE_Y, PIPE_FILL, name="drillstring"))
    for j, (a, b) in enumerate(well.segment_bounds_m, start=1):
        hit = state.kind is not None and state.position == j and state.kind != "bit_plugging"
        fill = colour if hit and not washout else PIPE_FILL
        shapes.append(
            _rect(x_of(b), x_of(a), ANNULUS_Y, fill, line="#222" if hit else "#445566", name=f"segment {j}")
        )
        annotations.append(
            {
                "x": (x_of(a) + x_of(b)) / 2,
                "y": ANNULUS_Y - 0.3,
                "text": f"position {j}",
                "showarrow": False,
                "font": {"size": 11, "color": "#333"},
            }
        )
        if hit and washout:
            # A washout is a hole in the drillstring wall: mark the string above the segment and the leak.
            shapes.append(_rect(x_of(b), x_of(a), PIPE_Y, colour, line="#222", name="washout"))
            mid = (x_of(a) + x_of(b)) / 2
            annotations.append(
                {
                    "x": mid,
                    "y": ANNULUS_Y + HALF,
                    "ax": mid,
                    "ay": PIPE_Y - HALF,
                    "xref": "x",
                    "yref": "y",
                    "axref": "x",
                    "ayref": "y",
                    "showarrow": True,
                    "arrowhead": 3,
                    "arrowwidth": 2,
                    "arrowcolor": colour,
                    "text": "",
                }
            )
    for i, pos in enumerate(well.annulus_sensor_positions_m, start=1):
        x = x_of(pos)
        shapes.append(
            {
                "type": "circle",
                "x0": x - 12 * u,
                "x1": x + 12 * u,
                "y0": ANNULUS_Y - 0.06,
                "y1": ANNULUS_Y + 0.06,
                "fillcolor": "#FFFFFF",
                "line": {"color": "#000", "width": 1.5},
            }
        )
        annotations.append(
            {"x": x, "y": ANNULUS_Y + 0.3, "text": f"p_a{i}", "showarrow": False, "font": {"size": 12}}
        )
    bit_hit = state.kind in ("bit_plugging", "gas_influx") and not state.position
    shapes.append(
        {
            "type": "rect",
            "x0": length + 8 * u,
            "x1": length + 40 * u,
            "y0": ANNULUS_Y - HALF,
            "y1": PIPE_Y + HALF,
            "fillcolor": colour if bit_hit else "#BBBBBB",
            "line": {"color": "#222", "width": 1.5},
            "name": "bit",
        }
    )
    annotations += [
        {"x": length + 60 * u, "y": 0.5, "text": "bit<br>p_d", "showarrow": False, "xanchor": "left"},
        {"x": -40 * u, "y": PIPE_Y, "text": "pump<br>p_p, q_p", "showarrow": False, "xanchor": "right"},
        {"x": -40 * u, "y": ANNULUS_Y, "text": "choke<br>p_c, q_c", "showarrow": False, "xanchor": "right"},
        {"x": length / 2, "y": PIPE_Y + 0.3, "text": "drillstring (flow →)", "showarrow": False},
        {"x": length / 2, "y": ANNULUS_Y - 0.55, "text": "annulus (return flow ←)", "showarrow": False},
        {
            "x": 0,
            "y": 1.9,
            "xref": "paper",
            "yref": "y",
            "text": f"<b>{state.headline()}</b>",
            "showarrow": False,
            "xanchor": "left",
            "font": {"size": 16, "color": colour or "#225522"},
        },
    ]
    shapes.append(
        {
            "type": "path",
            "path": f"M {-10 * u} {PIPE_Y} L {-30 * u} {PIPE_Y + 0.25} L {-30 * u} {PIPE_Y - 0.25} Z",
            "fillcolor": "#445566",
            "line": {"color": "#445566"},
            "name": "pump",
        }
    )
    shapes.append(
        {
            "type": "path",
            "path": f"M {-10 * u} {ANNULUS_Y} L {-30 * u} {ANNULUS_Y + 0.2} L {-30 * u} {ANNULUS_Y - 0.2} Z",
            "fillcolor": "#FFFFFF",
            "line": {"color": "#445566", "width": 2},
            "name": "choke",
        }
    )
    fig = new_figure()
    # An invisible trace gives the axes their extent (the figure is all shapes otherwise).
    fig.add_trace(
        go.Scatter(
            x=[-250 * u, length + 200 * u],
            y=[-0.9, 2.1],
            mode="markers",
            marker={"opacity": 0},
            hoverinfo="skip",
            showlegend=False,
        )
    )
    fig.update_layout(
        shapes=shapes,
        annotations=annotations,
        height=380,
        margin={"l": 10, "r": 10, "t": 10, "b": 40},
        showlegend=False,
        dragmode=False,
    )
    ticks = range(0, int(length) + 1, tick_step_m(length))
    fig.update_xaxes(
        title_text=f"Distance from the bit along the annulus [m] (bit on the right): {well.name}, "
        f"{length:g} m",
        tickvals=[x_of(d) for d in ticks],
        ticktext=[str(d) for d in ticks],
        showgrid=False,
        zeroline=False,
        range=[-250 * u, length + 200 * u],
    )
    fig.update_yaxes(visible=False, range=[-0.9, 2.1], fixedrange=True)
    return fig

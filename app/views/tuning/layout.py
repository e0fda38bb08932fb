"""The tuning view: statistic and H1 interval, the P_FA and P_D sliders, the Weibull plot, the read-outs
and g(k) against the what-if threshold."""

from __future__ import annotations

import numpy as np
from dash import dcc, html

from ...style import statistic_column
from ..widgets import field, graph, number, slider
from .ids import TuningIds
from .readouts import CLUSTERED_ASSUMPTION, PER_WINDOW_ASSUMPTION, STATISTICS, YEAR_ASSUMPTION, Readouts

PFA_SLIDER_MIN = -10


def tuning_view() -> html.Div:
    return html.Div(
        children=[
            html.P(
                "Fit Weibull laws to g under H0 (the calibration interval) and under H1 (an interval with an "
                "incident; click an event row to use it), then move P_FA or P_D to see the threshold and its "
                "consequences. Window lengths N_D and N_I are in the settings panel: changing them re-runs "
                "the detection.",
                className="hint",
            ),
            html.Div(
                className="row",
                children=[
                    field(
                        "Statistic",
                        dcc.Dropdown(
                            id=TuningIds.STATISTIC,
                            value=statistic_column("det", "t"),
                            clearable=False,
                            style={"width": "260px"},
                            options=[
                                {"label": label, "value": col} for col, (label, _) in STATISTICS.items()
                            ],
                        ),
                    ),
                    field("H1 start [s]", number(TuningIds.H1_START, None, type="number")),
                    field("H1 end [s]", number(TuningIds.H1_END, None, type="number")),
                ],
            ),
            html.Div(
                className="sliders",
                children=[
                    field(
                        "False-alarm probability per sample, log10 P_FA",
                        slider(
                            TuningIds.P_FA_SLIDER,
                            PFA_SLIDER_MIN,
                            -1,
                            0.1,
                            -6,
                            "drag",
                            marks={i: f"1e{i}" for i in range(PFA_SLIDER_MIN, 0)},
                        ),
                    ),
                    field(
                        "Detection probability P_D (needs an H1 interval)",
                        slider(
                            TuningIds.P_D_SLIDER,
                            0.01,
                            0.99,
                            0.01,
                            0.5,
                            "drag",
                            marks={v / 10: f"{v / 10:g}" for v in range(1, 10)},
                        ),
                    ),
                ],
            ),
            html.Div(
                className="two",
                children=[graph(TuningIds.WEIBULL), html.Div(id=TuningIds.READOUTS, className="readouts")],
            ),
            graph(TuningIds.STATISTIC_TIME),
        ]
    )


def readout_table(r: Readouts) -> html.Table:
    """The tuning read-outs, one named row each (each value cell has its TuningIds.READOUT_* id)."""

    def fmt(value: float | None, digits: int = 3) -> str:
        return "-" if value is None or not np.isfinite(value) else f"{value:.{digits}g}"

    rows = [
        ("Threshold h", fmt(r.h, 4), TuningIds.READOUT_H),
        ("P_FA per sample", fmt(r.p_fa), TuningIds.READOUT_P_FA),
        ("P_D (H1 Weibull law, eq. 25)", fmt(r.p_d), TuningIds.READOUT_P_D),
        ("P_M = 1 − P_D", fmt(r.p_m), TuningIds.READOUT_P_M),
        (
            f"Expected false alarms per hour ({PER_WINDOW_ASSUMPTION})",
            fmt(r.false_alarms_per_hour),
            TuningIds.READOUT_ALARMS_PER_HOUR,
        ),
        (f"… per year ({YEAR_ASSUMPTION})", fmt(r.false_alarms_per_year), TuningIds.READOUT_ALARMS_PER_YEAR),
        (
            f"Expected false alarms per hour ({CLUSTERED_ASSUMPTION})",
            fmt(r.false_alarms_per_hour_clustered)
            if r.false_alarms_per_hour_clustered is not None
            else "- (h is never exceeded under H0, so there are no clusters to count)",
            TuningIds.READOUT_CLUSTERED_PER_HOUR,
        ),
        (
            "… per year, clustered",
            fmt(r.false_alarms_per_year_clustered),
            TuningIds.READOUT_CLUSTERED_PER_YEAR,
        ),
        (
            f"Empirical exceedance rate of h under H0 (fraction of {r.n_h0} samples)",
            fmt(r.empirical_exceedance),
            TuningIds.READOUT_EMPIRICAL,
        ),
    ]
    return html.Table(
        className="table readout",
        children=[
            html.Tbody([html.Tr([html.Th(name), html.Td(value, id=id_)]) for name, value, id_ in rows])
        ],
    )

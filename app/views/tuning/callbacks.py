"""The tuning view's callback: Weibull fits under H0 and H1 and the read-outs for the chosen P_FA or P_D;
a slider move only patches the threshold lines and the read-outs."""

from __future__ import annotations

import math

import numpy as np
from dash import Dash, Input, Output, Patch, no_update

from drilldiag.errors import DrilldiagError

from ...engine import Engine
from ...figures import tuning as tuning_figures
from ..feedback import only_triggered_by
from ..ids import PageIds, Tab
from .ids import TuningIds
from .layout import PFA_SLIDER_MIN, readout_table
from .readouts import STATISTICS, fitted_line, probability_points, readouts, samples_in

PFA_MOVED = f"{TuningIds.P_FA_SLIDER}.value"
PD_MOVED = f"{TuningIds.P_D_SLIDER}.value"


def register(app: Dash, engine: Engine) -> None:
    unchanged = {"weibull": no_update, "trace": no_update, "log_p_fa": no_update, "p_d": no_update}

    @app.callback(
        output={
            "weibull": Output(TuningIds.WEIBULL, "figure"),
            "trace": Output(TuningIds.STATISTIC_TIME, "figure"),
            "readouts": Output(TuningIds.READOUTS, "children"),
            "log_p_fa": Output(TuningIds.P_FA_SLIDER, "value", allow_duplicate=True),
            "p_d": Output(TuningIds.P_D_SLIDER, "value"),
        },
        inputs={
            "run_data": Input(PageIds.RUN, "data"),
            "column": Input(TuningIds.STATISTIC, "value"),
            "h1_start": Input(TuningIds.H1_START, "value"),
            "h1_end": Input(TuningIds.H1_END, "value"),
            "log_p_fa": Input(TuningIds.P_FA_SLIDER, "value"),
            "p_d": Input(TuningIds.P_D_SLIDER, "value"),
            "tab": Input(PageIds.TABS, "value"),
        },
        prevent_initial_call="initial_duplicate",
    )
    def tune(run_data, column, h1_start, h1_end, log_p_fa, p_d, tab):
        """Weibull fits under H0 and H1, built when the tuning tab opens; a slider move only patches the
        threshold lines and read-outs."""
        if not run_data:
            return {**unchanged, "readouts": "Run a diagnosis to tune its thresholds."}
        if tab != Tab.TUNING:
            return no_update
        result = engine.result(run_data["key"])
        d = result.diagnosis
        label, window_field = STATISTICS[column]
        h1 = (float(h1_start), float(h1_end)) if h1_start is not None and h1_end is not None else None
        g = d.statistics[column].to_numpy(float) if column in d.statistics else np.full(len(d.time_s), np.nan)
        fits = engine.weibull_fits(run_data["key"], column, h1)
        g_h0, g_h1 = samples_in(d.time_s, g, result.interval_s), samples_in(d.time_s, g, h1)
        if fits.h0 is None:
            return {**unchanged, "readouts": "Too few H0 samples of this statistic to fit a Weibull law."}
        try:
            by_pd = only_triggered_by(PD_MOVED) and fits.h1 is not None
            r = readouts(
                engine,
                fits.h0,
                fits.h1,
                g_h0,
                g_h1.size,
                1.0 / float(np.median(np.diff(d.time_s))),
                getattr(result.settings, window_field),
                **({"p_d": p_d} if by_pd else {"p_fa": 10.0**log_p_fa}),
            )
        except DrilldiagError as exc:
            return {**unchanged, "readouts": str(exc)}
        sliders = {
            # The P_FA slider stops at its minimum when H0 and H1 separate so well that P_FA underflows.
            "log_p_fa": round(math.log10(max(r.p_fa, 10.0**PFA_SLIDER_MIN)), 2) if by_pd else no_update,
            "p_d": round(min(max(r.p_d, 0.01), 0.99), 2) if (r.p_d is not None and not by_pd) else no_update,
        }
        if only_triggered_by(PFA_MOVED, PD_MOVED):
            weibull, trace = Patch(), Patch()
            weibull["layout"]["shapes"][0] = tuning_figures.threshold_line_vertical(r.h)
            trace["layout"]["shapes"][0] = tuning_figures.threshold_line_horizontal(r.h)
            return {"weibull": weibull, "trace": trace, "readouts": readout_table(r), **sliders}
        samples = [(probability_points(engine, g_h0, "H0 (calibration)"), fitted_line(fits.h0))]
        if g_h1.size:
            samples.append((probability_points(engine, g_h1, "H1 (selected)"), fitted_line(fits.h1)))
        return {
            "weibull": tuning_figures.weibull_figure(samples, r.h, label),
            "trace": tuning_figures.statistic_time_figure(d.time_s, g, r.h, label, result.interval_s, h1),
            "readouts": readout_table(r),
            **sliders,
        }

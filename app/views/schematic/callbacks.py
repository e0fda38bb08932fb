"""The schematic view's callback: the drawing at the slider's time, and the same time as the cursor line
of the review plots."""

from __future__ import annotations

from dash import Dash, Input, Output, Patch, State, no_update

from drilldiag.errors import DrilldiagError
from drilldiag.vocabulary import format_clock

from ...engine import BUNDLED_WELL, Engine
from ...figures.common import SECONDS_PER_MINUTE, cursor_shape
from ...figures.schematic import SchematicState, schematic_figure
from ..feedback import only_triggered_by
from ..ids import PageIds, Tab
from ..review.ids import ReviewIds
from ..settings.ids import SettingsIds
from .ids import SchematicIds
from .state import schematic_state


def register(app: Dash, engine: Engine) -> None:
    @app.callback(
        output={
            "figure": Output(SchematicIds.FIGURE, "figure"),
            "time_text": Output(SchematicIds.TIME_TEXT, "children"),
            "cursors": {g: Output(g, "figure", allow_duplicate=True) for g in ReviewIds.GRAPHS},
            "row_cursor": Output(PageIds.ROW_CURSOR, "data", allow_duplicate=True),
        },
        inputs={
            "time_s": Input(SchematicIds.TIME_SLIDER, "value"),
            "run_data": Input(PageIds.RUN, "data"),
            "tab": Input(PageIds.TABS, "value"),
            "well_id": Input(SettingsIds.WELL, "value"),
        },
        state={"drawn": State(PageIds.DRAWN, "data"), "row_cursor": State(PageIds.ROW_CURSOR, "data")},
        prevent_initial_call="initial_duplicate",
    )
    def schematic(time_s, run_data, tab, well_id, drawn, row_cursor):
        """The schematic of the run's well at the slider's time (drawn only while its tab is open, so it
        never competes with the review plots); the same time is the cursor line in the review plots.
        Before a run it draws the well chosen in the panel."""
        if not run_data:
            try:
                well = engine.well_config(well_id or BUNDLED_WELL)
            except DrilldiagError:  # the panel already says what is wrong with the file
                well = engine.well
            return {
                "figure": schematic_figure(well, SchematicState(0.0)),
                "time_text": "Normal state shown: no diagnosis yet.",
                "cursors": {g: no_update for g in ReviewIds.GRAPHS},
                "row_cursor": no_update,
            }
        d = engine.result(run_data["key"]).diagnosis
        state = schematic_state(d, float(time_s))
        cursor = Patch()
        cursor["layout"]["shapes"][0] = cursor_shape(float(time_s))
        drawn_now = drawn == run_data["key"] and only_triggered_by(f"{SchematicIds.TIME_SLIDER}.value")
        # An event row's time: the review plots got their cursor with the row's range, in one patch (and
        # that time is forgotten, so that the slider brought back to it later moves the cursor).
        by_row = time_s is not None and time_s == row_cursor
        return {
            "figure": schematic_figure(engine.run_well(run_data["key"]), state)
            if tab == Tab.SCHEMATIC
            else no_update,
            "time_text": f"Time {format_clock(float(time_s))} "
            f"({float(time_s) / SECONDS_PER_MINUTE:.2f} min): {state.headline()}",
            "cursors": {g: cursor if drawn_now and not by_row else no_update for g in ReviewIds.GRAPHS},
            "row_cursor": None if by_row else no_update,
        }

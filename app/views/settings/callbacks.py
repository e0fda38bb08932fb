"""The panel's callbacks: which log is on show (link, landing card, upload or dropdown), the link that
reproduces the view, the H0 interval strip, and the diagnosis run in a background process."""

from __future__ import annotations

import functools

from dash import Dash, Input, Output, State, ctx, no_update

from drilldiag.errors import DrilldiagError
from drilldiag.memory import keep_large_arrays_mapped

from ...engine import BUNDLED_WELL, NO_MAPPING, UPLOAD_PREFIX, Engine
from ...figures import review
from ...figures.common import SECONDS_PER_MINUTE
from ...server.auth import session_name
from ...server.jobs import job_in_child
from ...urlstate import ViewState, parse_query
from ..feedback import plain_error
from ..ids import PageIds, Tab
from ..landing.ids import LandingIds
from ..review.callbacks import first_view
from .ids import SETTING_CONTROLS, TEXT_SETTINGS, SettingsIds
from .parsing import decode_upload, parse_settings

BACKGROUND_POLL_MS = 250


def _uploaded(options: list[dict] | None, served: list[dict]) -> list[dict]:
    """The options of a dropdown that this session uploaded (not among the server's own)."""
    known = {o["value"] for o in served}
    return [o for o in (options or []) if o["value"] not in known]


def _interval(start, end) -> tuple[float, float] | None:
    return (float(start), float(end)) if start is not None and end is not None else None


def _setting_inputs() -> dict[str, Input]:
    return {name: Input(control, "value") for name, control in SETTING_CONTROLS.items()}


def diagnose_job(engine: Engine, set_progress, clicked, log_id, start, end, well, mapping, settings) -> dict:
    """The Run button's background job (in a clean child process, app.server.jobs): diagnose off the
    request thread; the result stays on the server, its key goes to the browser. A change of well or
    mapping diagnoses again (the run key holds both files' contents)."""
    interval = _interval(start, end)
    if not log_id or interval is None or not well or not mapping:
        return {"run": no_update, "status": "", "status_class": "message"}
    keep_large_arrays_mapped()  # a day's freed arrays go back whole (drilldiag.memory)
    try:
        key = engine.run(
            log_id,
            interval,
            parse_settings(**settings),
            progress=lambda s: set_progress((s,)),
            session=session_name(ctx.headers, ctx.remote),
            well_id=well,
            mapping_id=mapping,
        )
    except Exception as exc:  # the page says what went wrong; the server log keeps the traceback
        set_progress(("",))
        return {"run": None, "status": plain_error(exc), "status_class": "message error"}
    set_progress(("Drawing the review",))
    first_view(engine, key)  # while this job has the diagnosis in memory (none of it on a cached run)
    set_progress(("",))
    diagnosis = engine.result(key).diagnosis
    n = len(diagnosis.events)
    count = len(diagnosis.warnings)
    warnings = [f"{count} warning{'s' * (count != 1)} (under the events table)."] if count else []
    faults = len(diagnosis.sensor_faults)
    if faults:
        plural = "s" * (faults != 1)
        warnings.append(f"{faults} sensor fault{plural} flagged (bands on the review plots; not incidents).")
    return {
        "run": {"key": key, "log": log_id, "well": well},
        "status": " ".join((f"Diagnosis ready: {n} event{'s' * (n != 1)}.", *warnings)),
        "status_class": "message warning" if warnings else "message ok",
    }


def register(app: Dash, engine: Engine, background_manager) -> None:
    unchanged_settings = {name: no_update for name in SETTING_CONTROLS}

    @app.callback(
        output={
            "log": Output(SettingsIds.LOG, "value"),
            "options": Output(SettingsIds.LOG, "options"),
            "well": Output(SettingsIds.WELL, "value"),
            "well_options": Output(SettingsIds.WELL, "options"),
            "mapping": Output(SettingsIds.MAPPING, "value"),
            "mapping_options": Output(SettingsIds.MAPPING, "options"),
            "start": Output(SettingsIds.CAL_START, "value"),
            "end": Output(SettingsIds.CAL_END, "value"),
            "settings": {
                name: Output(control, "value", allow_duplicate=True)
                for name, control in SETTING_CONTROLS.items()
            },
            "message": Output(SettingsIds.DATA_MESSAGE, "children"),
            "message_class": Output(SettingsIds.DATA_MESSAGE, "className"),
            "upload": Output(SettingsIds.UPLOAD, "contents"),
            "well_upload": Output(SettingsIds.WELL_UPLOAD, "contents"),
            "mapping_upload": Output(SettingsIds.MAPPING_UPLOAD, "contents"),
            "tab": Output(PageIds.TABS, "value"),
        },
        inputs={
            "search": Input(PageIds.URL, "search"),
            "opened": Input(LandingIds.OPEN_CASE_ALL, "n_clicks"),
            "contents": Input(SettingsIds.UPLOAD, "contents"),
            "well_contents": Input(SettingsIds.WELL_UPLOAD, "contents"),
            "mapping_contents": Input(SettingsIds.MAPPING_UPLOAD, "contents"),
            "chosen": Input(SettingsIds.LOG, "value"),
        },
        state={
            "filename": State(SettingsIds.UPLOAD, "filename"),
            "well_filename": State(SettingsIds.WELL_UPLOAD, "filename"),
            "mapping_filename": State(SettingsIds.MAPPING_UPLOAD, "filename"),
            "options": State(SettingsIds.LOG, "options"),
            "well": State(SettingsIds.WELL, "value"),
            "well_options": State(SettingsIds.WELL, "options"),
            "mapping": State(SettingsIds.MAPPING, "value"),
            "mapping_options": State(SettingsIds.MAPPING, "options"),
        },
        prevent_initial_call="initial_duplicate",
    )
    def select_log(
        search,
        opened,
        contents,
        well_contents,
        mapping_contents,
        chosen,
        filename,
        well_filename,
        mapping_filename,
        options,
        well,
        well_options,
        mapping,
        mapping_options,
    ):
        """The log on show (from the link, a landing card, an upload or the dropdown) and the well and
        mapping it is read with: the log's sidecars when a log is chosen, an uploaded TOML when one
        arrives."""
        uploaded = [o for o in (options or []) if str(o["value"]).startswith(UPLOAD_PREFIX)]
        own_wells = _uploaded(well_options, engine.well_options())
        own_mappings = _uploaded(mapping_options, engine.mapping_options())
        settings = dict(unchanged_settings)
        trigger = ctx.triggered_id
        cal, tab, log_id, message, kind = (None, None), no_update, chosen, "", ""
        well = well or BUNDLED_WELL
        mapping = mapping or NO_MAPPING
        new_log = False
        try:
            if trigger in (SettingsIds.WELL_UPLOAD, SettingsIds.MAPPING_UPLOAD):
                is_well = trigger == SettingsIds.WELL_UPLOAD
                data, name = (
                    (well_contents, well_filename) if is_well else (mapping_contents, mapping_filename)
                )
                if not data:
                    return no_update
                file_id = engine.add_toml_upload(
                    "well" if is_well else "mapping", name, decode_upload(data, name, engine.max_upload_bytes)
                )
                entry = {"label": f"Uploaded: {name}", "value": file_id}
                if is_well:
                    well, own_wells = file_id, [o for o in own_wells if o["value"] != file_id] + [entry]
                else:
                    mapping = file_id
                    own_mappings = [o for o in own_mappings if o["value"] != file_id] + [entry]
                message, kind, cal = f"Loaded {name}.", "ok", (no_update, no_update)
            elif trigger == SettingsIds.UPLOAD:
                if not contents:
                    return no_update
                log_id, log = engine.add_upload(
                    filename, decode_upload(contents, filename, engine.max_upload_bytes), well, mapping
                )
                uploaded = [o for o in uploaded if o["value"] != log_id]
                uploaded.append({"label": engine.label(log_id), "value": log_id})
                message, kind = " ".join(("Loaded.", *log.notices)), "ok"
                tab = Tab.REVIEW
            elif isinstance(trigger, dict):
                if not any(opened):
                    return no_update
                log_id, tab, new_log = trigger["name"], Tab.REVIEW, True
            elif trigger == PageIds.URL or trigger is None:
                view = parse_query(search)
                log_id, new_log = view.log, True
                for name, value in (view.settings or {}).items():
                    settings[name] = f"{value:g}" if name in TEXT_SETTINGS else value
                if log_id:
                    cal, tab = view.calibration_s or (None, None), Tab.REVIEW
            else:
                new_log = True
            if log_id and new_log:  # a log opens with its own sidecars (bundled: the flow loop)
                choice = engine.choice(log_id)
                well, mapping = choice.well_id, choice.mapping_id
                if trigger == PageIds.URL or trigger is None:  # unless the link names others
                    well, mapping = view.well or well, view.mapping or mapping
            if log_id and cal == (None, None):
                default = engine.default_interval(log_id, well, mapping)
                cal = (default.start_s, default.end_s)
                if default.automatic:  # the page says what it took as incident-free, never silently
                    message = " ".join(m for m in (message, default.describe()) if m)
                    kind = kind or "ok"
            if log_id and new_log:
                notices = engine.log(log_id, well, mapping).notices
                message, kind = (" ".join((*notices, message)), "ok") if notices else (message, kind)
        except Exception as exc:  # the page says what went wrong; the server log keeps the traceback
            return {
                "log": log_id if log_id and new_log else no_update,
                "options": engine.log_options() + uploaded,
                "well": well,
                "well_options": engine.well_options() + own_wells,
                "mapping": mapping,
                "mapping_options": engine.mapping_options() + own_mappings,
                "start": no_update,
                "end": no_update,
                "settings": settings,
                "message": plain_error(exc),
                "message_class": "message error",
                "upload": None,
                "well_upload": None,
                "mapping_upload": None,
                "tab": no_update,
            }
        # Without a log nothing else changes, so no diagnosis is started for an empty page.
        unchanged = not log_id
        return {
            "log": no_update if unchanged else log_id,
            "options": engine.log_options() + uploaded,
            "well": well,
            "well_options": engine.well_options() + own_wells,
            "mapping": mapping,
            "mapping_options": engine.mapping_options() + own_mappings,
            "start": no_update if unchanged else cal[0],
            "end": no_update if unchanged else cal[1],
            "settings": settings,
            "message": message,
            "message_class": f"message {kind}",
            "upload": None if trigger == SettingsIds.UPLOAD else no_update,
            "well_upload": None if trigger == SettingsIds.WELL_UPLOAD else no_update,
            "mapping_upload": None if trigger == SettingsIds.MAPPING_UPLOAD else no_update,
            "tab": tab,
        }

    @app.callback(
        output={
            "text": Output(SettingsIds.WELL_TEXT, "children"),
            "text_class": Output(SettingsIds.WELL_TEXT, "className"),
        },
        inputs={"well": Input(SettingsIds.WELL, "value"), "log_id": Input(SettingsIds.LOG, "value")},
    )
    def well_text(well, log_id):
        """The well in use, by name and file, and where it comes from; a malformed one in plain words."""
        try:
            return {"text": engine.describe_well(well or BUNDLED_WELL, log_id), "text_class": "hint"}
        except Exception as exc:
            return {"text": plain_error(exc), "text_class": "message error"}

    @app.callback(
        Output(PageIds.QUERY, "data"),
        inputs={
            "log_id": Input(SettingsIds.LOG, "value"),
            "start": Input(SettingsIds.CAL_START, "value"),
            "end": Input(SettingsIds.CAL_END, "value"),
            "settings": _setting_inputs(),
            "well": Input(SettingsIds.WELL, "value"),
            "mapping": Input(SettingsIds.MAPPING, "value"),
        },
    )
    def query(log_id, start, end, settings, well, mapping):
        """The link of the view; the well and mapping only when they are not the log's own."""
        try:
            own = engine.choice(log_id) if log_id else None
        except DrilldiagError:
            own = None
        return ViewState(
            log_id,
            _interval(start, end),
            settings,
            well if own and well != own.well_id else None,
            mapping if own and mapping != own.mapping_id else None,
        ).to_query()

    # replaceState changes the address bar without a popstate, so the Location never loops back.
    app.clientside_callback(
        "function(q) { if (q !== null && q !== undefined && window.location.search !== q) {"
        " window.history.replaceState(null, '', window.location.pathname + q); } return q; }",
        Output(PageIds.QUERY, "modified_timestamp"),
        Input(PageIds.QUERY, "data"),
    )

    @app.callback(
        Output(SettingsIds.OVERVIEW, "figure"),
        Input(SettingsIds.LOG, "value"),
        Input(SettingsIds.CAL_START, "value"),
        Input(SettingsIds.CAL_END, "value"),
        Input(SettingsIds.WELL, "value"),
        Input(SettingsIds.MAPPING, "value"),
    )
    def overview(log_id, start, end, well, mapping):
        if not log_id:
            return review.overview_figure_empty()
        try:
            log = engine.log(log_id, well, mapping)
        except DrilldiagError:
            return review.overview_figure_empty()
        return review.overview_figure(log, _interval(start, end))

    @app.callback(
        output={
            "start": Output(SettingsIds.CAL_START, "value", allow_duplicate=True),
            "end": Output(SettingsIds.CAL_END, "value", allow_duplicate=True),
        },
        inputs={"selected": Input(SettingsIds.OVERVIEW, "selectedData")},
        prevent_initial_call=True,
    )
    def drag_interval(selected):
        x = ((selected or {}).get("range") or {}).get("x")
        if not x:
            return no_update
        return {
            "start": round(min(x) * SECONDS_PER_MINUTE, 1),
            "end": round(max(x) * SECONDS_PER_MINUTE, 1),
        }

    @app.callback(
        output={
            "run": Output(PageIds.RUN, "data"),
            "status": Output(SettingsIds.RUN_STATUS, "children"),
            "status_class": Output(SettingsIds.RUN_STATUS, "className"),
        },
        inputs={
            "clicked": Input(SettingsIds.RUN_BUTTON, "n_clicks"),
            "log_id": Input(SettingsIds.LOG, "value"),
            "start": Input(SettingsIds.CAL_START, "value"),
            "end": Input(SettingsIds.CAL_END, "value"),
            "well": Input(SettingsIds.WELL, "value"),
            "mapping": Input(SettingsIds.MAPPING, "value"),
            "settings": _setting_inputs(),
        },
        background=True,
        manager=background_manager,
        running=[
            (Output(SettingsIds.RUN_BUTTON, "disabled"), True, False),
            (Output(SettingsIds.CANCEL_BUTTON, "disabled"), False, True),
        ],
        progress=[Output(SettingsIds.RUN_PROGRESS, "children")],
        cancel=[Input(SettingsIds.CANCEL_BUTTON, "n_clicks")],
        interval=BACKGROUND_POLL_MS,
        prevent_initial_call=True,
    )
    @job_in_child(functools.partial(diagnose_job, engine))
    def run(set_progress, clicked, log_id, start, end, well, mapping, settings):
        return diagnose_job(engine, set_progress, clicked, log_id, start, end, well, mapping, settings)

"""Ids of the data-and-settings panel."""

from __future__ import annotations


class SettingsIds:
    LOG = "log"
    UPLOAD = "upload"
    #: The well and the channel mapping the log is read and diagnosed with (ids from the engine).
    WELL = "well"
    WELL_TEXT = "well-text"
    WELL_UPLOAD = "well-upload"
    MAPPING = "mapping"
    MAPPING_UPLOAD = "mapping-upload"
    DATA_MESSAGE = "data-message"
    OVERVIEW = "overview"
    CAL_START = "cal-start"
    CAL_END = "cal-end"
    WINDOW_DETECTION = "n-d"
    WINDOW_LOCALIZATION = "n-i"
    P_FA_DETECTION = "pfa-d"
    P_FA_LOCALIZATION = "pfa-i"
    DETECTOR = "detector"
    ISOLATION = "isolation"
    RUN_BUTTON = "run-button"
    CANCEL_BUTTON = "cancel-button"
    RUN_PROGRESS = "run-progress"
    RUN_STATUS = "run-status"


#: DiagnoserSettings field -> the control that sets it (the URL's settings use the same fields).
SETTING_CONTROLS: dict[str, str] = {
    "window_detection": SettingsIds.WINDOW_DETECTION,
    "window_localization": SettingsIds.WINDOW_LOCALIZATION,
    "p_fa_detection": SettingsIds.P_FA_DETECTION,
    "p_fa_localization": SettingsIds.P_FA_LOCALIZATION,
    "detector": SettingsIds.DETECTOR,
    "isolation": SettingsIds.ISOLATION,
}
#: Settings typed as text (a probability such as 1e-06 reads better than a number box's 0.000001).
TEXT_SETTINGS = ("p_fa_detection", "p_fa_localization")

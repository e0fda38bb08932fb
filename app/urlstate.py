"""The URL query string carries log, calibration interval and settings, so a link reproduces a view.

``?log=NAME&cal=START:END&nd=150&ni=400&pfad=1e-06&pfai=0.0001&det=t&iso=likelihood``, with
``well=ID&map=ID`` when the page's well or mapping is not the log's own; unknown or
malformed keys are ignored (a shared link must never break the page), missing ones keep their defaults.
"""

from __future__ import annotations

from dataclasses import dataclass
from urllib.parse import parse_qs, urlencode

from drilldiag.pipeline.settings import DiagnoserSettings

DEFAULTS = DiagnoserSettings()
#: query key -> (field in the page's settings, parser)
SETTING_KEYS = {
    "nd": ("window_detection", int),
    "ni": ("window_localization", int),
    "pfad": ("p_fa_detection", float),
    "pfai": ("p_fa_localization", float),
    "det": ("detector", str),
    "iso": ("isolation", str),
}


@dataclass(frozen=True)
class ViewState:
    log: str | None = None
    calibration_s: tuple[float, float] | None = None
    settings: dict | None = None
    well: str | None = None
    mapping: str | None = None

    def to_query(self) -> str:
        query: dict[str, str] = {}
        if self.log:
            query["log"] = self.log
        if self.well:
            query["well"] = self.well
        if self.mapping:
            query["map"] = self.mapping
        if self.calibration_s:
            query["cal"] = f"{self.calibration_s[0]:g}:{self.calibration_s[1]:g}"
        for key, (name, _) in SETTING_KEYS.items():
            if self.settings and self.settings.get(name) is not None:
                query[key] = (
                    f"{self.settings[name]:g}"
                    if isinstance(self.settings[name], float)
                    else str(self.settings[name])
                )
        return "?" + urlencode(query) if query else ""


def parse_query(search: str | None) -> ViewState:
    values = {k: v[-1] for k, v in parse_qs((search or "").lstrip("?")).items()}
    calibration = None
    if "cal" in values:
        try:
            start, end = (float(v) for v in values["cal"].split(":"))
            calibration = (start, end)
        except ValueError:
            calibration = None
    settings = {}
    for key, (name, parse) in SETTING_KEYS.items():
        if key in values:
            try:
                settings[name] = parse(values[key])
            except ValueError:
                continue
    return ViewState(
        values.get("log") or None,
        calibration,
        settings or None,
        values.get("well") or None,
        values.get("map") or None,
    )

"""What the panel receives, checked: settings from its fields and the bytes of an upload."""

from __future__ import annotations

import base64
import binascii

from drilldiag.errors import ConfigError, LogError
from drilldiag.pipeline.settings import DiagnoserSettings

MEGABYTE = 1024 * 1024


def parse_settings(
    window_detection, window_localization, p_fa_detection, p_fa_localization, detector, isolation
) -> DiagnoserSettings:
    """DiagnoserSettings from the page's fields; a wrong field raises ConfigError naming it."""

    def number(value, label: str, kind):
        try:
            parsed = kind(float(value)) if kind is int else float(value)
        except (TypeError, ValueError):
            raise ConfigError(f"{label} must be a number, got {value!r}") from None
        if kind is int and parsed != float(value):
            raise ConfigError(f"{label} must be a whole number of samples, got {value!r}")
        return parsed

    return DiagnoserSettings(
        window_detection=number(window_detection, "Window N_D", int),
        window_localization=number(window_localization, "Window N_I", int),
        p_fa_detection=number(p_fa_detection, "P_FA,D", float),
        p_fa_localization=number(p_fa_localization, "P_FA,I", float),
        detector=detector,
        isolation=isolation,
    )


def decode_upload(contents: str, filename: str, limit_bytes: int) -> bytes:
    """Bytes of a dcc.Upload data URL, with the server's size limit (``--max-upload-mb``) enforced here
    too."""
    try:
        data = base64.b64decode(contents.split(",", 1)[1], validate=True)
    except (IndexError, ValueError, binascii.Error):
        raise LogError(f"{filename}: the upload arrived damaged; try again") from None
    if len(data) > limit_bytes:
        raise LogError(
            f"{filename} is {len(data) / MEGABYTE:.1f} MB; the upload limit is "
            f"{limit_bytes / MEGABYTE:.3g} MB (open bigger logs from the library: "
            "drilldiag app --library DIR)"
        )
    return data
